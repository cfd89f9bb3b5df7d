// The trainer beyond the rasterizer: the decoder's backward (MLPs, node and per-Gaussian
// correctives, blendshapes, LBS, covariance, opacity) and the D-SSIM gradient against finite
// differences, the capture loader's refusals, and a tiny end-to-end fit whose loss must fall.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

#include "core/test_support.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/motion.h"
#include "splatcast/train/capture.h"
#include "splatcast/train/diff_decoder.h"
#include "splatcast/train/figures.h"
#include "splatcast/train/loss.h"
#include "splatcast/train/synth.h"
#include "splatcast/train/trainer.h"
#include "splatcast/model.pb.h"

using namespace splatcast;
using namespace splatcast::train;

namespace {

Params small_params() {
  TrainOptions o;
  o.gaussians = 300;
  o.components = 4;
  o.features = 4;
  o.hidden = 8;
  o.nodes = 30;
  auto p = initial_params(o);
  EXPECT_TRUE(p) << p.message();
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-1, 1);
  // Non-zero blendshapes, so every path carries gradient.
  for (float& v : p->model.bs_rotation) v = 0.05f * u(rng);
  for (float& v : p->model.bs_scale) v = 0.05f * u(rng);
  for (float& v : p->model.bs_color) v = 0.05f * u(rng);
  for (float& v : p->model.bs_node) v = 0.01f * u(rng);
  return std::move(*p);
}

// L = Σ w · cloud's weights: uniform in [-1, 1], the covariances' × 50 (they are small numbers).
void random_weights(size_t n, unsigned seed, Cloud<float>& w) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1, 1);
  w.resize(n);
  for (auto* v : {&w.mean, &w.cov, &w.color, &w.opacity}) {
    for (float& x : *v) x = u(rng);
  }
  for (float& x : w.cov) x *= 50;
}

// L = Σ w · cloud of `p` decoded afresh at `pose`, in double.
double weighted_loss(const Params& p, const core::PoseParams& pose, const Cloud<float>& w) {
  Cloud<float> c;
  DiffDecoder dd;
  dd.forward(p, pose, c);
  double l = 0;
  for (size_t i = 0; i < c.mean.size(); ++i) l += double{w.mean[i]} * c.mean[i];
  for (size_t i = 0; i < c.cov.size(); ++i) l += double{w.cov[i]} * c.cov[i];
  for (size_t i = 0; i < c.color.size(); ++i) l += double{w.color[i]} * c.color[i];
  for (size_t i = 0; i < c.opacity.size(); ++i) l += double{w.opacity[i]} * c.opacity[i];
  return l;
}

TEST(DiffDecoder, ForwardMatchesTheCoreDecoderOnTheExportedModel) {
  Params p = small_params();
  const auto pose = core::procedural_motion("walk", 1.0, 30.0)->frames[9];
  DiffDecoder d;
  Cloud<float> cloud;
  d.forward(p, pose, cloud);
  core::ModelData data = p.model;
  for (size_t k = 0; k < data.opacity.size(); ++k) data.opacity[k] = 1.0f / (1.0f + std::exp(-p.opacity_logit[k]));
  // The exported (f16) model decoded by the reference: equal up to f16 quantisation.
  auto bytes = core::serialize_model(data);
  ASSERT_TRUE(bytes) << bytes.message();
  auto model = core::ModelReader::parse(*bytes);
  ASSERT_TRUE(model) << model.message();
  core::Decoder ref(*model, nullptr);
  core::GaussianCloud rc;
  ref.decode(pose, rc);
  double worst = 0;
  for (size_t i = 0; i < rc.mean.size(); ++i) worst = std::max(worst, static_cast<double>(std::abs(rc.mean[i] - cloud.mean[i])));
  EXPECT_LT(worst, 2e-3) << "mean";
  for (size_t i = 0; i < rc.color.size(); ++i) worst = std::max(worst, static_cast<double>(std::abs(rc.color[i] - cloud.color[i])));
  EXPECT_LT(worst, 4e-3) << "colour";
}

// L = Σ w · cloud; every parameter group checked by central differences (float: h 1e-3, a
// relative tolerance; a parameter whose differences at h and h/2 disagree sits on a ReLU or
// colour-clamp kink and is skipped, at most a few).
TEST(DiffDecoder, BackwardMatchesFiniteDifferences) {
  Params p = small_params();
  const auto pose = core::procedural_motion("wave", 1.0, 30.0)->frames[11];
  DiffDecoder d;
  Cloud<float> cloud, w;
  d.forward(p, pose, cloud);
  random_weights(cloud.size(), 6, w);
  auto loss = [&]() { return weighted_loss(p, pose, w); };
  Grads g;
  g.zero_like(p);
  d.backward(p, w, g);
  struct Group {
    const char* name;
    std::vector<float>* param;
    std::vector<float>* grad;
  };
  // Every trained tensor of the contract (a tensor added there is checked here without an edit).
  const Group groups[] = {
#define SPLATCAST_CHECKED(name, group) {#name, &train::trained(p, p.model.name), &g.name},
      SPLATCAST_TRAINED_TENSORS(SPLATCAST_CHECKED)
#undef SPLATCAST_CHECKED
  };
  for (const Group& gr : groups) {
    std::vector<float>& v = *gr.param;
    double scale = 0;
    for (float x : *gr.grad) scale = std::max(scale, static_cast<double>(std::abs(x)));
    ASSERT_GT(scale, 0) << gr.name << " gets no gradient";
    size_t checked = 0, kinks = 0;
    double worst = 0;
    const size_t step = std::max<size_t>(1, v.size() / 40);
    for (size_t k = 0; k < v.size(); k += step) {
      auto central = [&](float h) {
        const float keep = v[k];
        v[k] = keep + h;
        const double up = loss();
        v[k] = keep - h;
        const double down = loss();
        v[k] = keep;
        return (up - down) / (2.0 * h);
      };
      const float h = 1e-3f * std::max(1.0f, std::abs(v[k]));
      const double fd = central(h), fd2 = central(h / 2);
      if (std::abs(fd - fd2) > 0.02 * std::max(scale, 1e-3)) {
        ++kinks;
        continue;
      }
      ++checked;
      worst = std::max(worst, std::abs(fd - (*gr.grad)[k]));
    }
    EXPECT_LT(worst, 0.02 * scale) << gr.name << ": worst error " << worst << " at gradient scale " << scale;
    EXPECT_LE(kinks, checked / 5 + 1) << gr.name;
  }
}

// The pose refinement's gradient: dL/dA_j from the backward, through forward kinematics to the
// root translation, the global orientation and the 21 body joints, against central differences of
// the loss in the pose. W0 is zero, so the MLPs do not see the pose (the refinement's gradient
// leaves that path out by design).
TEST(DiffDecoder, PoseGradientThroughTheSkinningMatchesFiniteDifferences) {
  Params p = small_params();
  std::fill(p.model.mlp_w0.begin(), p.model.mlp_w0.end(), 0.0f);
  const auto pose = core::procedural_motion("wave", 1.0, 30.0)->frames[11];
  DiffDecoder d;
  Cloud<float> cloud, w;
  d.forward(p, pose, cloud);
  random_weights(cloud.size(), 8, w);
  // Colour and opacity do not depend on the pose here (W0 is zero): their terms cancel.
  auto loss = [&](const core::PoseParams& at) { return weighted_loss(p, at, w); };
  Grads g;
  g.zero_like(p);
  std::vector<float> dskin(12 * p.model.num_joints(), 0.0f);
  d.backward(p, w, g, nullptr, dskin);
  std::array<float, kRefinedPoseParams> dpose{};
  pose_gradient(pose, p.model.parents, p.model.joint_rest, dskin, dpose);
  double scale = 0;
  for (float x : dpose) scale = std::max(scale, static_cast<double>(std::abs(x)));
  ASSERT_GT(scale, 0);
  size_t moved = 0;
  for (size_t i = 0; i < kRefinedPoseParams; ++i) {
    core::PoseParams up = pose, down = pose;
    up[i] += 2e-3f;
    down[i] -= 2e-3f;
    const double fd = (loss(up) - loss(down)) / (static_cast<double>(up[i]) - static_cast<double>(down[i]));
    EXPECT_NEAR(dpose[i], fd, 0.01 * scale + 1e-3 * std::abs(fd)) << "pose parameter " << i;
    moved += std::abs(fd) > 1e-3 * scale ? 1 : 0;
  }
  EXPECT_GT(moved, 40u) << "most parameters move some Gaussian";
}

TEST(Loss, DssimGradientMatchesFiniteDifferences) {
  const int w = 20, h = 14;
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<float> img(3 * w * h), tgt(3 * w * h);
  for (auto& x : img) x = u(rng);
  for (auto& x : tgt) x = u(rng);
  std::vector<float> grad;
  image_loss(img, tgt, w, h, 1.0, &grad);  // pure D-SSIM: smooth
  double worst = 0, scale = 0;
  for (size_t k = 0; k < img.size(); k += 7) {
    const float keep = img[k];
    img[k] = keep + 1e-3f;
    const double up = image_loss(img, tgt, w, h, 1.0, nullptr).total;
    img[k] = keep - 1e-3f;
    const double down = image_loss(img, tgt, w, h, 1.0, nullptr).total;
    img[k] = keep;
    const double fd = (up - down) / 2e-3;
    worst = std::max(worst, std::abs(fd - grad[k]));
    scale = std::max(scale, std::abs(fd));
  }
  EXPECT_GT(scale, 0);
  EXPECT_LT(worst, 0.01 * scale) << "worst " << worst << " scale " << scale;
  // Identical images: no loss.
  EXPECT_NEAR(image_loss(tgt, tgt, w, h, 0.2, nullptr).total, 0.0, 1e-9);
}

// One synthetic capture shared by the remaining tests (small: 24 frames, 64x80 images).
const std::filesystem::path& tiny_capture() {
  static const std::filesystem::path dir = [] {
    auto d = test::temp_dir("train-capture");
    SynthOptions o;
    o.width = 64;
    o.height = 80;
    o.frames = 24;
    o.held_out_frames = 6;
    o.gaussians = 20000;
    o.shared_data = test::shared_data("walk_120fps.bvh").parent_path();
    auto s = make_synthetic_capture(d, o);
    EXPECT_TRUE(s) << s.message();
    return d;
  }();
  return dir;
}

// The studio preset's capture: two rings and the top camera, expressions driven in every frame,
// the held-out frames on expressions the training frames never show; deterministic.
TEST(Capture, StudioCaptureDrivesTheExpressionAndHoldsSomeOut) {
  const auto dir = test::temp_dir("train-studio");
  SynthOptions o = studio_synth_options();
  o.width = 48;
  o.height = 64;
  o.frames = 6;
  o.held_out_frames = 3;
  o.held_out_cameras = 1;
  o.gaussians = 20000;
  ASSERT_TRUE(make_synthetic_capture(dir, o));
  auto c = load_capture(dir);
  ASSERT_TRUE(c) << c.message();
  EXPECT_EQ(c->cameras.size(), 18u);  // 2 rings of 8, the top one, 1 held out
  EXPECT_NE(c->name.find("studio"), std::string::npos);
  std::vector<std::array<float, 10>> trained, held;
  for (size_t f : c->training_frames()) {
    std::array<float, 10> e{};
    std::copy_n(c->frames[f].pose.begin() + core::kExpression, 10, e.begin());
    trained.push_back(e);
  }
  for (size_t f : c->held_out_frame_list()) {
    std::array<float, 10> e{};
    std::copy_n(c->frames[f].pose.begin() + core::kExpression, 10, e.begin());
    held.push_back(e);
  }
  ASSERT_EQ(trained.size(), 6u);
  ASSERT_EQ(held.size(), 3u);
  for (const auto& e : trained) EXPECT_GT(std::abs(e[0]) + std::abs(e[1]) + std::abs(e[2]), 0.05f);
  for (const auto& h : held) {
    for (const auto& t : trained) EXPECT_NE(h, t) << "a held-out expression appears in training";
  }
  // A shorter capture with the same options renders its first frame to the same pixels.
  SynthOptions still = o;
  still.frames = 1;
  still.held_out_frames = 0;
  const auto a = test::temp_dir("train-studio-a");
  ASSERT_TRUE(make_synthetic_capture(a, still));
  auto ca = load_capture(a);
  ASSERT_TRUE(ca);
  auto first = core::read_png(ca->image_path("ring00", 0));
  auto again = core::read_png(c->image_path("ring00", 0));
  ASSERT_TRUE(first && again);
  EXPECT_EQ(first->pixels, again->pixels) << "frame 0 is the same pose and expression in both captures";
}

TEST(Capture, SyntheticCaptureLoadsAndRefusalsNameTheProblem) {
  auto c = load_capture(tiny_capture());
  ASSERT_TRUE(c) << c.message();
  EXPECT_EQ(c->cameras.size(), 11u);  // 8 ring + top + 2 held out
  EXPECT_EQ(c->held_out_cameras.size(), 2u);
  EXPECT_EQ(c->frames.size(), 30u);
  EXPECT_EQ(c->training_frames().size(), 24u);
  // Damage copies of capture.json, one problem at a time.
  const auto dir = test::temp_dir("train-capture-bad");
  std::filesystem::copy(tiny_capture(), dir, std::filesystem::copy_options::recursive | std::filesystem::copy_options::overwrite_existing);
  std::ifstream in(dir / "capture.json");
  const std::string good((std::istreambuf_iterator<char>(in)), {});
  auto with = [&](const std::string& text) {
    std::ofstream(dir / "capture.json") << text;
    return load_capture(dir);
  };
  auto replace = [&](std::string text, const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
  };
  EXPECT_NE(with("{").message().find("not a JSON object"), std::string::npos);
  EXPECT_NE(with(replace(good, "\"fx\"", "\"fz\"")).message().find("camera 'ring00'"), std::string::npos);
  EXPECT_NE(with(replace(good, "\"id\": \"ring01\"", "\"id\": \"ring00\"")).message().find("used twice"), std::string::npos);
  EXPECT_NE(with(replace(good, "\"index\": 3,", "\"index\": 2,")).message().find("used twice"), std::string::npos);
  std::filesystem::remove(dir / "images" / "ring02" / "00005.png");
  std::ofstream(dir / "capture.json") << good;
  const auto missing = load_capture(dir);
  EXPECT_NE(missing.message().find("camera 'ring02', frame 5"), std::string::npos) << missing.message();
  std::filesystem::copy_file(dir / "images" / "top" / "00000.png", dir / "images" / "ring02" / "00005.png");
  EXPECT_TRUE(load_capture(dir)) << "a same-size replacement image is fine";
}

TEST(Train, TinyFitLossFallsAndTheExportIsAValidModel) {
  auto c = load_capture(tiny_capture());
  ASSERT_TRUE(c) << c.message();
  auto o = preset("tiny");
  ASSERT_TRUE(o);
  o->progress_bar = false;
  o->stage1_iterations = 240;
  o->stage2_iterations = 60;
  o->log_every = 20;
  const auto dir = test::temp_dir("train-fit");
  o->log_csv = dir / "run.csv";
  o->plot_png = dir / "curves.png";
  o->checkpoint = dir / "ckpt.bin";
  auto r = train::train(*c, *o);
  ASSERT_TRUE(r) << r.message();
  // The CSV: the loss of the last rows is well below the first.
  std::ifstream csv(o->log_csv);
  std::string line;
  std::vector<double> losses;
  std::getline(csv, line);
  while (std::getline(csv, line)) losses.push_back(std::stod(line.substr(line.find(',', line.find(',') + 1) + 1)));
  ASSERT_GE(losses.size(), 10u);
  EXPECT_LT(losses.back(), 0.5 * losses.front()) << "first " << losses.front() << " last " << losses.back();
  EXPECT_LT(losses.back(), 0.04);
  EXPECT_GT(r->final_psnr, 22.0);
  EXPECT_TRUE(std::filesystem::exists(o->plot_png));
  EXPECT_TRUE(std::filesystem::exists(o->checkpoint));
  // Export, read back with every loader rule, evaluate.
  const auto file = dir / "avatar.sca";
  ASSERT_TRUE(core::write_model_file(r->model, file));
  auto m = core::ModelReader::open(file);
  ASSERT_TRUE(m) << m.message();
  EXPECT_EQ(m->counts().kept_rotation, o->keep);
  EXPECT_EQ(m->manifest().provenance().notes().rfind("Trained by splatcast-train on ", 0), 0u) << m->manifest().provenance().notes();
  auto e = evaluate(*c, file, dir / "eval", 4);
  ASSERT_TRUE(e) << e.message();
  EXPECT_GT(e->psnr_heldout_camera, 20.0);
  EXPECT_GT(e->psnr_heldout_pose, 20.0);
  EXPECT_GT(e->views_camera, 0u);
  // The report pictures of that model. The comparison of one model with itself: two identical
  // columns that differ from the ground truth.
  ASSERT_TRUE(write_comparison(*c, {file, file}, {}, dir / "figure.png"));
  auto fig = core::read_png(dir / "figure.png");
  ASSERT_TRUE(fig) << fig.message();
  const int w = c->cameras[0].camera.width, h = c->cameras[0].camera.height;
  ASSERT_EQ(fig->width, 3 * (w + 4) + 4);
  ASSERT_EQ(fig->height, 16 + 2 * (h + 4) + 4 + 18);
  auto tile = [&](int column) {
    std::vector<uint8_t> px;
    for (int y = 16; y < 16 + h; ++y) {
      const auto* row = &fig->pixels[(static_cast<size_t>(y) * static_cast<size_t>(fig->width) + static_cast<size_t>(4 + column * (w + 4))) * 3];
      px.insert(px.end(), row, row + 3 * w);
    }
    return px;
  };
  EXPECT_EQ(tile(1), tile(2));
  EXPECT_NE(tile(0), tile(1));
  ComparisonOptions unknown_camera;
  unknown_camera.camera = "nope";
  EXPECT_NE(write_comparison(*c, {file}, unknown_camera, dir / "x.png").message().find("camera 'nope'"), std::string::npos);
  auto ins = inspect(*c, file, dir / "inspect", 8, 2);
  ASSERT_TRUE(ins) << ins.message();
  EXPECT_EQ(ins->components.size(), o->components);
  EXPECT_GT(ins->color_variance_total, 0.0) << "the colour correctives change with the pose";
  ASSERT_FALSE(ins->variance_share.empty());
  for (size_t i = 1; i < ins->variance_share.size(); ++i) EXPECT_GE(ins->variance_share[i].second, ins->variance_share[i - 1].second);
  // Pruned to 400 of 2,000 rows: the other Gaussians' colours do not change, so the top 20% hold it all.
  const auto at20 = std::find_if(ins->variance_share.begin(), ins->variance_share.end(), [](auto p) { return p.first > 0.19; });
  ASSERT_NE(at20, ins->variance_share.end());
  EXPECT_GT(at20->second, 0.999);
  EXPECT_LT(ins->variance_share.front().second, 0.999) << "the top 1% do not hold all of it";
  double weight = 0;
  for (const auto& ce : ins->components) weight += ce.weight;
  EXPECT_GT(weight, 0.0);
  for (size_t i = 1; i < ins->components.size(); ++i) EXPECT_GE(ins->components[i - 1].mse, ins->components[i].mse);
  EXPECT_TRUE(std::filesystem::exists(dir / "inspect" / "variance.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "inspect" / "component_error.csv"));
  // Resume from the checkpoint written at the end: nothing left to do, same model size.
  o->resume = true;
  auto again = train::train(*c, *o);
  ASSERT_TRUE(again) << again.message();
  EXPECT_EQ(again->model.bs_rotation_index, r->model.bs_rotation_index);
}

TEST(Train, LocalPoseKeepsEachComponentToItsJoints) {
  auto o = preset("tiny");
  ASSERT_TRUE(o);
  auto p = initial_params(*o);
  ASSERT_TRUE(p) << p.message();
  const core::ModelData& m = p->model;
  const auto mask = local_pose_mask(m);
  ASSERT_EQ(mask.size(), size_t{m.num_components} * 73);
  // Every posed joint a Gaussian is skinned to is an input of its component.
  for (size_t k = 0; k < m.num_gaussians(); ++k) {
    for (size_t i = 0; i < 4; ++i) {
      const size_t j = m.skin_joint[4 * k + i];
      if (m.skin_weight[4 * k + i] > 0.05f && j >= 1 && j <= 21) {
        EXPECT_EQ(mask[m.component[k] * 73 + 3 * (j - 1)], 1) << "Gaussian " << k;
      }
    }
  }
  size_t open = 0;
  for (size_t g = 0; g < m.num_components; ++g) {
    for (size_t c = 63; c < 73; ++c) EXPECT_EQ(mask[g * 73 + c], 1) << "expression columns stay";
    for (size_t c = 0; c < 63; ++c) open += mask[g * 73 + c];
  }
  EXPECT_LT(open, size_t{m.num_components} * 63 / 2) << "a component sees a part of the body, not all of it";
  // Trained with it: the excluded weights are exactly zero in the exported file.
  auto c = load_capture(tiny_capture());
  ASSERT_TRUE(c) << c.message();
  o->progress_bar = false;
  o->local_pose = true;
  o->stage1_iterations = 30;
  o->stage2_iterations = 10;
  auto r = train::train(*c, *o);
  ASSERT_TRUE(r) << r.message();
  const auto& w0 = r->model.mlp_w0;
  const size_t H = r->model.hidden_size;
  size_t nonzero_open = 0;
  for (size_t g = 0; g < r->model.num_components; ++g) {
    for (size_t h = 0; h < H; ++h) {
      for (size_t col = 0; col < 73; ++col) {
        const float w = w0[(g * H + h) * 73 + col];
        if (!mask[g * 73 + col]) {
          EXPECT_EQ(w, 0.0f);
        }
        nonzero_open += mask[g * 73 + col] && w != 0.0f;
      }
    }
  }
  EXPECT_GT(nonzero_open, 0u);
  EXPECT_NE(r->model.notes.find("local pose inputs"), std::string::npos);
}

TEST(Train, GirthsAreReadFromTheMasks) {
  // A synthetic body at 160 x 200: its limbs are some pixels wide in every view.
  const auto dir = test::temp_dir("girths");
  SynthOptions so;
  so.width = 160;
  so.height = 200;
  so.frames = 4;
  so.held_out_frames = 1;
  so.gaussians = 20000;
  ASSERT_TRUE(make_synthetic_capture(dir / "capture", so));
  auto c = load_capture(dir / "capture");
  ASSERT_TRUE(c) << c.message();
  auto o = preset("tiny");
  ASSERT_TRUE(o);
  o->gaussians = 8000;
  auto p = initial_params(*o);
  ASSERT_TRUE(p) << p.message();
  auto before = measure_girths(*c, p->model, 1);
  ASSERT_TRUE(before) << before.message();
  ASSERT_EQ(before->size(), 8u);
  for (const auto& g : *before) {
    EXPECT_GT(g.template_m, 0.04) << g.name;
    if (g.joint == 16 || g.joint == 17) {
      // The walk keeps the upper arms against the torso in every view: never measured, never scaled.
      EXPECT_EQ(g.samples, 0u) << g.name;
      EXPECT_EQ(g.factor(), 1.0);
      continue;
    }
    EXPECT_GT(g.samples, 4u) << g.name;
    EXPECT_GT(g.factor(), 0.6) << g.name << ": the synthetic body and the template are alike";
    EXPECT_LT(g.factor(), 1.6) << g.name;
  }
  // Masks two pixels wider on each side: every limb reads about four pixels thicker.
  for (const auto& cam : c->cameras) {
    for (const auto& f : c->frames) {
      auto m = core::read_png(c->mask_path(cam.id, f.index));
      ASSERT_TRUE(m);
      core::ImageRGB8 grown = *m;
      for (int v = 0; v < m->height; ++v) {
        for (int u = 0; u < m->width; ++u) {
          uint8_t best = 0;
          for (int dv = -2; dv <= 2; ++dv) {
            for (int du = -2; du <= 2; ++du) {
              const int x = std::clamp(u + du, 0, m->width - 1), y = std::clamp(v + dv, 0, m->height - 1);
              best = std::max(best, m->pixels[(size_t(y) * m->width + x) * 3]);
            }
          }
          std::fill_n(grown.pixels.begin() + (size_t(v) * m->width + u) * 3, 3, best);
        }
      }
      ASSERT_TRUE(core::write_png(c->mask_path(cam.id, f.index), grown));
    }
  }
  auto wider = measure_girths(*c, p->model, 1);
  ASSERT_TRUE(wider) << wider.message();
  const double px_at_subject = 3.2 / c->cameras[0].camera.fx;  // metres a pixel at about the cameras' distance
  for (size_t l = 2; l < 8; ++l) {
    EXPECT_GT((*wider)[l].subject_m - (*before)[l].subject_m, 2 * px_at_subject) << (*before)[l].name;
    EXPECT_LT((*wider)[l].subject_m - (*before)[l].subject_m, 8 * px_at_subject) << (*before)[l].name;
  }
  // Scaling one limb: its Gaussians spread about its bone by the factor, the other side's stay.
  std::vector<LimbGirth> only_left_thigh = {{1, "left thigh", 1.25, 1.0, 10}};
  core::ModelData m = p->model;
  scale_girths(m, only_left_thigh);
  auto after = measure_girths(*c, m, 4);
  ASSERT_TRUE(after);
  EXPECT_NEAR((*after)[4].template_m / (*before)[4].template_m, 1.25, 0.04);  // the left thigh
  EXPECT_NEAR((*after)[5].template_m / (*before)[5].template_m, 1.0, 0.005);  // the right one
  EXPECT_NEAR((*after)[0].template_m / (*before)[0].template_m, 1.0, 0.005);  // an arm
}

TEST(Train, RigidHasNoPoseDependentCorrectives) {
  auto o = preset("tiny");
  ASSERT_TRUE(o);
  auto c = load_capture(tiny_capture());
  ASSERT_TRUE(c) << c.message();
  o->progress_bar = false;
  o->rigid = true;
  o->stage1_iterations = 30;
  o->stage2_iterations = 10;
  auto r = train::train(*c, *o);
  ASSERT_TRUE(r) << r.message();
  for (float w : r->model.mlp_w0) ASSERT_EQ(w, 0.0f);
  EXPECT_NE(r->model.notes.find("rigid"), std::string::npos);
  // Decoded at two poses, the canonical Gaussians carry the same correctives: only the skinning moves.
  Params p;
  p.model = r->model;
  p.opacity_logit.assign(p.model.opacity.size(), 0.0f);
  p.index_rows();
  DiffDecoder d;
  Cloud<float> a, b;
  d.forward(p, c->frames[0].pose, a);
  const Correctives first = d.correctives();
  d.forward(p, c->frames.back().pose, b);
  ASSERT_NE(c->frames[0].pose, c->frames.back().pose);
  EXPECT_EQ(first.dq, d.correctives().dq);
  EXPECT_EQ(first.dlog_s, d.correctives().dlog_s);
  EXPECT_EQ(first.dc, d.correctives().dc);
}

// The sanitizer build checks the refinement's memory and bookkeeping on a short run; how far the
// poses move is the release build's to check (600 iterations cost it about 16 s, ASan five times that).
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

// Pose refinement on a capture whose training poses are wrong by a known, zero-mean amount (the
// root shifted, both hips swung forwards or sideways, differently in each frame; a limb's twist is
// not what 64 x 80 pixels can show): the refined poses come back nearer the truth than the ones
// trained on; held-out frames are left as they were.
TEST(Train, PoseRefinementMovesMisfitPosesTowardsTheTruth) {
  auto truth = load_capture(tiny_capture());
  ASSERT_TRUE(truth) << truth.message();
  Capture c = *truth;
  std::mt19937 rng(12);
  std::uniform_real_distribution<float> u(-1, 1);
  const auto frames = c.training_frames();
  constexpr size_t kMoved = 7;
  // Root x, y, z; left hip x, z; right hip x, z.
  const size_t moved[kMoved] = {0, 1, 2, core::kBodyPose + 0, core::kBodyPose + 2, core::kBodyPose + 3, core::kBodyPose + 5};
  std::vector<std::array<float, kMoved>> offsets(frames.size());
  std::array<double, kMoved> mean{};
  for (auto& o : offsets) {
    for (size_t i = 0; i < kMoved; ++i) o[i] = i < 3 ? 0.03f * u(rng) : 0.12f * u(rng);  // metres, radians
    for (size_t i = 0; i < kMoved; ++i) mean[i] += o[i] / static_cast<double>(frames.size());
  }
  for (size_t r = 0; r < frames.size(); ++r) {
    for (size_t i = 0; i < kMoved; ++i) c.frames[frames[r]].pose[moved[i]] += offsets[r][i] - static_cast<float>(mean[i]);
  }
  auto error = [&](const std::vector<core::PoseParams>& poses, size_t from, size_t to) {
    double e = 0;
    for (size_t f : frames) {
      for (size_t i = from; i < to; ++i) e += std::abs(static_cast<double>(poses[f][moved[i]]) - truth->frames[f].pose[moved[i]]);
    }
    return e / static_cast<double>(frames.size() * (to - from));
  };
  std::vector<core::PoseParams> trained_on;
  for (const auto& f : c.frames) trained_on.push_back(f.pose);
  auto o = preset("tiny");
  ASSERT_TRUE(o);
  o->progress_bar = false;
  o->refine_poses = TrainOptions::Refine::kOn;
  o->stage1_iterations = kSanitized ? 60 : 600;
  o->stage2_iterations = 0;
  o->keep = 0;
  o->checkpoint = test::temp_dir("train-refine") / "ckpt.bin";
  auto r = train::train(c, *o);
  ASSERT_TRUE(r) << r.message();
  ASSERT_EQ(r->refined_poses.size(), c.frames.size());
  // The checkpoint carries the refinement: resumed at its end, the same poses come back.
  o->resume = true;
  auto resumed = train::train(c, *o);
  ASSERT_TRUE(resumed) << resumed.message();
  EXPECT_EQ(resumed->refined_poses, r->refined_poses);
  o->resume = false;
  o->checkpoint.clear();
  if (!kSanitized) {
    EXPECT_LT(error(r->refined_poses, 0, 3), 0.6 * error(trained_on, 0, 3)) << "root translation, metres";
    EXPECT_LT(error(r->refined_poses, 3, kMoved), 0.7 * error(trained_on, 3, kMoved)) << "hip swing, radians";
    EXPECT_GT(r->pose_rotation_max_deg, 2.0);
  }
  EXPECT_LE(r->pose_rotation_max_deg, o->max_pose_rotation * 180 / M_PI + 0.5);
  for (size_t f : c.held_out_frame_list()) EXPECT_EQ(r->refined_poses[f], c.frames[f].pose) << "held-out frame " << f;
  const Capture posed = with_refined_poses(c, *r);
  EXPECT_EQ(posed.frames[frames[3]].pose, r->refined_poses[frames[3]]);
  // Off, the poses are the capture's: nothing refined, nothing reported.
  o->refine_poses = TrainOptions::Refine::kOff;
  o->stage1_iterations = 20;
  auto off = train::train(c, *o);
  ASSERT_TRUE(off) << off.message();
  EXPECT_TRUE(off->refined_poses.empty());
}

// A random background behind each training view: the target is recomposited through the mask, so
// the model has to cover what the mask covers, in the mask's measure, and cannot lean on the
// background's colour. Trained so on the tiny capture, the model matches the views recomposited
// over black better than the same run on the capture's fixed white (measured: 31.6 against
// 31.1 dB), and leaves the background as clear (its opacity where the masks are empty, judged by
// rendering over white and over black; the synthetic masks are exact, so both are near zero).
TEST(Train, ARandomBackgroundTrainsAModelThatHoldsOnAnyBackground) {
  // The recomposition itself: covered pixels stay, uncovered ones take the new colour.
  const std::vector<uint8_t> alpha = {255, 0, 51};
  std::vector<float> rgb = {0.2f, 0.4f, 0.6f, 1.0f, 1.0f, 1.0f, 0.5f, 0.5f, 0.5f};
  recomposite(alpha, {1, 1, 1}, {0, 0.5f, 1}, rgb);
  EXPECT_EQ(rgb[0], 0.2f);
  EXPECT_EQ(rgb[2], 0.6f);
  EXPECT_FLOAT_EQ(rgb[3], 0.0f);
  EXPECT_FLOAT_EQ(rgb[4], 0.5f);
  EXPECT_FLOAT_EQ(rgb[5], 1.0f);
  EXPECT_EQ(rgb[6], 0.0f);  // 0.5 − 0.8, clamped at 0
  EXPECT_NEAR(rgb[7], 0.5f - 0.8f * 0.5f, 1e-6);
  EXPECT_NEAR(rgb[8], 0.5f, 1e-6);

  auto c = load_capture(tiny_capture());
  ASSERT_TRUE(c) << c.message();
  ASSERT_TRUE(c->joint_rest.empty()) << "synthetic: the default background stays fixed";
  struct Judged {
    double outside = 0;  // mean opacity where the mask is empty
    double mse_black = 0;  // against the views recomposited over black
  };
  auto judge = [&](const core::ModelData& model) {
    Params p;
    p.model = model;
    p.opacity_logit.assign(p.model.opacity.size(), 0.0f);
    p.index_rows();
    DiffDecoder d;
    DiffRasterizer<float> raster;
    Cloud<float> cloud;
    std::vector<float> white, black;
    Judged j;
    size_t outside = 0, pixels = 0;
    for (size_t ci : c->training_cameras()) {
      for (size_t f : c->training_frames()) {
        const auto& cam = c->cameras[ci];
        auto view = load_view(*c, ci, f);
        EXPECT_TRUE(view) << view.message();
        if (!view) return j;
        d.forward(p, c->frames[f].pose, cloud);
        raster.forward(cloud, cam.camera, {1, 1, 1}, white);
        raster.forward(cloud, cam.camera, {0, 0, 0}, black);
        const std::vector<float>& seen = view->image.rgb;
        for (size_t px = 0; px < view->mask.size(); ++px) {
          const float uncovered = 1.0f - view->mask[px];
          for (size_t ch = 0; ch < 3; ++ch) {
            // The view composited over black instead of the capture's background.
            const float target = std::max(0.0f, seen[3 * px + ch] - uncovered * c->background[ch]);
            const double e = std::clamp(black[3 * px + ch], 0.0f, 1.0f) - target;
            j.mse_black += e * e;
          }
          if (view->mask[px] != 0) continue;
          j.outside += 1.0 - (white[3 * px] - black[3 * px]);  // 1 − the transmittance left
          ++outside;
        }
        pixels += seen.size();
      }
    }
    j.outside /= static_cast<double>(std::max<size_t>(outside, 1));
    j.mse_black /= static_cast<double>(std::max<size_t>(pixels, 1));
    return j;
  };
  auto o = preset("tiny");
  ASSERT_TRUE(o);
  o->progress_bar = false;
  o->stage1_iterations = kSanitized ? 40 : 400;
  o->stage2_iterations = 0;
  o->keep = 0;
  o->background = TrainOptions::Background::kFixed;
  auto fixed = train::train(*c, *o);
  ASSERT_TRUE(fixed) << fixed.message();
  o->background = TrainOptions::Background::kRandom;
  std::vector<std::string> said;
  auto random = train::train(*c, *o, [&](const std::string& line) { said.push_back(line); });
  ASSERT_TRUE(random) << random.message();
  EXPECT_TRUE(std::any_of(said.begin(), said.end(), [](const std::string& l) { return l.find("random background") != std::string::npos; }));
  const Judged jf = judge(fixed->model), jr = judge(random->model);
  std::printf("opacity outside the masks: fixed %.4f, random %.4f; PSNR over black: fixed %.2f dB, random %.2f dB\n", jf.outside, jr.outside,
              -10 * std::log10(jf.mse_black), -10 * std::log10(jr.mse_black));
  // Without a view's mask there is nothing to recomposite: an error that names the file and the way out.
  const auto bare = test::temp_dir("train-no-mask");
  std::filesystem::copy(tiny_capture(), bare, std::filesystem::copy_options::recursive);
  auto copied = load_capture(bare);
  ASSERT_TRUE(copied) << copied.message();
  const auto gone = copied->mask_path(copied->cameras[copied->training_cameras()[0]].id, copied->frames[copied->training_frames()[0]].index);
  ASSERT_TRUE(std::filesystem::remove(gone));
  auto refused = train::train(*copied, *o);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.message().find(gone.filename().string()), std::string::npos) << refused.message();
  EXPECT_NE(refused.message().find("--fixed-background"), std::string::npos) << refused.message();
  if (!kSanitized) {
    EXPECT_LT(jr.mse_black, 0.95 * jf.mse_black);
    EXPECT_LT(jr.outside, 0.01);
    EXPECT_LT(jf.outside, 0.01);
  }
}

TEST(Figures, SweepPlotReadsTheBenchTableAndNamesWhatIsMissing) {
  const auto dir = test::temp_dir("train-sweep-plot");
  std::ofstream(dir / "sweep.csv") << "sweep,value,psnr_pose,model_mb\nK,1,27.1,1.5\nK,10,27.8,2.4\nG,64,27.0,2.0\nG,256,27.8,2.4\nB,8,27.2,1.9\n";
  ASSERT_TRUE(plot_sweeps(dir / "sweep.csv", dir / "sweep.png"));
  auto png = core::read_png(dir / "sweep.png");
  ASSERT_TRUE(png) << png.message();
  EXPECT_EQ(png->width, 3 * 400) << "one panel per sweep";
  std::ofstream(dir / "bad.csv") << "sweep,value,psnr\nK,1,27\n";
  EXPECT_NE(plot_sweeps(dir / "bad.csv", dir / "bad.png").message().find("model_mb"), std::string::npos);
  std::ofstream(dir / "nan.csv") << "sweep,value,psnr_pose,model_mb\nK,1,x,1\n";
  EXPECT_NE(plot_sweeps(dir / "nan.csv", dir / "bad.png").message().find(":2:"), std::string::npos);
  EXPECT_EQ(plot_sweeps(dir / "none.csv", dir / "bad.png").error().code, core::ErrorCode::kNotFound);
}

}  // namespace
