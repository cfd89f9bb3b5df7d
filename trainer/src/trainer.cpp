// The training loop (see trainer.h): Adam with per-group learning rates over the model's f32
// tensors, one random training view per iteration, resumable checkpoints, a CSV run log, a PNG
// plot of the curves, pruning between the stages; and the evaluation of an exported model.
#include "splatcast/train/trainer.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numeric>
#include <random>

#include "splatcast/core/decoder.h"
#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/pruning.h"
#include "splatcast/core/rasterizer.h"
#include "splatcast/train/loss.h"

namespace splatcast::train {
namespace {

using core::make_error;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct AdamGroup {
  const char* name;
  std::vector<float>* param;
  std::vector<float>* grad;
  double lr;
  std::vector<float> m, v;
};

struct Adam {
  std::vector<AdamGroup> groups;
  int64_t step = 0;

  void step_all(double lr_scale, core::ThreadPool* pool) {
    ++step;
    constexpr double b1 = 0.9, b2 = 0.999, eps = 1e-15;
    const double c1 = 1 - std::pow(b1, static_cast<double>(step)), c2 = 1 - std::pow(b2, static_cast<double>(step));
    for (AdamGroup& g : groups) {
      std::vector<float>& p = *g.param;
      const std::vector<float>& gr = *g.grad;
      if (g.m.size() != p.size()) {
        g.m.assign(p.size(), 0.0f);
        g.v.assign(p.size(), 0.0f);
      }
      const float lr = static_cast<float>(g.lr * lr_scale / c1);
      const float inv_c2 = static_cast<float>(1.0 / c2);
      core::run_parallel(pool, p.size(), 1 << 16, [&](size_t b, size_t e) {
        for (size_t i = b; i < e; ++i) {
          const float x = gr[i];
          g.m[i] = static_cast<float>(b1) * g.m[i] + static_cast<float>(1 - b1) * x;
          g.v[i] = static_cast<float>(b2) * g.v[i] + static_cast<float>(1 - b2) * x * x;
          p[i] -= lr * g.m[i] / (std::sqrt(g.v[i] * inv_c2) + static_cast<float>(eps));
        }
      });
    }
  }
};

// One Adam group per trained tensor of the contract, at its group's learning rate (TrainOptions::lr_GROUP).
void bind_groups(Adam& adam, Params& p, Grads& g, const TrainOptions& o) {
  adam.groups.clear();
#define SPLATCAST_GROUP(name, group) \
  adam.groups.push_back({#name, &trained(p, p.model.name), &g.name, o.lr_##group, {}, {}});
  SPLATCAST_TRAINED_TENSORS(SPLATCAST_GROUP)
#undef SPLATCAST_GROUP
}

}  // namespace

core::Result<Params> initial_params(const TrainOptions& o) {
  core::DemoAvatarOptions d;
  d.num_gaussians = o.gaussians;
  d.num_components = o.components;
  d.num_nodes = o.nodes;
  d.kept_per_attribute = o.gaussians;
  d.seed = o.seed;
  auto demo = core::make_demo_avatar(d);
  if (!demo) return demo.error();
  Params p;
  p.model = std::move(*demo);
  core::ModelData& m = p.model;
  const size_t n = m.num_gaussians(), G = m.num_components, B = o.features, H = o.hidden, Ns = m.num_nodes;
  m.feature_size = static_cast<uint32_t>(B);
  m.hidden_size = static_cast<uint32_t>(H);
  std::mt19937 rng(static_cast<uint32_t>(o.seed));
  std::normal_distribution<float> normal(0.0f, 1.0f);
  // Appearance and correctives are learned from the images: grey, no correctives, small random MLPs.
  std::fill(m.color.begin(), m.color.end(), 0.5f);
  m.mlp_w0.resize(G * H * 73);
  for (float& w : m.mlp_w0) w = normal(rng) * (1.0f / std::sqrt(73.0f));
  m.mlp_b0.assign(G * H, 0.05f);
  m.mlp_w1.resize(G * B * H);
  for (float& w : m.mlp_w1) w = normal(rng) * (0.5f / std::sqrt(static_cast<float>(H)));
  m.mlp_b1.assign(G * B, 0.0f);
  if (G == 1) m.uses_expression.assign(1, 1);
  std::vector<uint32_t> all(n);
  std::iota(all.begin(), all.end(), 0u);
  m.bs_rotation_index = m.bs_scale_index = m.bs_color_index = all;
  m.bs_rotation.assign(n * B * 4, 0.0f);
  m.bs_scale.assign(n * B * 3, 0.0f);
  m.bs_color.assign(n * B * 3, 0.0f);
  m.bs_node.assign(Ns * B * 3, 0.0f);
  p.opacity_logit.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const float op = std::clamp(m.opacity[k], 0.05f, 0.95f);
    p.opacity_logit[k] = std::log(op / (1 - op));
  }
  p.index_rows();
  return p;
}

namespace {

// ---- checkpoints ----
constexpr char kCheckpointMagic[8] = {'S', 'P', 'L', 'A', 'T', 'C', 'K', 'P'};

template <class V>
void put_vec(std::ofstream& out, const V& v) {
  const uint64_t n = v.size();
  out.write(reinterpret_cast<const char*>(&n), 8);
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(typename V::value_type)));
}
template <class V>
bool get_vec(std::ifstream& in, V& v, uint64_t max_count) {
  uint64_t n = 0;
  if (!in.read(reinterpret_cast<char*>(&n), 8) || n > max_count) return false;
  v.resize(n);
  return static_cast<bool>(in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(typename V::value_type))));
}

core::Status save_checkpoint(const std::filesystem::path& path, int stage, int iteration, const Adam& adam, const Params& p) {
  const auto tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return make_error("checkpoint {}: cannot write", path.string());
    out.write(kCheckpointMagic, 8);
    const int32_t header[3] = {1, stage, iteration};
    out.write(reinterpret_cast<const char*>(header), sizeof header);
    out.write(reinterpret_cast<const char*>(&adam.step), 8);
    for (const AdamGroup& g : adam.groups) {
      put_vec(out, *g.param);
      put_vec(out, g.m);
      put_vec(out, g.v);
    }
    put_vec(out, p.model.bs_rotation_index);
    put_vec(out, p.model.bs_scale_index);
    put_vec(out, p.model.bs_color_index);
    if (!out) return make_error("checkpoint {}: write failed", path.string());
  }
  std::filesystem::rename(tmp, path);
  return core::ok_status();
}

core::Status load_checkpoint(const std::filesystem::path& path, int& stage, int& iteration, Adam& adam, Params& p) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error("checkpoint {}: cannot open", path.string());
  char magic[8];
  int32_t header[3];
  if (!in.read(magic, 8) || std::memcmp(magic, kCheckpointMagic, 8) != 0) return make_error("checkpoint {}: not a Splatcast checkpoint", path.string());
  if (!in.read(reinterpret_cast<char*>(header), sizeof header) || header[0] != 1) return make_error("checkpoint {}: unsupported version", path.string());
  if (!in.read(reinterpret_cast<char*>(&adam.step), 8)) return make_error("checkpoint {}: truncated", path.string());
  const uint64_t cap = uint64_t{1} << 32;
  for (AdamGroup& g : adam.groups) {
    const size_t expected = g.param->size();
    if (!get_vec(in, *g.param, cap) || !get_vec(in, g.m, cap) || !get_vec(in, g.v, cap)) return make_error("checkpoint {}: truncated in {}", path.string(), g.name);
    const bool resized_ok = std::string_view(g.name).rfind("bs_", 0) == 0;  // pruned blendshapes are smaller
    if (g.param->size() != expected && !resized_ok) {
      return make_error("checkpoint {}: {} has {} values, this model {} (other options than the run that wrote it?)", path.string(), g.name,
                        g.param->size(), expected);
    }
  }
  if (!get_vec(in, p.model.bs_rotation_index, cap) || !get_vec(in, p.model.bs_scale_index, cap) || !get_vec(in, p.model.bs_color_index, cap)) {
    return make_error("checkpoint {}: truncated in the kept sets", path.string());
  }
  for (const auto* idx : {&p.model.bs_rotation_index, &p.model.bs_scale_index, &p.model.bs_color_index}) {
    for (uint32_t k : *idx) {
      if (k >= p.model.num_gaussians()) return make_error("checkpoint {}: a kept index is out of range", path.string());
    }
  }
  p.index_rows();
  stage = header[1];
  iteration = header[2];
  return core::ok_status();
}

// ---- the run log and its plot ----
struct LogRow {
  int stage, iteration;
  double loss, l1, dssim, psnr, seconds;
};

void draw_plot(const std::vector<LogRow>& rows, const std::filesystem::path& path) {
  if (rows.size() < 2) return;
  core::ImageRGB8 img;
  img.width = 720;
  img.height = 360;
  img.pixels.assign(static_cast<size_t>(img.width * img.height * 3), 255);
  auto put = [&](int x, int y, std::array<uint8_t, 3> c) {
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
    for (int k = 0; k < 3; ++k) img.pixels[static_cast<size_t>((y * img.width + x) * 3 + k)] = c[static_cast<size_t>(k)];
  };
  const int left = 40, right = img.width - 40, top = 20, bottom = img.height - 30;
  for (int x = left; x <= right; ++x) put(x, bottom, {0, 0, 0});
  for (int y = top; y <= bottom; ++y) {
    put(left, y, {0, 0, 0});
    put(right, y, {0, 0, 0});
  }
  double lo = 1e9, hi = -1e9, plo = 1e9, phi = -1e9;
  for (const auto& r : rows) {
    lo = std::min(lo, std::log10(r.loss));
    hi = std::max(hi, std::log10(r.loss));
    plo = std::min(plo, r.psnr);
    phi = std::max(phi, r.psnr);
  }
  const double total = rows.size() - 1;
  auto line = [&](auto value, double vmin, double vmax, std::array<uint8_t, 3> color) {
    int px = -1, py = -1;
    for (size_t i = 0; i < rows.size(); ++i) {
      const int x = left + static_cast<int>((right - left) * i / total);
      const double t = vmax > vmin ? (value(rows[i]) - vmin) / (vmax - vmin) : 0.5;
      const int y = bottom - static_cast<int>((bottom - top) * t);
      if (px >= 0) {
        const int steps = std::max(std::abs(x - px), std::abs(y - py)) + 1;
        for (int s = 0; s <= steps; ++s) put(px + (x - px) * s / steps, py + (y - py) * s / steps, color);
      }
      px = x;
      py = y;
    }
  };
  line([](const LogRow& r) { return std::log10(r.loss); }, lo, hi, {200, 40, 40});   // loss (log), red
  line([](const LogRow& r) { return r.psnr; }, plo, phi, {40, 90, 200});             // PSNR, blue
  // Stage boundary.
  for (size_t i = 1; i < rows.size(); ++i) {
    if (rows[i].stage != rows[i - 1].stage) {
      const int x = left + static_cast<int>((right - left) * i / total);
      for (int y = top; y <= bottom; y += 3) put(x, y, {120, 120, 120});
    }
  }
  (void)core::write_png(path, img);
}

std::string bar(double fraction, int width = 24) {
  const int full = static_cast<int>(fraction * width + 0.5);
  std::string s;
  for (int i = 0; i < width; ++i) s += i < full ? "#" : ".";
  return s;
}

std::string duration(double s) {
  if (s < 60) return fmt::format("{:.0f}s", s);
  if (s < 3600) return fmt::format("{:.0f}m{:02.0f}s", std::floor(s / 60), std::fmod(s, 60));
  return fmt::format("{:.0f}h{:02.0f}m", std::floor(s / 3600), std::fmod(s / 60, 60));
}

}  // namespace

core::Result<TrainOptions> preset(const std::string& name) {
  TrainOptions o;
  if (name == "small") return o;
  if (name == "tiny") {  // tests: seconds
    o.gaussians = 2000;
    o.components = 16;
    o.nodes = 200;
    o.keep = 400;
    o.stage1_iterations = 300;
    o.stage2_iterations = 100;
    return o;
  }
  if (name == "paper") {
    o.gaussians = 200000;
    o.components = 256;
    o.nodes = 10000;
    o.keep = 20000;
    o.stage1_iterations = 60000;
    o.stage2_iterations = 20000;
    return o;
  }
  return make_error("unknown preset '{}' (tiny, small, paper)", name);
}

core::Result<TrainResult> train(const Capture& capture, const TrainOptions& o, const std::function<void(const std::string&)>& say_fn) {
  auto say = [&](const std::string& s) {
    if (say_fn) say_fn(s);
  };
  if (o.components < 1 || o.gaussians < o.components || o.nodes < 1 || o.nodes > o.gaussians) {
    return make_error("train: need 1 <= components <= gaussians and 1 <= nodes <= gaussians");
  }
  if (o.features < 1 || o.features > 64 || o.hidden < 1 || o.hidden > 256) return make_error("train: features must be 1..64 and hidden 1..256");
  const auto t0 = Clock::now();
  auto params_or = initial_params(o);
  if (!params_or) return params_or.error();
  Params p = std::move(*params_or);
  say(fmt::format("train: {} Gaussians, {} components (B={}, H={}), {} nodes; {} training cameras × {} frames", p.model.num_gaussians(),
                  p.model.num_components, p.model.feature_size, p.model.hidden_size, p.model.num_nodes, capture.training_cameras().size(),
                  capture.training_frames().size()));
  // Training views, decoded once and kept as 8-bit.
  struct View {
    size_t camera, frame;
    std::vector<uint8_t> rgb;
  };
  std::vector<View> views;
  for (size_t c : capture.training_cameras()) {
    for (size_t f : capture.training_frames()) {
      auto img = core::read_png(capture.image_path(capture.cameras[c].id, capture.frames[f].index));
      if (!img) return img.error();
      views.push_back({c, f, std::move(img->pixels)});
    }
  }
  say(fmt::format("train: {} training views loaded in {:.1f} s", views.size(), seconds_since(t0)));

  core::ThreadPool& pool = core::ThreadPool::shared();
  DiffDecoder decoder(&pool);
  DiffRasterizer<float> raster(&pool);
  Grads grads;
  grads.zero_like(p);
  Adam adam;
  bind_groups(adam, p, grads, o);
  int stage = 1, start = 0;
  if (o.resume && !o.checkpoint.empty() && std::filesystem::exists(o.checkpoint)) {
    if (auto s = load_checkpoint(o.checkpoint, stage, start, adam, p); !s) return s.error();
    grads.zero_like(p);  // pruned blendshapes come back smaller; the groups point at the same vectors
    say(fmt::format("train: resumed from {} at stage {}, iteration {}", o.checkpoint.string(), stage, start));
  }
  std::vector<LogRow> log;
  std::ofstream csv;
  if (!o.log_csv.empty()) {
    const bool append = o.resume && std::filesystem::exists(o.log_csv);
    csv.open(o.log_csv, append ? std::ios::app : std::ios::trunc);
    if (!csv) return make_error("train: cannot write the run log {}", o.log_csv.string());
    if (!append) csv << "stage,iteration,loss,l1,dssim,psnr,seconds\n";
  }
  std::mt19937_64 rng(o.seed * 7919 + static_cast<uint64_t>(start) + static_cast<uint64_t>(stage) * 1000003);
  const bool tty = isatty(2);
  Cloud<float> cloud, dcloud;
  Correctives dcorr;
  std::vector<float> image, target, gimg;
  double ema_loss = 0, ema_mse = 0;
  int ema_count = 0;
  const int total_iterations = o.stage1_iterations + (o.keep > 0 || o.stage2_iterations > 0 ? o.stage2_iterations : 0);
  auto training_poses = [&] {
    std::vector<core::PoseParams> poses;
    for (size_t f : capture.training_frames()) poses.push_back(capture.frames[f].pose);
    return poses;
  };

  const int first_done = stage == 1 ? start : stage == 2 ? o.stage1_iterations + start : total_iterations;
  for (; stage <= 2; ++stage, start = 0) {
    const int iterations = stage == 1 ? o.stage1_iterations : o.stage2_iterations;
    if (stage == 2 && start == 0) {
      if (o.keep > 0 && o.keep < p.model.num_gaussians()) {
        // Variance pruning: the K Gaussians per attribute whose corrective varies most.
        core::ModelData snapshot = p.model;
        for (size_t k = 0; k < snapshot.opacity.size(); ++k) snapshot.opacity[k] = 1.0f / (1.0f + std::exp(-p.opacity_logit[k]));
        const auto poses = training_poses();
        // A pruned Gaussian loses its corrective: fold its mean over the training poses into the
        // base parameters first, so only the pose-dependent part goes.
        const size_t n = p.model.num_gaussians();
        std::vector<double> mean_q(4 * n, 0.0), mean_s(3 * n, 0.0), mean_c(3 * n, 0.0);
        for (const auto& pose : poses) {
          decoder.forward(p, pose, cloud);
          const Correctives& corr = decoder.correctives();
          for (size_t i = 0; i < 4 * n; ++i) mean_q[i] += corr.dq[i] / static_cast<double>(poses.size());
          for (size_t i = 0; i < 3 * n; ++i) {
            mean_s[i] += corr.dlog_s[i] / static_cast<double>(poses.size());
            mean_c[i] += corr.dc[i] / static_cast<double>(poses.size());
          }
        }
        auto pruned = core::prune_blendshapes(snapshot, poses, {o.keep, o.keep, o.keep});
        if (!pruned) return pruned.error();
        p.model.bs_rotation_index = pruned->bs_rotation_index;
        p.model.bs_rotation = pruned->bs_rotation;
        p.model.bs_scale_index = pruned->bs_scale_index;
        p.model.bs_scale = pruned->bs_scale;
        p.model.bs_color_index = pruned->bs_color_index;
        p.model.bs_color = pruned->bs_color;
        const std::vector<uint32_t> old_rot = p.row_rotation, old_scale = p.row_scale, old_color = p.row_color;
        p.index_rows();
        for (size_t k = 0; k < n; ++k) {
          if (old_rot[k] != Params::kNoRow && p.row_rotation[k] == Params::kNoRow) {
            for (size_t a = 0; a < 4; ++a) p.model.rotation[4 * k + a] += static_cast<float>(mean_q[4 * k + a]);
          }
          for (size_t a = 0; a < 3; ++a) {
            if (old_scale[k] != Params::kNoRow && p.row_scale[k] == Params::kNoRow) p.model.log_scale[3 * k + a] += static_cast<float>(mean_s[3 * k + a]);
            if (old_color[k] != Params::kNoRow && p.row_color[k] == Params::kNoRow) p.model.color[3 * k + a] += static_cast<float>(mean_c[3 * k + a]);
          }
        }
        grads.zero_like(p);
        for (AdamGroup& g : adam.groups) {
          if (std::string_view(g.name).rfind("bs_", 0) == 0 && g.name != std::string_view("bs_node")) g.m.clear(), g.v.clear();
        }
        say(fmt::format("train: pruned the blendshapes to {} of {} rows per attribute", o.keep, p.model.num_gaussians()));
      }
      if (iterations > 0) say("train: stage 2 (fine-tune without the corrective constraint)");
    }
    const int done_before = stage == 1 ? 0 : o.stage1_iterations;
    for (int it = start; it < iterations; ++it) {
      const View& v = views[rng() % views.size()];
      const core::Camera& camera = capture.cameras[v.camera].camera;
      const core::PoseParams& pose = capture.frames[v.frame].pose;
      decoder.forward(p, pose, cloud);
      raster.forward(cloud, camera, {capture.background[0], capture.background[1], capture.background[2]}, image);
      target.resize(v.rgb.size());
      for (size_t i = 0; i < v.rgb.size(); ++i) target[i] = static_cast<float>(v.rgb[i]) / 255.0f;
      const ImageLoss l = image_loss(image, target, camera.width, camera.height, o.lambda_ssim, &gimg);
      dcloud.resize(cloud.size());
      raster.backward(gimg, dcloud);
      // Regularisers on the decoded correctives and scales.
      const Correctives& corr = decoder.correctives();
      const size_t n = cloud.size();
      dcorr.dq.assign(4 * n, 0.0f);
      dcorr.dlog_s.assign(3 * n, 0.0f);
      dcorr.dc.assign(3 * n, 0.0f);
      if (stage == 1 && o.lambda_corrective > 0) {
        const float w = static_cast<float>(o.lambda_corrective / static_cast<double>(n));
        auto sgn = [](float x) { return x > 0 ? 1.0f : (x < 0 ? -1.0f : 0.0f); };
        for (size_t i = 0; i < 4 * n; ++i) dcorr.dq[i] = 0.02f * w * sgn(corr.dq[i]);
        for (size_t i = 0; i < 3 * n; ++i) {
          dcorr.dlog_s[i] = w * sgn(corr.dlog_s[i]);
          dcorr.dc[i] = 0.002f * w * sgn(corr.dc[i]);
        }
      }
      grads.zero_like(p);
      // Scale penalty on the decoded scales (base and corrective alike).
      if (o.lambda_scale > 0) {
        const float w = static_cast<float>(o.lambda_scale / static_cast<double>(n));
        for (size_t k = 0; k < n; ++k) {
          for (int a = 0; a < 3; ++a) {
            const size_t i = 3 * k + static_cast<size_t>(a);
            const float s = std::exp(p.model.log_scale[i] + corr.dlog_s[i]);
            if (s > o.max_scale) {
              dcorr.dlog_s[i] += w * s;
              grads.log_scale[i] += w * s;
            }
          }
        }
      }
      decoder.backward(p, dcloud, grads, &dcorr);
      // Learning rates decay exponentially to 10% over the run.
      const double progress = static_cast<double>(done_before + it) / std::max(1, total_iterations);
      adam.step_all(std::pow(0.1, progress), &pool);
      ema_loss += l.total;
      ema_mse += l.mse;
      ++ema_count;
      const bool last = it + 1 == iterations;
      if ((it + 1) % o.log_every == 0 || last) {
        const double loss = ema_loss / ema_count, mse = ema_mse / ema_count;
        const double psnr = 10 * std::log10(1.0 / std::max(mse, 1e-12));
        ema_loss = ema_mse = 0;
        ema_count = 0;
        const double elapsed = seconds_since(t0);
        log.push_back({stage, it + 1, loss, l.l1, l.dssim, psnr, elapsed});
        if (csv) csv << fmt::format("{},{},{:.6f},{:.6f},{:.6f},{:.3f},{:.1f}\n", stage, it + 1, loss, l.l1, l.dssim, psnr, elapsed) << std::flush;
        const int done = done_before + it + 1;
        const double rate = (done - first_done) / std::max(elapsed, 1e-9);  // this process's iterations per second
        const double eta = (total_iterations - done) / std::max(rate, 1e-9);
        const std::string line = fmt::format("stage {} [{}] {}/{}  loss {:.4f}  psnr {:.2f} dB  {:.0f} it/s  eta {}", stage,
                                             bar(static_cast<double>(done) / total_iterations), done, total_iterations, loss, psnr,
                                             rate, duration(eta));
        if (o.progress_bar && tty) {
          fmt::print(stderr, "\r{}\x1b[K", line);
          if (last) fmt::print(stderr, "\n");
        } else if (o.progress_bar && ((it + 1) % (o.log_every * 10) == 0 || last)) {
          say(line);
        }
      }
      if (!o.checkpoint.empty() && ((it + 1) % o.checkpoint_every == 0 || last)) {
        if (auto s = save_checkpoint(o.checkpoint, last ? stage + 1 : stage, last ? 0 : it + 1, adam, p); !s) return s.error();
      }
    }
  }
  if (!o.plot_png.empty()) draw_plot(log, o.plot_png);
  TrainResult r;
  r.model = p.model;
  for (size_t k = 0; k < r.model.opacity.size(); ++k) r.model.opacity[k] = 1.0f / (1.0f + std::exp(-p.opacity_logit[k]));
  r.model.generator = "splatcast-train";
  r.model.training_set = capture.name;
  r.model.seed = o.seed;
  r.model.name = capture.name;
  r.seconds = seconds_since(t0);
  if (!log.empty()) {
    r.final_loss = log.back().loss;
    r.final_psnr = log.back().psnr;
  }
  return r;
}

core::Result<EvalResult> evaluate(const Capture& capture, const std::filesystem::path& model_file, const std::filesystem::path& out_dir, int stride) {
  auto model = core::ModelReader::open(model_file);
  if (!model) return model.error();
  core::Decoder decoder(*model);
  core::Rasterizer raster;
  core::GaussianCloud cloud;
  EvalResult r;
  if (!out_dir.empty()) std::filesystem::create_directories(out_dir);
  double decode_ms = 0;
  size_t decodes = 0;
  std::map<std::string, size_t> written;  // side-by-sides per split
  auto view = [&](size_t c, size_t f, double& psnr_sum, double& ssim_sum, double& subject_sum, size_t& count, const char* split) -> core::Status {
    const auto& cam = capture.cameras[c];
    auto gt = core::read_png(capture.image_path(cam.id, capture.frames[f].index));
    if (!gt) return gt.error();
    auto mask = core::read_png(capture.mask_path(cam.id, capture.frames[f].index));
    if (!mask) return mask.error();
    size_t covered = 0;
    for (size_t p = 0; p < mask->pixels.size() / 3; ++p) covered += mask->pixels[3 * p] > 127 ? 1 : 0;
    if (covered == 0) {
      ++r.empty_views;
      return core::ok_status();
    }
    core::DecodeTimings t;
    decoder.decode(capture.frames[f].pose, cloud, &t);
    decode_ms += t.total_ms;
    ++decodes;
    core::ImageF img;
    raster.render(cloud, cam.camera, {capture.background}, img);
    const core::ImageRGB8 out = core::to_rgb8(img);
    psnr_sum += std::min(core::psnr(*gt, out), 99.0);
    ssim_sum += core::ssim(*gt, out);
    double se = 0;
    for (size_t p = 0; p < mask->pixels.size() / 3; ++p) {
      if (mask->pixels[3 * p] <= 127) continue;
      for (size_t ch = 0; ch < 3; ++ch) {
        const double d = static_cast<double>(gt->pixels[3 * p + ch]) - static_cast<double>(out.pixels[3 * p + ch]);
        se += d * d;
      }
    }
    const double mse = se / (3.0 * static_cast<double>(covered));
    subject_sum += mse > 0 ? std::min(10 * std::log10(255.0 * 255.0 / mse), 99.0) : 99.0;
    ++count;
    if (!out_dir.empty() && written[split] < 8 && count % 3 == 1) {
      core::ImageRGB8 err = out;
      for (size_t i = 0; i < err.pixels.size(); ++i) err.pixels[i] = static_cast<uint8_t>(std::min(255, 4 * std::abs(int{gt->pixels[i]} - int{out.pixels[i]})));
      const core::ImageRGB8 side = core::hstack({&*gt, &out, &err});
      if (auto s = core::write_png(out_dir / fmt::format("{}_{}_{:05d}.png", split, cam.id, capture.frames[f].index), side); !s) return s;
      ++written[split];
    }
    return core::ok_status();
  };
  const auto train_frames = capture.training_frames();
  for (size_t c : capture.held_out_camera_list()) {
    for (size_t i = 0; i < train_frames.size(); i += static_cast<size_t>(std::max(1, stride))) {
      if (auto s = view(c, train_frames[i], r.psnr_heldout_camera, r.ssim_heldout_camera, r.psnr_subject_camera, r.views_camera, "camera"); !s) {
        return s.error();
      }
    }
  }
  const auto held_frames = capture.held_out_frame_list();
  for (size_t c : capture.training_cameras()) {
    for (size_t i = 0; i < held_frames.size(); i += static_cast<size_t>(std::max(1, stride / 2))) {
      if (auto s = view(c, held_frames[i], r.psnr_heldout_pose, r.ssim_heldout_pose, r.psnr_subject_pose, r.views_pose, "pose"); !s) {
        return s.error();
      }
    }
  }
  if (r.views_camera) {
    r.psnr_heldout_camera /= static_cast<double>(r.views_camera);
    r.ssim_heldout_camera /= static_cast<double>(r.views_camera);
    r.psnr_subject_camera /= static_cast<double>(r.views_camera);
  }
  if (r.views_pose) {
    r.psnr_heldout_pose /= static_cast<double>(r.views_pose);
    r.ssim_heldout_pose /= static_cast<double>(r.views_pose);
    r.psnr_subject_pose /= static_cast<double>(r.views_pose);
  }
  r.decode_ms = decodes ? decode_ms / static_cast<double>(decodes) : 0;
  return r;
}

}  // namespace splatcast::train
