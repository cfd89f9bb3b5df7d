// Synthetic capture generator (see synth.h): ground truth outside the model family, rendered with
// the CPU reference rasterizer.
#include "splatcast/train/synth.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/gaussian_cloud.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/pose_track.h"
#include "splatcast/core/rasterizer.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/train/capture.h"
#include "splatcast/train/diff_decoder.h"

namespace splatcast::train {
namespace {

using core::make_error;

float smoothstep(float a, float b, float x) {
  const float t = std::clamp((x - a) / (b - a), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

float joint_angle(const core::PoseParams& p, int joint) {
  const size_t b = joint == 0 ? 3 : static_cast<size_t>(6 + 3 * (joint - 1));
  return std::sqrt(p[b] * p[b] + p[b + 1] * p[b + 1] + p[b + 2] * p[b + 2]);
}

// The pose-dependent shading of Gaussian k (a factor on its albedo), see synth.h.
struct Shader {
  const core::ModelData& body;
  std::array<float, 3> light;

  void shade(const core::PoseParams& pose, size_t k, const float l[9], const float n_canonical[3], float out[3]) const {
    // Posed normal: L n (the blended linear part), normalised; two-sided Lambert.
    float n[3];
    for (int r = 0; r < 3; ++r) n[r] = l[3 * r] * n_canonical[0] + l[3 * r + 1] * n_canonical[1] + l[3 * r + 2] * n_canonical[2];
    const float nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) + 1e-12f;
    const float lambert = std::abs(n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / nn;
    float f = 0.55f + 0.45f * lambert;
    // Folds and wrinkles near bending joints, weighted by how much the joint moves the Gaussian.
    static constexpr int kFoldJoints[] = {1, 2, 4, 5, 16, 17, 18, 19};
    const float* x = &body.position[3 * k];
    for (int j : kFoldJoints) {
      float w = 0;
      for (int m = 0; m < 4; ++m) {
        if (body.skin_joint[4 * k + static_cast<size_t>(m)] == j) w += body.skin_weight[4 * k + static_cast<size_t>(m)];
      }
      if (w <= 0.05f) continue;
      const float bend = joint_angle(pose, j);
      f *= 1.0f - 0.45f * w * smoothstep(0.15f, 1.3f, bend);
      const float past = std::max(0.0f, bend - 0.4f);
      const float stripes = 0.5f + 0.5f * std::sin(70.0f * (x[0] + x[1] + 0.5f * x[2]));
      f *= 1.0f - 0.3f * w * std::min(1.0f, past * past) * stripes;
    }
    // The shirt (torso band) slides up with the arms: its stripes move with the shoulders' lift.
    if (x[1] > 0.95f && x[1] < 1.45f && std::abs(x[0]) < 0.22f) {
      const float lift = 0.5f * (joint_angle(pose, 16) + joint_angle(pose, 17));
      f *= 1.0f + 0.18f * std::sin(45.0f * (x[1] - 0.035f * lift * lift));
    }
    for (int c = 0; c < 3; ++c) out[c] = body.color[3 * k + static_cast<size_t>(c)] * f;
  }
};

}  // namespace

core::Status make_synthetic_capture(const std::filesystem::path& dir, const SynthOptions& o,
                                    const std::function<void(const std::string&)>& progress) {
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  if (o.width < 16 || o.height < 16 || o.width > 4096 || o.height > 4096) return make_error("synth: image size {}x{} outside 16..4096", o.width, o.height);
  if (o.ring_cameras < 8) return make_error("synth: at least 8 ring cameras (got {})", o.ring_cameras);
  if (o.frames < 1 || o.held_out_frames < 0) return make_error("synth: frames must be positive");
  // Ground truth body: the demo template, dense, without its learned-family correctives.
  core::DemoAvatarOptions body_options;
  body_options.num_gaussians = o.gaussians;
  body_options.num_components = 64;
  body_options.num_nodes = 1000;
  body_options.kept_per_attribute = 0;
  body_options.seed = o.seed;
  say(fmt::format("synth: ground-truth body of {} Gaussians", o.gaussians));
  auto body_or = core::make_demo_avatar(body_options);
  if (!body_or) return body_or.error();
  const core::ModelData& body = *body_or;
  const size_t n = body.num_gaussians();

  // Motions: the real BVH files (retargeted by the core) and procedural ones; held out: "wave".
  std::vector<core::PoseParams> train_poses, held_poses;
  auto take = [&](const core::PoseSequence& seq, size_t step, size_t limit, std::vector<core::PoseParams>& into) {
    for (size_t i = 0; i < seq.frames.size() && limit > 0; i += step, --limit) into.push_back(seq.frames[i]);
  };
  if (!o.shared_data.empty()) {
    for (auto [file, step] : {std::pair{"walk_120fps.bvh", size_t{8}}, {"mixamo_rig.bvh", size_t{1}}, {"mocapbank_clip.bvh", size_t{4}}}) {
      auto seq = core::read_pose_source(o.shared_data / file);
      if (!seq) return make_error("synth: {}", seq.message());
      take(*seq, step, 100, train_poses);
    }
  }
  for (const char* m : {"walk", "squat", "idle"}) take(*core::procedural_motion(m, 4.0, 30.0), 1, 120, train_poses);
  // The performer stays in the capture volume: the root's horizontal travel is removed (a walk
  // BVH covers metres), its height and every rotation are kept.
  for (auto& pose : train_poses) pose[0] = pose[2] = 0.0f;
  // Spread the training frames over all motions.
  std::vector<core::PoseParams> chosen;
  for (int i = 0; i < o.frames; ++i) chosen.push_back(train_poses[static_cast<size_t>(i) * train_poses.size() / static_cast<size_t>(o.frames)]);
  take(*core::procedural_motion("wave", 4.0, 30.0), 2, static_cast<size_t>(o.held_out_frames), held_poses);

  Capture cap;
  cap.dir = dir;
  cap.name = fmt::format("synthetic-{}x{}-{}f", o.width, o.height, o.frames);
  const std::array<double, 3> target = {0, 0.9, 0};
  const int ring = o.ring_cameras + o.held_out_cameras;
  int ring_index = 0;
  for (int i = 0; i < o.ring_cameras; ++i) {
    cap.cameras.push_back({fmt::format("ring{:02d}", ring_index++),
                           core::Camera::orbit(target, 360.0 * i / o.ring_cameras, 10, 2.8, o.width, o.height, 40)});
  }
  cap.cameras.push_back({"top", core::Camera::orbit(target, 30, 70, 3.0, o.width, o.height, 40)});
  for (int i = 0; i < o.held_out_cameras; ++i) {
    const double az = 360.0 * (i * o.ring_cameras / std::max(1, o.held_out_cameras) + 0.5) / o.ring_cameras;
    const std::string id = fmt::format("heldout{:02d}", i);
    cap.cameras.push_back({id, core::Camera::orbit(target, az, 20, 2.6, o.width, o.height, 40)});
    cap.held_out_cameras.insert(id);
  }
  (void)ring;
  uint32_t index = 0;
  for (const auto& p : chosen) cap.frames.push_back({index++, p});
  for (const auto& p : held_poses) {
    cap.held_out_frames.insert(index);
    cap.frames.push_back({index++, p});
  }

  // Canonical normals: each Gaussian's shortest axis.
  std::vector<float> normals(3 * n);
  for (size_t k = 0; k < n; ++k) {
    const float* q = &body.rotation[4 * k];
    const float* ls = &body.log_scale[3 * k];
    const int axis = static_cast<int>(std::min_element(ls, ls + 3) - ls);
    const float w = q[0], x = q[1], y = q[2], z = q[3];
    const float r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y), 2 * (x * y + w * z), 1 - 2 * (x * x + z * z),
                        2 * (y * z - w * x), 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)};
    for (int c = 0; c < 3; ++c) normals[3 * k + static_cast<size_t>(c)] = r[3 * c + axis];
  }
  const Shader shader{body, {0.34f, 0.82f, 0.46f}};
  core::ThreadPool& pool = core::ThreadPool::shared();
  core::Rasterizer raster(&pool);
  core::GaussianCloud cloud;
  cloud.resize(n);
  std::vector<core::Affine34> skin(body.num_joints());
  for (const auto& cam : cap.cameras) {
    std::filesystem::create_directories(cap.image_path(cam.id, 0).parent_path());
    std::filesystem::create_directories(cap.mask_path(cam.id, 0).parent_path());
  }
  for (size_t f = 0; f < cap.frames.size(); ++f) {
    const core::PoseParams& pose = cap.frames[f].pose;
    core::forward_kinematics(pose, body.parents, body.joint_rest, skin);
    core::run_parallel(&pool, n, 4096, [&](size_t b, size_t e) {
      for (size_t k = b; k < e; ++k) {
        float a[12];
        blend_skinning(body, skin, k, a);
        const float* x = &body.position[3 * k];
        for (int r = 0; r < 3; ++r) cloud.mean[3 * k + static_cast<size_t>(r)] = a[4 * r] * x[0] + a[4 * r + 1] * x[1] + a[4 * r + 2] * x[2] + a[4 * r + 3];
        const float l[9] = {a[0], a[1], a[2], a[4], a[5], a[6], a[8], a[9], a[10]};
        float s[3];
        for (int c = 0; c < 3; ++c) s[c] = std::exp(body.log_scale[3 * k + static_cast<size_t>(c)]);
        core::covariance_from_rotation_scale(&body.rotation[4 * k], s, l, &cloud.cov[6 * k]);
        shader.shade(pose, k, l, &normals[3 * k], &cloud.color[3 * k]);
        cloud.opacity[k] = body.opacity[k];
      }
    });
    for (const auto& cam : cap.cameras) {
      core::ImageF white, black;
      raster.render(cloud, cam.camera, {{1, 1, 1}}, white);
      raster.render(cloud, cam.camera, {{0, 0, 0}}, black);
      core::ImageRGB8 mask;
      mask.width = white.width;
      mask.height = white.height;
      mask.pixels.resize(white.rgb.size());
      for (size_t p = 0; p < white.rgb.size() / 3; ++p) {
        const float t = white.rgb[3 * p] - black.rgb[3 * p];  // the transmittance left for the background
        const uint8_t m = core::to_u8(1.0f - t);
        mask.pixels[3 * p] = mask.pixels[3 * p + 1] = mask.pixels[3 * p + 2] = m;
      }
      if (auto s = core::write_png(cap.image_path(cam.id, cap.frames[f].index), core::to_rgb8(white)); !s) return s;
      if (auto s = core::write_png(cap.mask_path(cam.id, cap.frames[f].index), mask); !s) return s;
    }
    if (f % 30 == 0 || f + 1 == cap.frames.size()) say(fmt::format("synth: frame {}/{} ({} cameras)", f + 1, cap.frames.size(), cap.cameras.size()));
  }
  return write_capture_json(cap);
}

}  // namespace splatcast::train
