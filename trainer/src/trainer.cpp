// The training loop (see trainer.h): Adam with per-group learning rates over the model's f32
// tensors, one random training view per iteration, resumable checkpoints, a CSV run log, a PNG
// plot of the curves, pruning between the stages; and the evaluation of an exported model.
#include "splatcast/train/trainer.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numeric>
#include <random>

#include "splatcast/cli/args.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/pruning.h"
#include "splatcast/core/rasterizer.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/train/body_fit.h"
#include "splatcast/train/figures.h"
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

// Per-frame corrections of the training frames' poses (TrainOptions::refine_poses): a row of 69
// values a frame (kRefinedPoseParams), each row its own Adam state (a frame's gradient comes only
// when one of its views is drawn, so rows are stepped when visited, with their own step count).
struct PoseRefiner {
  size_t frames = 0;
  std::vector<float> offset, m, v;  // [frames, 69]
  std::vector<int32_t> steps;       // [frames]

  void reset(size_t n) {
    frames = n;
    offset.assign(n * kRefinedPoseParams, 0.0f);
    m = v = offset;
    steps.assign(n, 0);
  }
  core::PoseParams apply(size_t row, const core::PoseParams& fitted) const {
    core::PoseParams p = fitted;
    for (size_t i = 0; i < kRefinedPoseParams; ++i) p[i] += offset[row * kRefinedPoseParams + i];
    return p;
  }
  void step(size_t row, std::span<const float, kRefinedPoseParams> grad, double lr_scale, const TrainOptions& o) {
    constexpr double b1 = 0.9, b2 = 0.999, eps = 1e-12;
    const int32_t t = ++steps[row];
    const double c1 = 1 - std::pow(b1, t), c2 = 1 - std::pow(b2, t);
    float* x = &offset[row * kRefinedPoseParams];
    for (size_t i = 0; i < kRefinedPoseParams; ++i) {
      float& mi = m[row * kRefinedPoseParams + i];
      float& vi = v[row * kRefinedPoseParams + i];
      mi = static_cast<float>(b1 * mi + (1 - b1) * grad[i]);
      vi = static_cast<float>(b2 * vi + (1 - b2) * grad[i] * grad[i]);
      const double lr = (i < 3 ? o.lr_pose_translation : o.lr_pose_rotation) * lr_scale;
      x[i] -= static_cast<float>(lr * (mi / c1) / (std::sqrt(vi / c2) + eps));
    }
    // The gauge: the mean correction over the frames is zero (the shape, not the poses, takes a
    // bias common to every frame); then each frame's bounds.
    for (size_t i = 0; i < kRefinedPoseParams; ++i) {
      double mean = 0;
      for (size_t f = 0; f < frames; ++f) mean += offset[f * kRefinedPoseParams + i];
      mean /= static_cast<double>(frames);
      for (size_t f = 0; f < frames; ++f) offset[f * kRefinedPoseParams + i] -= static_cast<float>(mean);
    }
    for (size_t f = 0; f < frames; ++f) {
      float* r = &offset[f * kRefinedPoseParams];
      clamp_norm(r, o.max_pose_translation);
      for (size_t j = 3; j < kRefinedPoseParams; j += 3) clamp_norm(r + j, o.max_pose_rotation);
    }
  }
  static void clamp_norm(float* a, double limit) {
    const double n = std::sqrt(double{a[0]} * a[0] + double{a[1]} * a[1] + double{a[2]} * a[2]);
    if (n <= limit) return;
    for (int k = 0; k < 3; ++k) a[k] = static_cast<float>(a[k] * limit / n);
  }
};

}  // namespace

void retarget_template(core::ModelData& m, std::span<const float> to) {
  const std::vector<float> from = m.joint_rest;
  const size_t J = m.parents.size();
  if (to.size() != from.size() || J * 3 != from.size()) return;
  const auto at = [](std::span<const float> r, size_t j) { return core::Vec3d(r[3 * j], r[3 * j + 1], r[3 * j + 2]); };
  // The one child each joint's bone points to (-1: none, or several: the pelvis, the chest).
  std::vector<int> child(J, -1), children(J, 0);
  for (size_t j = 1; j < J; ++j) {
    const auto p = static_cast<size_t>(m.parents[j]);
    ++children[p];
    child[p] = static_cast<int>(j);
  }
  const double leg0 = J > 7 ? leg_length(from) : 0.0;
  const double s = leg0 > 0 ? leg_length(to) / leg0 : 1.0;
  const auto moved = [&](size_t j, const core::Vec3d& p) -> core::Vec3d {
    const core::Vec3d d = p - at(from, j);
    if (children[j] == 1) {
      const auto c = static_cast<size_t>(child[j]);
      const double l0 = (at(from, c) - at(from, j)).norm(), l = (at(to, c) - at(to, j)).norm();
      if (l0 > 1e-6) {
        const core::Vec3d a = (at(from, c) - at(from, j)) / l0;
        return at(to, j) + s * (d - d.dot(a) * a) + (l / l0) * d.dot(a) * a;  // girth with the body, length with the bone
      }
    }
    return at(to, j) + s * d;
  };
  const size_t n = m.num_gaussians();
  for (size_t k = 0; k < n; ++k) {
    const core::Vec3d p(m.position[3 * k], m.position[3 * k + 1], m.position[3 * k + 2]);
    core::Vec3d q = core::Vec3d::Zero();
    double wsum = 0;
    for (size_t i = 0; i < 4; ++i) {
      const double w = m.skin_weight[4 * k + i];
      if (w <= 0) continue;
      q += w * moved(m.skin_joint[4 * k + i], p);
      wsum += w;
    }
    if (wsum > 0) q /= wsum;
    for (size_t a = 0; a < 3; ++a) m.position[3 * k + a] = static_cast<float>(q[a]);
    for (size_t a = 0; a < 3; ++a) m.log_scale[3 * k + a] += static_cast<float>(std::log(s));
  }
  m.joint_rest.assign(to.begin(), to.end());
}

namespace {

constexpr std::pair<int, int> kLimbs[] = {{16, 18}, {17, 19}, {18, 20}, {19, 21}, {1, 4}, {2, 5}, {4, 7}, {5, 8}};
const char* const kLimbNames[] = {"left upper arm", "right upper arm", "left forearm", "right forearm", "left thigh", "right thigh", "left shin", "right shin"};

core::Vec3d joint_at(std::span<const float> r, size_t j) { return core::Vec3d(r[3 * j], r[3 * j + 1], r[3 * j + 2]); }

// The template's limb: twice the 80th percentile of the distances from the bone of the Gaussians
// mostly skinned to it in the middle 60 % of its length, plus their typical size.
double template_girth(const core::ModelData& m, int joint, int child) {
  const core::Vec3d a = joint_at(m.joint_rest, static_cast<size_t>(joint)), b = joint_at(m.joint_rest, static_cast<size_t>(child));
  const double len = (b - a).norm();
  if (len < 1e-6) return 0;
  const core::Vec3d axis = (b - a) / len;
  std::vector<double> r;
  for (size_t k = 0; k < m.num_gaussians(); ++k) {
    size_t best = 0;
    for (size_t i = 1; i < 4; ++i) best = m.skin_weight[4 * k + i] > m.skin_weight[4 * k + best] ? i : best;
    if (static_cast<int>(m.skin_joint[4 * k + best]) != joint || m.skin_weight[4 * k + best] < 0.5f) continue;
    const core::Vec3d d = core::Vec3d(m.position[3 * k], m.position[3 * k + 1], m.position[3 * k + 2]) - a;
    const double along = d.dot(axis) / len;
    if (along < 0.2 || along > 0.8) continue;
    const double size = std::exp((m.log_scale[3 * k] + m.log_scale[3 * k + 1] + m.log_scale[3 * k + 2]) / 3.0);
    r.push_back((d - d.dot(axis) * axis).norm() + size);
  }
  if (r.size() < 5) return 0;
  return 2 * cli::percentile(r, 0.8);
}

}  // namespace

core::Result<std::vector<LimbGirth>> measure_girths(const Capture& capture, const core::ModelData& m, int frame_stride) {
  std::vector<LimbGirth> out;
  if (m.joint_rest.size() != 3 * core::kNumJoints) return make_error("girths: the model is not on the 55-joint skeleton");
  for (size_t l = 0; l < std::size(kLimbs); ++l) {
    out.push_back({kLimbs[l].first, kLimbNames[l], 0, template_girth(m, kLimbs[l].first, kLimbs[l].second), 0});
  }
  std::vector<std::vector<double>> widths(std::size(kLimbs));
  std::vector<core::Affine34> skin(core::kNumJoints);
  std::vector<core::Mat34d> global(core::kNumJoints);
  const auto frames = capture.training_frames();
  for (size_t fi = 0; fi < frames.size(); fi += static_cast<size_t>(std::max(1, frame_stride))) {
    const auto& frame = capture.frames[frames[fi]];
    core::forward_kinematics(frame.pose, m.parents, m.joint_rest, skin, global);
    for (size_t c : capture.training_cameras()) {
      const core::Camera& cam = capture.cameras[c].camera;
      auto mask = core::read_png(capture.mask_path(capture.cameras[c].id, frame.index));
      if (!mask) return mask.error();
      if (mask->width != cam.width || mask->height != cam.height) return make_error("girths: camera '{}': the mask is not the camera's size", capture.cameras[c].id);
      const auto inside = [&](double u, double v) {
        if (u < 0 || v < 0 || u >= cam.width || v >= cam.height) return false;
        return mask->pixels[3 * (static_cast<size_t>(v) * static_cast<size_t>(cam.width) + static_cast<size_t>(u))] > 127;
      };
      const auto to_camera = [&](const core::Vec3d& p) {
        const auto& r = cam.rotation;
        return core::Vec3d(r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + cam.translation[0], r[3] * p[0] + r[4] * p[1] + r[5] * p[2] + cam.translation[1],
                           r[6] * p[0] + r[7] * p[1] + r[8] * p[2] + cam.translation[2]);
      };
      // Every body bone in this view (behind the camera: left out), to tell a limb's own width
      // from a run that crossed into another part (an arm against the torso, two thighs together).
      std::array<std::array<double, 4>, core::kNumPosedJoints> bones{};
      std::array<bool, core::kNumPosedJoints> shown_bone{};
      std::array<core::Vec3d, core::kNumPosedJoints> cam_joint;
      for (int j = 0; j < core::kNumPosedJoints; ++j) cam_joint[static_cast<size_t>(j)] = to_camera(global[static_cast<size_t>(j)].col(3));
      const auto pixel = [&](const core::Vec3d& q) { return std::array<double, 2>{cam.fx * q[0] / q[2] + cam.cx, cam.fy * q[1] / q[2] + cam.cy}; };
      for (int j = 1; j < core::kNumPosedJoints; ++j) {
        const auto& a = cam_joint[static_cast<size_t>(m.parents[static_cast<size_t>(j)])];
        const auto& b = cam_joint[static_cast<size_t>(j)];
        shown_bone[static_cast<size_t>(j)] = a[2] > 0.1 && b[2] > 0.1;
        if (!shown_bone[static_cast<size_t>(j)]) continue;
        const auto pa = pixel(a), pb = pixel(b);
        bones[static_cast<size_t>(j)] = {pa[0], pa[1], pb[0], pb[1]};
      }
      const auto crosses = [](const std::array<double, 4>& s, const std::array<double, 4>& t) {
        const auto side = [](double ax, double ay, double bx, double by, double px, double py) { return (bx - ax) * (py - ay) - (by - ay) * (px - ax); };
        const double d1 = side(s[0], s[1], s[2], s[3], t[0], t[1]), d2 = side(s[0], s[1], s[2], s[3], t[2], t[3]);
        const double d3 = side(t[0], t[1], t[2], t[3], s[0], s[1]), d4 = side(t[0], t[1], t[2], t[3], s[2], s[3]);
        return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
      };
      for (size_t l = 0; l < std::size(kLimbs); ++l) {
        // The limb is the bone from its child's parent: projected above with the others.
        const auto limb = static_cast<size_t>(kLimbs[l].second);
        if (!shown_bone[limb]) continue;
        const core::Vec3d& a = cam_joint[static_cast<size_t>(kLimbs[l].first)];
        const core::Vec3d& b = cam_joint[limb];
        const auto [ua, va, ub, vb] = bones[limb];
        const double zm = 0.5 * (a[2] + b[2]);
        const double shown = std::hypot(ub - ua, vb - va), full = cam.fx * (b - a).norm() / zm;
        if (shown < 0.6 * full || shown < 4) continue;  // foreshortened: its width is not across it
        const double um = 0.5 * (ua + ub), vm = 0.5 * (va + vb);
        if (!inside(um, vm)) continue;
        const double nu = -(vb - va) / shown, nv = (ub - ua) / shown;  // across the bone
        const double limit = cam.fx * 0.4 / zm;                          // no limb is 80 cm across
        double run[2] = {0, 0};
        bool clipped = false;
        for (int side = 0; side < 2; ++side) {
          const double sgn = side ? -1.0 : 1.0;
          double t = 0;
          while (t < limit && inside(um + sgn * t * nu, vm + sgn * t * nv)) t += 0.5;
          clipped = clipped || t >= limit;
          run[side] = t;
        }
        if (clipped) continue;
        const std::array<double, 4> across = {um + run[0] * nu, vm + run[0] * nv, um - run[1] * nu, vm - run[1] * nv};
        bool merged = false;
        for (int j = 1; j < core::kNumPosedJoints && !merged; ++j) {
          if (j != kLimbs[l].second && shown_bone[static_cast<size_t>(j)]) merged = crosses(across, bones[static_cast<size_t>(j)]);
        }
        if (merged) continue;
        widths[l].push_back((run[0] + run[1]) * zm / cam.fx);
      }
    }
  }
  for (size_t l = 0; l < std::size(kLimbs); ++l) {
    out[l].samples = widths[l].size();
    if (!widths[l].empty()) out[l].subject_m = cli::percentile(widths[l], 0.3);
  }
  return out;
}

void scale_girths(core::ModelData& m, const std::vector<LimbGirth>& girths) {
  std::vector<double> factor(m.parents.size(), 1.0);
  std::vector<int> child(m.parents.size(), -1);
  for (const auto& g : girths) {
    if (g.joint < 0 || static_cast<size_t>(g.joint) >= m.parents.size()) continue;
    factor[static_cast<size_t>(g.joint)] = std::clamp(g.factor(), 0.7, 1.5);
    for (const auto& [a, b] : kLimbs) {
      if (a == g.joint) child[static_cast<size_t>(a)] = b;
    }
  }
  for (size_t k = 0; k < m.num_gaussians(); ++k) {
    const core::Vec3d p(m.position[3 * k], m.position[3 * k + 1], m.position[3 * k + 2]);
    core::Vec3d q = core::Vec3d::Zero();
    double wsum = 0, log_f = 0;
    for (size_t i = 0; i < 4; ++i) {
      const double w = m.skin_weight[4 * k + i];
      if (w <= 0) continue;
      const size_t j = m.skin_joint[4 * k + i];
      core::Vec3d moved = p;
      if (factor[j] != 1.0 && child[j] >= 0) {
        const core::Vec3d a = joint_at(m.joint_rest, j), b = joint_at(m.joint_rest, static_cast<size_t>(child[j]));
        const core::Vec3d axis = (b - a).normalized();
        const core::Vec3d d = p - a;
        const core::Vec3d on_axis = a + d.dot(axis) * axis;
        moved = on_axis + factor[j] * (p - on_axis);
      }
      q += w * moved;
      log_f += w * std::log(factor[j]);
      wsum += w;
    }
    if (wsum <= 0) continue;
    q /= wsum;
    for (size_t a = 0; a < 3; ++a) {
      m.position[3 * k + a] = static_cast<float>(q[a]);
      m.log_scale[3 * k + a] += static_cast<float>(log_f / wsum);
    }
  }
}

core::Result<Params> initial_params(const TrainOptions& o, std::span<const float> joint_rest) {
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
  if (!joint_rest.empty()) {
    if (joint_rest.size() != m.joint_rest.size()) return make_error("train: the capture's skeleton has {} values, the template {}", joint_rest.size(), m.joint_rest.size());
    retarget_template(m, joint_rest);
  }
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

void recomposite(std::span<const uint8_t> alpha, const std::array<float, 3>& from, const std::array<float, 3>& to, std::vector<float>& rgb) {
  const std::array<float, 3> shift = {to[0] - from[0], to[1] - from[1], to[2] - from[2]};
  const size_t n = std::min(alpha.size(), rgb.size() / 3);
  for (size_t p = 0; p < n; ++p) {
    const float uncovered = 1.0f - static_cast<float>(alpha[p]) / 255.0f;
    for (size_t ch = 0; ch < 3; ++ch) rgb[3 * p + ch] = std::clamp(rgb[3 * p + ch] + uncovered * shift[ch], 0.0f, 1.0f);
  }
}

std::vector<uint8_t> local_pose_mask(const core::ModelData& m) {
  const size_t G = m.num_components, n = m.num_gaussians(), J = m.parents.size();
  constexpr size_t kPoseJoints = core::kNumBodyPoseJoints;  // body_pose covers joints 1..21 (DESIGN §4)
  constexpr size_t kTheta = core::kThetaSize, kBodyAngles = 3 * kPoseJoints;  // θ: body angles, then expression
  std::vector<uint8_t> mask(G * kTheta, 0);
  // A joint without pose parameters (pelvis excepted) stands for its nearest ancestor that has them.
  auto posed = [&](size_t j) {
    while (j > kPoseJoints && m.parents[j] >= 0) j = static_cast<size_t>(m.parents[j]);
    return j;
  };
  std::vector<std::vector<uint8_t>> uses(G, std::vector<uint8_t>(J, 0));
  for (size_t k = 0; k < n; ++k) {
    for (size_t i = 0; i < 4; ++i) {
      if (m.skin_weight[4 * k + i] > 0.05f) uses[m.component[k]][posed(m.skin_joint[4 * k + i])] = 1;
    }
  }
  for (size_t g = 0; g < G; ++g) {
    std::vector<uint8_t> ring = uses[g];
    for (size_t j = 1; j < J; ++j) {  // one ring: parents and children of the joints used
      if (m.parents[j] < 0) continue;
      const auto parent = static_cast<size_t>(m.parents[j]);
      if (uses[g][j]) ring[parent] = 1;
      if (uses[g][parent]) ring[j] = 1;
    }
    for (size_t j = 1; j <= kPoseJoints && j < J; ++j) {
      if (!ring[j]) continue;
      for (size_t a = 0; a < 3; ++a) mask[g * kTheta + 3 * (j - 1) + a] = 1;
    }
    for (size_t e = kBodyAngles; e < kTheta; ++e) mask[g * kTheta + e] = 1;
  }
  return mask;
}

namespace {

// ---- checkpoints ----
constexpr char kCheckpointMagic[8] = {'S', 'P', 'L', 'A', 'T', 'C', 'K', 'P'};

void put_bytes(std::vector<std::byte>& out, const void* data, size_t size) {
  const auto* b = static_cast<const std::byte*>(data);
  out.insert(out.end(), b, b + size);
}
template <class V>
void put_vec(std::vector<std::byte>& out, const V& v) {
  const uint64_t n = v.size();
  put_bytes(out, &n, 8);
  put_bytes(out, v.data(), n * sizeof(typename V::value_type));
}
template <class V>
bool get_vec(std::ifstream& in, V& v, uint64_t max_count) {
  uint64_t n = 0;
  if (!in.read(reinterpret_cast<char*>(&n), 8) || n > max_count) return false;
  v.resize(n);
  return static_cast<bool>(in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(typename V::value_type))));
}

// Magic, {version 2, stage, iteration}, Adam's step, per group (param, m, v), the kept sets, the pose
// refinement's rows (offsets, m, v, step counts; empty without it; version 1 ended before); written
// whole and atomically (core::write_file_atomic), so a crash leaves the previous checkpoint.
core::Status save_checkpoint(const std::filesystem::path& path, int stage, int iteration, const Adam& adam, const Params& p,
                             const PoseRefiner& poses) {
  std::vector<std::byte> out;
  put_bytes(out, kCheckpointMagic, 8);
  const int32_t header[3] = {2, stage, iteration};
  put_bytes(out, header, sizeof header);
  put_bytes(out, &adam.step, 8);
  for (const AdamGroup& g : adam.groups) {
    put_vec(out, *g.param);
    put_vec(out, g.m);
    put_vec(out, g.v);
  }
  put_vec(out, p.model.bs_rotation_index);
  put_vec(out, p.model.bs_scale_index);
  put_vec(out, p.model.bs_color_index);
  put_vec(out, poses.offset);
  put_vec(out, poses.m);
  put_vec(out, poses.v);
  put_vec(out, poses.steps);
  return core::write_file_atomic(path, out, "checkpoint");
}

core::Status load_checkpoint(const std::filesystem::path& path, int& stage, int& iteration, Adam& adam, Params& p, PoseRefiner& poses) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error("checkpoint {}: cannot open", path.string());
  char magic[8];
  int32_t header[3];
  if (!in.read(magic, 8) || std::memcmp(magic, kCheckpointMagic, 8) != 0) return make_error("checkpoint {}: not a Splatcast checkpoint", path.string());
  if (!in.read(reinterpret_cast<char*>(header), sizeof header) || (header[0] != 1 && header[0] != 2)) {
    return make_error("checkpoint {}: unsupported version", path.string());
  }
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
  if (header[0] >= 2) {  // version 2: the pose refinement's rows (empty when it was off)
    const size_t rows = poses.frames;
    if (!get_vec(in, poses.offset, cap) || !get_vec(in, poses.m, cap) || !get_vec(in, poses.v, cap) || !get_vec(in, poses.steps, cap)) {
      return make_error("checkpoint {}: truncated in the pose refinement", path.string());
    }
    if (poses.offset.size() != rows * kRefinedPoseParams || poses.m.size() != poses.offset.size() || poses.v.size() != poses.offset.size() ||
        poses.steps.size() != rows) {
      return make_error("checkpoint {}: its pose refinement has {} values, this run {} (other options than the run that wrote it?)",
                        path.string(), poses.offset.size(), rows * kRefinedPoseParams);
    }
  } else if (poses.frames) {
    poses.reset(poses.frames);  // version 1 knew no refinement: the poses start from the fit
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
  core::ImageRGB8 img = blank_image(720, 360);
  auto put = [&](int x, int y, std::array<uint8_t, 3> c) { set_pixel(img, x, y, c); };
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
      if (px >= 0) draw_line(img, px, py, x, y, color);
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
  if (name == "medium") {  // the studio capture at 256x342 on this 2-core machine: about 5 it/s, 40 minutes
    o.gaussians = 60000;
    o.components = 256;
    o.nodes = 5000;
    o.keep = 6000;
    o.stage1_iterations = 9000;
    o.stage2_iterations = 3000;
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
  return make_error("unknown preset '{}' (tiny, small, medium, paper)", name);
}

namespace {

using Say = std::function<void(const std::string&)>;

// One training run, stage by stage: what train() used to hold in one 200-line body.
class TrainingRun {
 public:
  TrainingRun(const Capture& capture, const TrainOptions& o, Say say)
      : capture_(capture), o_(o), say_(std::move(say)), pool_(core::ThreadPool::shared()), decoder_(&pool_), raster_(&pool_) {}

  // Validates the options, builds the initial parameters and loads the training views.
  core::Status load() {
    if (o_.components < 1 || o_.gaussians < o_.components || o_.nodes < 1 || o_.nodes > o_.gaussians) {
      return make_error(core::ErrorCode::kInvalidArgument, "train: need 1 <= components <= gaussians and 1 <= nodes <= gaussians");
    }
    if (o_.features < 1 || o_.features > 64 || o_.hidden < 1 || o_.hidden > 256) {
      return make_error(core::ErrorCode::kInvalidArgument, "train: features must be 1..64 and hidden 1..256");
    }
    auto params = initial_params(o_, capture_.joint_rest);
    if (!capture_.joint_rest.empty() && say_) say_("train: the template moved onto the capture's skeleton (skeleton.joint_rest)");
    if (!params) return params.error();
    p_ = std::move(*params);
    if (!capture_.joint_rest.empty() && o_.girths_from_masks) {
      auto girths = measure_girths(capture_, p_.model);
      if (!girths) return girths.error();
      std::string line = "train: limb girths from the masks (subject / template):";
      for (const auto& g : *girths) {
        line += g.samples ? fmt::format(" {} {:.3f}/{:.3f} m", g.name, g.subject_m, g.template_m) : fmt::format(" {} (not seen side-on)", g.name);
      }
      say(line);
      scale_girths(p_.model, *girths);
    }
    if (o_.rigid) {
      pose_mask_.assign(p_.model.num_components * core::kThetaSize, 0);
      mask_w0(p_.model.mlp_w0);
      say("train: rigid: no pose-dependent correctives (every MLP input weight held at zero)");
    } else if (o_.local_pose) {
      pose_mask_ = local_pose_mask(p_.model);
      mask_w0(p_.model.mlp_w0);
      const size_t open = static_cast<size_t>(std::count(pose_mask_.begin(), pose_mask_.end(), uint8_t{1}));
      say(fmt::format("train: local pose inputs: {:.1f} of {} body-pose angles per component on average",
                      static_cast<double>(open) / static_cast<double>(p_.model.num_components) - static_cast<double>(core::kThetaSize - 3 * core::kNumBodyPoseJoints),
                      3 * core::kNumBodyPoseJoints));
    }
    const auto frames = capture_.training_frames();
    refine_ = o_.refine_poses == TrainOptions::Refine::kOn || (o_.refine_poses == TrainOptions::Refine::kAuto && !capture_.joint_rest.empty());
    row_of_frame_.assign(capture_.frames.size(), kNoRow);
    for (size_t r = 0; r < frames.size(); ++r) row_of_frame_[frames[r]] = r;
    poses_.reset(refine_ ? frames.size() : 0);
    refine_start_ = static_cast<int>(o_.refine_from * o_.stage1_iterations);
    if (refine_) {
      say(fmt::format("train: refining the {} training frames' poses from iteration {} (at most {:.1f}° a joint, {:.0f} mm the root)",
                      frames.size(), refine_start_, o_.max_pose_rotation * 180 / M_PI, o_.max_pose_translation * 1000));
    }
    say(fmt::format("train: {} Gaussians, {} components (B={}, H={}), {} nodes; {} training cameras × {} frames", p_.model.num_gaussians(),
                    p_.model.num_components, p_.model.feature_size, p_.model.hidden_size, p_.model.num_nodes,
                    capture_.training_cameras().size(), capture_.training_frames().size()));
    random_background_ = o_.background == TrainOptions::Background::kRandom ||
                         (o_.background == TrainOptions::Background::kAuto && !capture_.joint_rest.empty());
    if (random_background_) say("train: a random background colour behind each training view (the targets recomposited from the masks)");
    // Training views, decoded once and kept as 8-bit (with random backgrounds, their masks too).
    for (size_t c : capture_.training_cameras()) {
      for (size_t f : capture_.training_frames()) {
        const std::string& id = capture_.cameras[c].id;
        auto img = core::read_png(capture_.image_path(id, capture_.frames[f].index));
        if (!img) return img.error();
        View v{c, f, std::move(img->pixels), {}};
        if (random_background_) {
          auto mask = core::read_png(capture_.mask_path(id, capture_.frames[f].index));
          if (!mask) {
            return make_error("train: a random background needs the masks ({}); --fixed-background trains without them", mask.message())
                .with(mask.code());
          }
          if (mask->width != img->width || mask->height != img->height) {
            return make_error("train: camera '{}' frame {}: the mask is {}x{}, the image {}x{}", id, capture_.frames[f].index, mask->width,
                              mask->height, img->width, img->height);
          }
          v.alpha.resize(v.rgb.size() / 3);
          for (size_t p = 0; p < v.alpha.size(); ++p) v.alpha[p] = mask->pixels[3 * p];
        }
        views_.push_back(std::move(v));
      }
    }
    say(fmt::format("train: {} training views loaded in {:.1f} s", views_.size(), seconds_since(t0_)));
    grads_.zero_like(p_);
    bind_groups(adam_, p_, grads_, o_);
    return core::ok_status();
  }

  // Picks up a checkpoint when asked to, and opens the run log (appending on resume).
  core::Status resume_and_open_log() {
    if (o_.resume && !o_.checkpoint.empty() && std::filesystem::exists(o_.checkpoint)) {
      if (auto s = load_checkpoint(o_.checkpoint, stage_, start_, adam_, p_, poses_); !s) return s;
      grads_.zero_like(p_);  // pruned blendshapes come back smaller; the groups point at the same vectors
      say(fmt::format("train: resumed from {} at stage {}, iteration {}", o_.checkpoint.string(), stage_, start_));
    }
    if (!o_.log_csv.empty()) {
      const bool append = o_.resume && std::filesystem::exists(o_.log_csv);
      csv_.open(o_.log_csv, append ? std::ios::app : std::ios::trunc);
      if (!csv_) return make_error(core::ErrorCode::kIo, "train: cannot write the run log {}", o_.log_csv.string());
      if (!append) csv_ << "stage,iteration,loss,l1,dssim,psnr,seconds\n";
    }
    rng_.seed(o_.seed * 7919 + static_cast<uint64_t>(start_) + static_cast<uint64_t>(stage_) * 1000003);
    background_rng_.seed(o_.seed * 104729 + static_cast<uint64_t>(start_) + static_cast<uint64_t>(stage_) * 1000003);
    total_iterations_ = o_.stage1_iterations + (o_.keep > 0 || o_.stage2_iterations > 0 ? o_.stage2_iterations : 0);
    first_done_ = stage_ == 1 ? start_ : stage_ == 2 ? o_.stage1_iterations + start_ : total_iterations_;
    return core::ok_status();
  }

  // Stage 1 (with the corrective constraint), pruning, stage 2 (fine-tune).
  core::Status run_stages() {
    for (; stage_ <= 2; ++stage_, start_ = 0) {
      const int iterations = stage_ == 1 ? o_.stage1_iterations : o_.stage2_iterations;
      if (stage_ == 2 && start_ == 0) {
        if (o_.keep > 0 && o_.keep < p_.model.num_gaussians()) {
          if (auto s = prune(); !s) return s;
        }
        if (iterations > 0) say("train: stage 2 (fine-tune without the corrective constraint)");
      }
      const int done_before = stage_ == 1 ? 0 : o_.stage1_iterations;
      for (int it = start_; it < iterations; ++it) {
        const ImageLoss l = step(done_before + it);
        if (auto s = record(l, it, iterations, done_before); !s) return s;
      }
    }
    return core::ok_status();
  }

  TrainResult finish() {
    if (!o_.plot_png.empty()) draw_plot(log_, o_.plot_png);
    TrainResult r;
    r.model = p_.model;
    for (size_t k = 0; k < r.model.opacity.size(); ++k) r.model.opacity[k] = 1.0f / (1.0f + std::exp(-p_.opacity_logit[k]));
    r.model.generator = "splatcast-train";
    r.model.training_set = capture_.name;
    r.model.seed = o_.seed;
    r.model.name = capture_.name;
    // The template's notes describe the procedural avatar, not this one.
    r.model.notes = fmt::format("Trained by splatcast-train on {}: {} Gaussians, G = {}, B = {}, H = {}, {} nodes, {} kept rows, {} + {} iterations{}.",
                                capture_.name, r.model.num_gaussians(), o_.components, o_.features, o_.hidden, o_.nodes,
                                o_.keep ? std::to_string(o_.keep) : std::string("all"), o_.stage1_iterations, o_.stage2_iterations,
                                o_.rigid ? ", rigid (no pose-dependent correctives)" : (o_.local_pose ? ", local pose inputs" : ""));
    if (!capture_.source.empty()) r.model.notes += " Source: " + capture_.source;
    r.seconds = seconds_since(t0_);
    if (refine_) {
      std::vector<double> angles, shifts;
      for (size_t f = 0; f < capture_.frames.size(); ++f) {
        r.refined_poses.push_back(pose_of(f));
        if (row_of_frame_[f] == kNoRow) continue;
        const float* d = &poses_.offset[row_of_frame_[f] * kRefinedPoseParams];
        shifts.push_back(1000 * std::sqrt(double{d[0]} * d[0] + double{d[1]} * d[1] + double{d[2]} * d[2]));
        const core::PoseParams& fitted = capture_.frames[f].pose;
        const core::PoseParams& q = r.refined_poses.back();
        for (size_t j = 3; j < kRefinedPoseParams; j += 3) {
          // The angle between the fitted and the refined rotation of the joint.
          const core::Mat3d a = core::rodrigues(core::Vec3d(fitted[j], fitted[j + 1], fitted[j + 2]));
          const core::Mat3d b = core::rodrigues(core::Vec3d(q[j], q[j + 1], q[j + 2]));
          angles.push_back(core::axis_angle_from_matrix(a.transpose() * b).norm() * 180 / M_PI);
        }
      }
      auto median = [](std::vector<double> x) {
        if (x.empty()) return 0.0;
        std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(x.size() / 2), x.end());
        return x[x.size() / 2];
      };
      r.pose_rotation_median_deg = median(angles);
      r.pose_rotation_max_deg = angles.empty() ? 0 : *std::max_element(angles.begin(), angles.end());
      r.pose_translation_median_mm = median(shifts);
      r.pose_translation_max_mm = shifts.empty() ? 0 : *std::max_element(shifts.begin(), shifts.end());
      say(fmt::format("train: pose refinement moved the joints by {:.2f}° (median, max {:.1f}°) and the root by {:.1f} mm (median, max {:.1f} mm)",
                      r.pose_rotation_median_deg, r.pose_rotation_max_deg, r.pose_translation_median_mm, r.pose_translation_max_mm));
    }
    if (!log_.empty()) {
      r.final_loss = log_.back().loss;
      r.final_psnr = log_.back().psnr;
    }
    return r;
  }

 private:
  struct View {
    size_t camera, frame;
    std::vector<uint8_t> rgb;
    std::vector<uint8_t> alpha;  // the mask, one byte a pixel: only with random backgrounds
  };

  void say(const std::string& line) const {
    if (say_) say_(line);
  }

  // Variance pruning: the K Gaussians per attribute whose corrective varies most keep their
  // blendshapes. A pruned Gaussian loses its corrective, so its mean over the training poses is
  // folded into the base parameters first: only the pose-dependent part goes.
  core::Status prune() {
    core::ModelData snapshot = p_.model;
    for (size_t k = 0; k < snapshot.opacity.size(); ++k) snapshot.opacity[k] = 1.0f / (1.0f + std::exp(-p_.opacity_logit[k]));
    std::vector<core::PoseParams> poses;
    for (size_t f : capture_.training_frames()) poses.push_back(pose_of(f));
    const size_t n = p_.model.num_gaussians();
    std::vector<double> mean_q(4 * n, 0.0), mean_s(3 * n, 0.0), mean_c(3 * n, 0.0);
    for (const auto& pose : poses) {
      decoder_.forward(p_, pose, cloud_);
      const Correctives& corr = decoder_.correctives();
      for (size_t i = 0; i < 4 * n; ++i) mean_q[i] += corr.dq[i] / static_cast<double>(poses.size());
      for (size_t i = 0; i < 3 * n; ++i) {
        mean_s[i] += corr.dlog_s[i] / static_cast<double>(poses.size());
        mean_c[i] += corr.dc[i] / static_cast<double>(poses.size());
      }
    }
    auto pruned = core::prune_blendshapes(snapshot, poses, {o_.keep, o_.keep, o_.keep});
    if (!pruned) return pruned.error();
    core::ModelData& m = p_.model;
    m.bs_rotation_index = pruned->bs_rotation_index;
    m.bs_rotation = pruned->bs_rotation;
    m.bs_scale_index = pruned->bs_scale_index;
    m.bs_scale = pruned->bs_scale;
    m.bs_color_index = pruned->bs_color_index;
    m.bs_color = pruned->bs_color;
    const std::vector<uint32_t> old_rot = p_.row_rotation, old_scale = p_.row_scale, old_color = p_.row_color;
    p_.index_rows();
    for (size_t k = 0; k < n; ++k) {
      if (old_rot[k] != Params::kNoRow && p_.row_rotation[k] == Params::kNoRow) {
        for (size_t a = 0; a < 4; ++a) m.rotation[4 * k + a] += static_cast<float>(mean_q[4 * k + a]);
      }
      for (size_t a = 0; a < 3; ++a) {
        if (old_scale[k] != Params::kNoRow && p_.row_scale[k] == Params::kNoRow) m.log_scale[3 * k + a] += static_cast<float>(mean_s[3 * k + a]);
        if (old_color[k] != Params::kNoRow && p_.row_color[k] == Params::kNoRow) m.color[3 * k + a] += static_cast<float>(mean_c[3 * k + a]);
      }
    }
    grads_.zero_like(p_);
    for (AdamGroup& g : adam_.groups) {
      if (std::string_view(g.name).rfind("bs_", 0) == 0 && g.name != std::string_view("bs_node")) g.m.clear(), g.v.clear();
    }
    say(fmt::format("train: pruned the blendshapes to {} of {} rows per attribute", o_.keep, p_.model.num_gaussians()));
    return core::ok_status();
  }

  // One iteration: a random training view, forward, the image loss, backward with the
  // regularisers, one Adam step at the decayed learning rate.
  ImageLoss step(int done) {
    const View& v = views_[rng_() % views_.size()];
    const core::Camera& camera = capture_.cameras[v.camera].camera;
    const core::PoseParams pose = pose_of(v.frame);
    decoder_.forward(p_, pose, cloud_);
    std::array<float, 3> background = capture_.background;
    if (random_background_) {
      for (float& b : background) b = static_cast<float>(background_rng_() >> 40) / static_cast<float>(1 << 24);
    }
    raster_.forward(cloud_, camera, background, image_);
    target_.resize(v.rgb.size());
    for (size_t i = 0; i < v.rgb.size(); ++i) target_[i] = static_cast<float>(v.rgb[i]) / 255.0f;
    if (random_background_) recomposite(v.alpha, capture_.background, background, target_);
    const ImageLoss l = image_loss(image_, target_, camera.width, camera.height, o_.lambda_ssim, &gimg_);
    dcloud_.resize(cloud_.size());
    raster_.backward(gimg_, dcloud_);
    grads_.zero_like(p_);
    regularise();
    const bool move_pose = refine_ && done >= refine_start_;
    dskin_.assign(move_pose ? 12 * p_.model.num_joints() : 0, 0.0f);
    decoder_.backward(p_, dcloud_, grads_, &dcorr_, dskin_);
    if (!pose_mask_.empty()) mask_w0(grads_.mlp_w0);
    // Learning rates decay exponentially to 10% over the run.
    const double progress = static_cast<double>(done) / std::max(1, total_iterations_);
    adam_.step_all(std::pow(0.1, progress), &pool_);
    if (move_pose) {
      std::array<float, kRefinedPoseParams> dpose{};
      pose_gradient(pose, p_.model.parents, p_.model.joint_rest, dskin_, dpose);
      poses_.step(row_of_frame_[v.frame], dpose, std::pow(0.1, progress), o_);
    }
    return l;
  }

  // Frame f's pose as trained: the fit's, plus its refinement when that is on.
  core::PoseParams pose_of(size_t f) const {
    const core::PoseParams& fitted = capture_.frames[f].pose;
    return refine_ && row_of_frame_[f] != kNoRow ? poses_.apply(row_of_frame_[f], fitted) : fitted;
  }

  // Zeroes the W0 entries the local-pose mask excludes (weights at the start, gradients after).
  void mask_w0(std::vector<float>& w0) const {
    const size_t G = p_.model.num_components, H = p_.model.hidden_size;
    for (size_t g = 0; g < G; ++g) {
      const uint8_t* keep = &pose_mask_[g * core::kThetaSize];
      for (size_t h = 0; h < H; ++h) {
        float* row = &w0[(g * H + h) * core::kThetaSize];
        for (size_t c = 0; c < core::kThetaSize; ++c) row[c] = keep[c] ? row[c] : 0.0f;
      }
    }
  }

  // The regularisers' gradients: stage 1's sparsity constraint on the decoded correctives (L1),
  // and the penalty on decoded scales above max_scale (base and corrective alike).
  void regularise() {
    const Correctives& corr = decoder_.correctives();
    const size_t n = cloud_.size();
    dcorr_.dq.assign(4 * n, 0.0f);
    dcorr_.dlog_s.assign(3 * n, 0.0f);
    dcorr_.dc.assign(3 * n, 0.0f);
    if (stage_ == 1 && o_.lambda_corrective > 0) {
      const float w = static_cast<float>(o_.lambda_corrective / static_cast<double>(n));
      auto sgn = [](float x) { return x > 0 ? 1.0f : (x < 0 ? -1.0f : 0.0f); };
      for (size_t i = 0; i < 4 * n; ++i) dcorr_.dq[i] = 0.02f * w * sgn(corr.dq[i]);
      for (size_t i = 0; i < 3 * n; ++i) {
        dcorr_.dlog_s[i] = w * sgn(corr.dlog_s[i]);
        dcorr_.dc[i] = 0.002f * w * sgn(corr.dc[i]);
      }
    }
    if (o_.lambda_scale > 0) {
      const float w = static_cast<float>(o_.lambda_scale / static_cast<double>(n));
      for (size_t k = 0; k < n; ++k) {
        for (size_t a = 0; a < 3; ++a) {
          const size_t i = 3 * k + a;
          const float scale = std::exp(p_.model.log_scale[i] + corr.dlog_s[i]);
          if (scale > o_.max_scale) {
            dcorr_.dlog_s[i] += w * scale;
            grads_.log_scale[i] += w * scale;
          }
        }
      }
    }
  }

  // The run log (CSV and curves), the progress line and the checkpoint after iteration `it`.
  core::Status record(const ImageLoss& l, int it, int iterations, int done_before) {
    ema_loss_ += l.total;
    ema_mse_ += l.mse;
    ++ema_count_;
    const bool last = it + 1 == iterations;
    if ((it + 1) % o_.log_every == 0 || last) {
      const double loss = ema_loss_ / ema_count_, mse = ema_mse_ / ema_count_;
      const double psnr = 10 * std::log10(1.0 / std::max(mse, 1e-12));
      ema_loss_ = ema_mse_ = 0;
      ema_count_ = 0;
      const double elapsed = seconds_since(t0_);
      log_.push_back({stage_, it + 1, loss, l.l1, l.dssim, psnr, elapsed});
      if (csv_) csv_ << fmt::format("{},{},{:.6f},{:.6f},{:.6f},{:.3f},{:.1f}\n", stage_, it + 1, loss, l.l1, l.dssim, psnr, elapsed) << std::flush;
      const int done = done_before + it + 1;
      const double rate = (done - first_done_) / std::max(elapsed, 1e-9);  // this process's iterations per second
      const double eta = (total_iterations_ - done) / std::max(rate, 1e-9);
      const std::string line = fmt::format("stage {} [{}] {}/{}  loss {:.4f}  psnr {:.2f} dB  {:.0f} it/s  eta {}", stage_,
                                           bar(static_cast<double>(done) / total_iterations_), done, total_iterations_, loss, psnr,
                                           rate, duration(eta));
      if (o_.progress_bar && tty_) {
        fmt::print(stderr, "\r{}\x1b[K", line);
        if (last) fmt::print(stderr, "\n");
      } else if (o_.progress_bar && ((it + 1) % (o_.log_every * 10) == 0 || last)) {
        say(line);
      }
    }
    if (!o_.checkpoint.empty() && ((it + 1) % o_.checkpoint_every == 0 || last)) {
      return save_checkpoint(o_.checkpoint, last ? stage_ + 1 : stage_, last ? 0 : it + 1, adam_, p_, poses_);
    }
    return core::ok_status();
  }

  const Capture& capture_;
  const TrainOptions& o_;
  Say say_;
  const Clock::time_point t0_ = Clock::now();
  const bool tty_ = isatty(2) != 0;
  core::ThreadPool& pool_;
  DiffDecoder decoder_;
  DiffRasterizer<float> raster_;
  Params p_;
  Grads grads_;
  Adam adam_;
  std::vector<uint8_t> pose_mask_;  // [G, 73] with TrainOptions::local_pose, else empty
  static constexpr size_t kNoRow = ~size_t{0};
  bool refine_ = false;
  int refine_start_ = 0;
  PoseRefiner poses_;
  std::vector<size_t> row_of_frame_;  // capture frame → row of poses_ (kNoRow: held out)
  std::vector<float> dskin_;
  std::vector<View> views_;
  int stage_ = 1, start_ = 0, total_iterations_ = 0, first_done_ = 0;
  std::vector<LogRow> log_;
  std::ofstream csv_;
  std::mt19937_64 rng_;
  bool random_background_ = false;
  std::mt19937_64 background_rng_;  // its own stream: the views drawn are the same either way
  Cloud<float> cloud_, dcloud_;
  Correctives dcorr_;
  std::vector<float> image_, target_, gimg_;
  double ema_loss_ = 0, ema_mse_ = 0;
  int ema_count_ = 0;
};

}  // namespace

Capture with_refined_poses(const Capture& capture, const TrainResult& result) {
  Capture c = capture;
  if (result.refined_poses.size() == c.frames.size()) {
    for (size_t f = 0; f < c.frames.size(); ++f) c.frames[f].pose = result.refined_poses[f];
  }
  return c;
}

core::PoseTrack refined_pose_track(const Capture& capture, const TrainResult& result) {
  core::PoseTrack t;
  const Capture posed = with_refined_poses(capture, result);
  for (size_t f = 0; f < posed.frames.size(); ++f) {
    // A capture has no frame rate: the track's clock is nominal (read by frame, never by time).
    t.time_us.push_back(static_cast<int64_t>(f) * 1'000'000 / 30);
    t.frames.push_back(posed.frames[f].pose);
  }
  return t;
}

core::Result<Capture> with_poses_from(const Capture& capture, const std::filesystem::path& path) {
  auto track = core::read_pose_track(path);
  if (!track) return track.error();
  if (track->frames.size() != capture.frames.size()) {
    return make_error(core::ErrorCode::kInvalidArgument, "{}: {} frames, but the capture {} has {} (poses from another capture?)", path.string(),
                      track->frames.size(), capture.dir.string(), capture.frames.size());
  }
  Capture c = capture;
  for (size_t f : c.training_frames()) c.frames[f].pose = track->frames[f];
  return c;
}

core::Result<TrainResult> train(const Capture& capture, const TrainOptions& o, const std::function<void(const std::string&)>& say_fn) {
  TrainingRun run(capture, o, say_fn);
  if (auto s = run.load(); !s) return s.error();
  if (auto s = run.resume_and_open_log(); !s) return s.error();
  if (auto s = run.run_stages(); !s) return s.error();
  return run.finish();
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
  struct Sums {
    double psnr = 0, ssim = 0, subject_psnr = 0, subject_ssim = 0;
    size_t views = 0;
  };
  Sums camera_sums, pose_sums;
  auto view = [&](size_t c, size_t f, Sums& sums, const char* split) -> core::Status {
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
    sums.psnr += std::min(core::psnr(*gt, out), 99.0);
    sums.ssim += core::ssim(*gt, out);
    sums.subject_psnr += subject_psnr(*gt, out, *mask);
    sums.subject_ssim += core::ssim(*gt, out, &*mask);
    ++sums.views;
    if (!out_dir.empty() && written[split] < 8 && sums.views % 3 == 1) {
      const core::ImageRGB8 err = error_x4(*gt, out);
      const core::ImageRGB8 side = core::hstack({&*gt, &out, &err});
      if (auto s = core::write_png(out_dir / fmt::format("{}_{}_{:05d}.png", split, cam.id, capture.frames[f].index), side); !s) return s;
      ++written[split];
    }
    return core::ok_status();
  };
  const auto train_frames = capture.training_frames();
  for (size_t c : capture.held_out_camera_list()) {
    for (size_t i = 0; i < train_frames.size(); i += static_cast<size_t>(std::max(1, stride))) {
      if (auto s = view(c, train_frames[i], camera_sums, "camera"); !s) return s.error();
    }
  }
  const auto held_frames = capture.held_out_frame_list();
  for (size_t c : capture.training_cameras()) {
    for (size_t i = 0; i < held_frames.size(); i += static_cast<size_t>(std::max(1, stride / 2))) {
      if (auto s = view(c, held_frames[i], pose_sums, "pose"); !s) return s.error();
    }
  }
  auto mean = [](const Sums& s, double Sums::*field) { return s.views ? s.*field / static_cast<double>(s.views) : 0.0; };
  r.views_camera = camera_sums.views;
  r.psnr_heldout_camera = mean(camera_sums, &Sums::psnr);
  r.ssim_heldout_camera = mean(camera_sums, &Sums::ssim);
  r.psnr_subject_camera = mean(camera_sums, &Sums::subject_psnr);
  r.ssim_subject_camera = mean(camera_sums, &Sums::subject_ssim);
  r.views_pose = pose_sums.views;
  r.psnr_heldout_pose = mean(pose_sums, &Sums::psnr);
  r.ssim_heldout_pose = mean(pose_sums, &Sums::ssim);
  r.psnr_subject_pose = mean(pose_sums, &Sums::subject_psnr);
  r.ssim_subject_pose = mean(pose_sums, &Sums::subject_ssim);
  r.decode_ms = decodes ? decode_ms / static_cast<double>(decodes) : 0;
  return r;
}

}  // namespace splatcast::train
