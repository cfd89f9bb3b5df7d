// Synthetic capture generator (see synth.h): ground truth outside the model family (global or
// studio lighting), rendered with the CPU reference rasterizer.
#include "splatcast/train/synth.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/gaussian_cloud.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/pose.h"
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

// How much of Gaussian k's skinning goes to joint j.
float skin_weight(const core::ModelData& body, size_t k, int j) {
  float w = 0;
  for (size_t m = 0; m < 4; ++m) {
    if (body.skin_joint[4 * k + m] == j) w += body.skin_weight[4 * k + m];
  }
  return w;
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
      const float w = skin_weight(body, k, j);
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

// The studio ground truth (see synth.h): most of the body is lit the same in every pose, and what
// changes is local — where parts meet, where a joint bends, where cloth slides, and the face.
struct StudioShader {
  const core::ModelData& body;

  float joint_distance(size_t k, int j) const {
    const float* x = &body.position[3 * k];
    const float* c = &body.joint_rest[3 * static_cast<size_t>(j)];
    return std::sqrt((x[0] - c[0]) * (x[0] - c[0]) + (x[1] - c[1]) * (x[1] - c[1]) + (x[2] - c[2]) * (x[2] - c[2]));
  }

  void shade(const core::PoseParams& pose, size_t k, const float l[9], const float n_canonical[3], float out[3]) const {
    const float* x = &body.position[3 * k];
    const float* albedo = &body.color[3 * k];
    // Rigid parts: shoes, hair and the head's back, a belt buckle — lit the same whatever the pose.
    const bool shoe = x[1] < 0.11f;
    const bool hair = x[1] > 1.62f && skin_weight(body, k, 15) > 0.5f && x[2] < 0.05f;
    const bool buckle = std::abs(x[0]) < 0.045f && x[1] > 0.93f && x[1] < 0.99f && x[2] > 0.07f;
    if (shoe || hair || buckle) {
      for (int c = 0; c < 3; ++c) out[c] = albedo[c] * 0.9f;
      return;
    }
    // Soft light: mostly ambient, a weak key on the posed normal.
    float n[3];
    for (int r = 0; r < 3; ++r) n[r] = l[3 * r] * n_canonical[0] + l[3 * r + 1] * n_canonical[1] + l[3 * r + 2] * n_canonical[2];
    const float nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) + 1e-12f;
    const float key = std::max(0.0f, (0.3f * n[0] + 0.8f * n[1] + 0.52f * n[2]) / nn);
    float f = 0.84f + 0.08f * key;
    // Occlusion where parts meet: the armpits and the torso's sides with the arm lowered (the rest
    // pose is a T: a lowered arm is a large shoulder rotation), the inner thighs with the legs together.
    for (int shoulder : {16, 17}) {
      const float d = joint_distance(k, shoulder);
      const float near = std::exp(-d * d / (2 * 0.09f * 0.09f));
      const float side = std::abs(x[0]) > 0.1f && std::abs(x[0]) < 0.24f && x[1] > 1.0f && x[1] < 1.4f ? 1.0f : 0.0f;
      const float lowered = smoothstep(0.5f, 1.3f, joint_angle(pose, shoulder));
      f *= 1.0f - 0.5f * lowered * std::max(near, 0.6f * side * (x[0] * body.joint_rest[3 * static_cast<size_t>(shoulder)] > 0 ? 1.0f : 0.0f));
    }
    if (std::abs(x[0]) < 0.09f && x[1] > 0.5f && x[1] < 0.88f) {
      const float apart = smoothstep(0.05f, 0.6f, std::max(joint_angle(pose, 1), joint_angle(pose, 2)));
      f *= 1.0f - 0.35f * (1.0f - apart);
    }
    // Folds only near the bending joint (elbows, knees, hips), growing with the bend.
    for (int j : {1, 2, 4, 5, 18, 19}) {
      const float d = joint_distance(k, j);
      if (d > 0.2f) continue;
      const float near = std::exp(-d * d / (2 * 0.06f * 0.06f));
      const float bend = joint_angle(pose, j);
      const float stripes = 0.5f + 0.5f * std::sin(90.0f * (x[0] + x[1] + 0.4f * x[2]) + 3.0f * bend);
      f *= 1.0f - near * smoothstep(0.2f, 1.4f, bend) * (0.25f + 0.35f * stripes);
    }
    // Cloth that slides: the shirt hem with the torso's bend, the sleeve cuffs with the elbows.
    if (x[1] > 0.95f && x[1] < 1.05f && std::abs(x[0]) < 0.22f) {
      const float lean = joint_angle(pose, 3) + joint_angle(pose, 6);
      f *= 1.0f + 0.2f * std::sin(60.0f * (x[1] + 0.05f * lean));
    }
    for (int elbow : {18, 19}) {
      const float d = joint_distance(k, elbow);
      if (d > 0.08f && d < 0.16f) f *= 1.0f + 0.18f * std::sin(70.0f * d - 2.5f * joint_angle(pose, elbow));
    }
    // The face follows the expression: the mouth opens dark, the cheeks lift, the brows move.
    if (skin_weight(body, k, 15) > 0.5f && x[2] > 0.06f && x[1] > 1.5f && x[1] < 1.7f) {
      const float* e = &pose[core::kExpression];
      const float mouth = std::exp(-(x[0] * x[0] / (2 * 0.025f * 0.025f) + (x[1] - 1.573f) * (x[1] - 1.573f) / (2 * 0.012f * 0.012f)));
      f *= 1.0f - 0.6f * mouth * smoothstep(0.0f, 1.5f, e[0]);
      const float cheeks = std::exp(-((std::abs(x[0]) - 0.045f) * (std::abs(x[0]) - 0.045f) + (x[1] - 1.6f) * (x[1] - 1.6f)) / (2 * 0.02f * 0.02f));
      f *= 1.0f + 0.25f * cheeks * std::tanh(e[1]);
      const float brow_y = 1.655f + 0.01f * std::tanh(e[2]);
      const float brows = std::exp(-(x[1] - brow_y) * (x[1] - brow_y) / (2 * 0.005f * 0.005f)) * (std::abs(x[0]) > 0.012f ? 1.0f : 0.0f);
      f *= 1.0f - 0.45f * brows;
      f *= 1.0f + 0.08f * std::sin(3.0f * e[3] + 40.0f * x[0]) * smoothstep(1.52f, 1.6f, x[1]);
    }
    for (int c = 0; c < 3; ++c) out[c] = albedo[c] * f;
  }
};

// A smooth expression trajectory (the 10 FLAME coefficients) for frame i: sums of sines whose
// frequencies come from `set` — the held-out frames use another set than the training frames.
void drive_expression(core::PoseParams& pose, size_t i, int set) {
  for (int e = 0; e < 10; ++e) {
    const double w = (set == 0 ? 0.045 : 0.071) * (1 + 0.37 * e);
    const double phase = (set == 0 ? 0.3 : 1.9) * e;
    const double amplitude = e < 3 ? 1.2 : 0.6;
    pose[static_cast<size_t>(core::kExpression + e)] =
        static_cast<float>(amplitude * std::sin(w * static_cast<double>(i) + phase) * (e == 0 ? 0.5 : 1.0) + (e == 0 ? 0.6 : 0.0));
  }
}

}  // namespace

SynthOptions studio_synth_options() {
  SynthOptions o;
  o.lighting = SynthLighting::kStudio;
  o.width = 256;
  o.height = 342;
  o.ring_cameras = 8;
  o.ring_heights = 2;
  o.held_out_cameras = 2;
  o.frames = 400;
  o.held_out_frames = 60;  // all the held-out wave has at every 2nd frame
  return o;
}

core::Status make_synthetic_capture(const std::filesystem::path& dir, const SynthOptions& o,
                                    const std::function<void(const std::string&)>& progress) {
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  if (o.width < 16 || o.height < 16 || o.width > 4096 || o.height > 4096) return make_error("synth: image size {}x{} outside 16..4096", o.width, o.height);
  if (o.ring_cameras < 8) return make_error("synth: at least 8 ring cameras (got {})", o.ring_cameras);
  if (o.frames < 1 || o.held_out_frames < 0) return make_error("synth: frames must be positive");
  if (o.ring_heights < 1 || o.ring_heights > 2) return make_error("synth: 1 or 2 ring heights (got {})", o.ring_heights);
  const bool studio = o.lighting == SynthLighting::kStudio;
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
  if (studio) {
    for (size_t i = 0; i < chosen.size(); ++i) drive_expression(chosen[i], i, 0);
    for (size_t i = 0; i < held_poses.size(); ++i) drive_expression(held_poses[i], i, 1);
  }

  Capture cap;
  cap.dir = dir;
  cap.name = fmt::format("synthetic-{}{}x{}-{}f", studio ? "studio-" : "", o.width, o.height, o.frames);
  const std::array<double, 3> target = {0, 0.9, 0};
  const int ring = o.ring_cameras + o.held_out_cameras;
  int ring_index = 0;
  for (int h = 0; h < o.ring_heights; ++h) {
    for (int i = 0; i < o.ring_cameras; ++i) {
      const double az = 360.0 * (i + 0.5 * h) / o.ring_cameras;
      cap.cameras.push_back({fmt::format("ring{:02d}", ring_index++), core::Camera::orbit(target, az, h == 0 ? 10 : 35, 2.8, o.width, o.height, 40)});
    }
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
  const StudioShader studio_shader{body};
  core::ThreadPool& pool = core::ThreadPool::shared();
  core::Rasterizer raster(&pool);
  core::GaussianCloud cloud;
  cloud.resize(n);
  std::vector<core::Affine34> skin(body.num_joints());
  for (const auto& cam : cap.cameras) {
    std::filesystem::create_directories(cap.image_path(cam.id, 0).parent_path());
    std::filesystem::create_directories(cap.mask_path(cam.id, 0).parent_path());
  }
  std::vector<core::ImageRGB8> images(cap.cameras.size()), masks(cap.cameras.size());
  std::vector<core::Status> written(cap.cameras.size(), core::ok_status());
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
        if (studio) {
          studio_shader.shade(pose, k, l, &normals[3 * k], &cloud.color[3 * k]);
        } else {
          shader.shade(pose, k, l, &normals[3 * k], &cloud.color[3 * k]);
        }
        cloud.opacity[k] = body.opacity[k];
      }
    });
    // Render the cameras one after another (the rasterizer uses every core), then compress and
    // write their PNGs in parallel: zlib is the serial part otherwise.
    for (size_t c = 0; c < cap.cameras.size(); ++c) {
      core::ImageF white, black;
      raster.render(cloud, cap.cameras[c].camera, {{1, 1, 1}}, white);
      raster.render(cloud, cap.cameras[c].camera, {{0, 0, 0}}, black);
      core::ImageRGB8& mask = masks[c];
      mask.width = white.width;
      mask.height = white.height;
      mask.pixels.resize(white.rgb.size());
      for (size_t p = 0; p < white.rgb.size() / 3; ++p) {
        const float t = white.rgb[3 * p] - black.rgb[3 * p];  // the transmittance left for the background
        const uint8_t m = core::to_u8(1.0f - t);
        mask.pixels[3 * p] = mask.pixels[3 * p + 1] = mask.pixels[3 * p + 2] = m;
      }
      images[c] = core::to_rgb8(white);
    }
    core::run_parallel(&pool, cap.cameras.size(), 1, [&](size_t b, size_t e) {
      for (size_t c = b; c < e; ++c) {
        const auto& id = cap.cameras[c].id;
        written[c] = core::write_png(cap.image_path(id, cap.frames[f].index), images[c]);
        if (written[c]) written[c] = core::write_png(cap.mask_path(id, cap.frames[f].index), masks[c]);
      }
    });
    for (const auto& s : written) {
      if (!s) return s;
    }
    if (f % 30 == 0 || f + 1 == cap.frames.size()) say(fmt::format("synth: frame {}/{} ({} cameras)", f + 1, cap.frames.size(), cap.cameras.size()));
  }
  return write_capture_json(cap);
}

}  // namespace splatcast::train
