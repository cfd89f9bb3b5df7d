// Procedural motions, written as joint rotations composed in each joint's parent frame.
#include "splatcast/core/motion.h"

#include <cmath>

#include "splatcast/core/skeleton.h"

namespace splatcast::core {
namespace {

constexpr double kTwoPi = 6.283185307179586;

Mat3d rx(double a) { return Eigen::AngleAxisd(a, Vec3d::UnitX()).toRotationMatrix(); }
Mat3d ry(double a) { return Eigen::AngleAxisd(a, Vec3d::UnitY()).toRotationMatrix(); }
Mat3d rz(double a) { return Eigen::AngleAxisd(a, Vec3d::UnitZ()).toRotationMatrix(); }

void set_joint(PoseParams& p, int joint, const Mat3d& r) {
  const Vec3d w = axis_angle_from_matrix(r);
  const size_t base = joint == 0 ? kGlobalOrient : static_cast<size_t>(kBodyPose + 3 * (joint - 1));
  for (int a = 0; a < 3; ++a) p[base + static_cast<size_t>(a)] = static_cast<float>(w[a]);
}

// Joint indices (DESIGN.md §3).
enum J { kPelvis = 0, kLHip = 1, kRHip = 2, kSpine1 = 3, kLKnee = 4, kRKnee = 5, kSpine2 = 6, kLAnkle = 7,
         kRAnkle = 8, kSpine3 = 9, kNeck = 12, kHead = 15, kLShoulder = 16, kRShoulder = 17, kLElbow = 18,
         kRElbow = 19, kLWrist = 20, kRWrist = 21 };

PoseParams walk(double t) {
  PoseParams p{};
  const double phi = kTwoPi * t / 1.1;
  const double s = std::sin(phi), c = std::cos(phi);
  set_joint(p, kLHip, rx(-0.45 * s));
  set_joint(p, kRHip, rx(0.45 * s));
  set_joint(p, kLKnee, rx(0.1 + 0.65 * std::max(0.0, c)));
  set_joint(p, kRKnee, rx(0.1 + 0.65 * std::max(0.0, -c)));
  set_joint(p, kLAnkle, rx(-0.15 * s));
  set_joint(p, kRAnkle, rx(0.15 * s));
  set_joint(p, kLShoulder, rx(0.35 * s) * rz(-1.2));
  set_joint(p, kRShoulder, rx(-0.35 * s) * rz(1.2));
  set_joint(p, kLElbow, ry(-0.35 - 0.2 * std::max(0.0, s)));
  set_joint(p, kRElbow, ry(0.35 + 0.2 * std::max(0.0, -s)));
  set_joint(p, kSpine1, ry(0.08 * s));
  set_joint(p, kPelvis, ry(-0.06 * s));
  p[kRootTranslation + 1] = static_cast<float>(-0.02 + 0.015 * std::cos(2 * phi));
  return p;
}

PoseParams wave(double t) {
  PoseParams p{};
  const double phi = kTwoPi * t / 1.0;
  set_joint(p, kLShoulder, rz(-1.25));
  set_joint(p, kLElbow, ry(-0.25));
  set_joint(p, kRShoulder, rz(-0.35));
  set_joint(p, kRElbow, rz(-1.5 + 0.45 * std::sin(phi)));
  set_joint(p, kRWrist, rz(0.25 * std::sin(phi + 0.5)));
  set_joint(p, kHead, ry(0.15 * std::sin(0.5 * phi)) * rx(0.08));
  set_joint(p, kSpine2, rz(0.05 * std::sin(phi)));
  p[kExpression] = static_cast<float>(0.5 + 0.5 * std::sin(3 * phi));  // talking
  p[kExpression + 1] = static_cast<float>(0.3 * std::sin(2 * phi));
  return p;
}

PoseParams squat(double t) {
  PoseParams p{};
  const double s = 0.5 - 0.5 * std::cos(kTwoPi * t / 2.0);
  set_joint(p, kLHip, rx(-1.25 * s));
  set_joint(p, kRHip, rx(-1.25 * s));
  set_joint(p, kLKnee, rx(2.0 * s));
  set_joint(p, kRKnee, rx(2.0 * s));
  set_joint(p, kLAnkle, rx(-0.7 * s));
  set_joint(p, kRAnkle, rx(-0.7 * s));
  set_joint(p, kSpine1, rx(0.35 * s));
  set_joint(p, kLShoulder, ry(-1.3 * s) * rz(-1.2 * (1 - s)));
  set_joint(p, kRShoulder, ry(1.3 * s) * rz(1.2 * (1 - s)));
  set_joint(p, kLElbow, ry(-1.6 * s));
  set_joint(p, kRElbow, ry(1.6 * s));
  p[kRootTranslation + 1] = static_cast<float>(-0.36 * s);
  p[kRootTranslation + 2] = static_cast<float>(-0.08 * s);
  return p;
}

PoseParams idle(double t) {
  PoseParams p{};
  const double b = std::sin(kTwoPi * t / 3.5);
  set_joint(p, kLShoulder, rz(-1.2 - 0.03 * b));
  set_joint(p, kRShoulder, rz(1.2 + 0.03 * b));
  set_joint(p, kLElbow, ry(-0.15));
  set_joint(p, kRElbow, ry(0.15));
  set_joint(p, kSpine3, rx(0.03 * b));
  set_joint(p, kNeck, ry(0.1 * std::sin(kTwoPi * t / 6.0)));
  return p;
}

}  // namespace

std::vector<std::string> procedural_motion_names() { return {"walk", "wave", "squat", "idle"}; }

Result<PoseSequence> procedural_motion(std::string_view name, double seconds, double fps) {
  if (!(fps > 0 && fps <= 1000)) return make_error("motion: fps {} outside (0, 1000]", fps);
  if (!(seconds > 0 && seconds <= 3600)) return make_error("motion: duration {} s outside (0, 3600]", seconds);
  PoseParams (*fn)(double) = nullptr;
  if (name == "walk") fn = walk;
  if (name == "wave") fn = wave;
  if (name == "squat") fn = squat;
  if (name == "idle") fn = idle;
  if (!fn) return make_error("motion: unknown procedural motion '{}' (walk, wave, squat, idle)", name);
  PoseSequence seq;
  seq.fps = fps;
  seq.source = "procedural:" + std::string(name);
  const auto count = static_cast<size_t>(std::max(1.0, std::round(seconds * fps)));
  for (size_t i = 0; i < count; ++i) seq.frames.push_back(fn(static_cast<double>(i) / fps));
  return seq;
}

}  // namespace splatcast::core
