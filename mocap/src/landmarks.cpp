// Body landmarks → pose parameters: the landmark model of a skeleton, and its inverse.
#include "splatcast/mocap/landmarks.h"

#include <algorithm>
#include <cmath>

#include "splatcast/core/skeleton.h"

namespace splatcast::mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
using core::Quatd;

// Where each landmark that is not a joint sits at rest, relative to the joint that carries it (the
// person's left; the right is mirrored in x). Metres, rest frame (+Y up, facing +Z, left +X).
struct Attached {
  int landmark, joint;
  Vec3d offset;
};
const std::array<Attached, 19>& attached_landmarks() {
  static const std::array<Attached, 19> table = {{
      {kNose, 15, {0, 0.02, 0.10}},
      {kLeftEyeInner, 15, {0.015, 0.05, 0.09}},
      {kLeftEye, 15, {0.032, 0.05, 0.085}},
      {kLeftEyeOuter, 15, {0.045, 0.05, 0.075}},
      {kRightEyeInner, 15, {-0.015, 0.05, 0.09}},
      {kRightEye, 15, {-0.032, 0.05, 0.085}},
      {kRightEyeOuter, 15, {-0.045, 0.05, 0.075}},
      {kLeftEar, 15, {0.075, 0.03, 0.0}},
      {kRightEar, 15, {-0.075, 0.03, 0.0}},
      {kMouthLeft, 15, {0.025, -0.02, 0.09}},
      {kMouthRight, 15, {-0.025, -0.02, 0.09}},
      {kLeftIndex, 20, {0.09, 0.0, 0.02}},
      {kRightIndex, 21, {-0.09, 0.0, 0.02}},
      {kLeftPinky, 20, {0.08, 0.0, -0.035}},
      {kRightPinky, 21, {-0.08, 0.0, -0.035}},
      {kLeftThumb, 20, {0.04, -0.01, 0.045}},
      {kRightThumb, 21, {-0.04, -0.01, 0.045}},
      {kLeftHeel, 7, {0.0, -0.06, -0.05}},
      {kRightHeel, 8, {0.0, -0.06, -0.05}},
  }};
  return table;
}
// Landmarks that are joints, and the toes (a point ahead of the foot joint).
constexpr std::array<std::pair<int, int>, 12> kJointLandmarks = {{{kLeftShoulder, 16}, {kRightShoulder, 17}, {kLeftElbow, 18},
                                                                   {kRightElbow, 19}, {kLeftWrist, 20}, {kRightWrist, 21},
                                                                   {kLeftHip, 1}, {kRightHip, 2}, {kLeftKnee, 4},
                                                                   {kRightKnee, 5}, {kLeftAnkle, 7}, {kRightAnkle, 8}}};
const Vec3d kToeOffset(0.0, -0.02, 0.07);  // from the foot joint (10, 11)

// The orthonormal frame of a primary direction and a secondary one (made orthogonal to it).
Mat3d frame_of(const Vec3d& primary, const Vec3d& secondary) {
  const Vec3d a = primary.normalized();
  const Vec3d b = (secondary - secondary.dot(a) * a).normalized();
  Mat3d f;
  f.col(0) = a;
  f.col(1) = b;
  f.col(2) = a.cross(b);
  return f;
}
// The rotation taking the rest pair (a0, b0) onto the tracked pair (a, b).
Mat3d align(const Vec3d& a0, const Vec3d& b0, const Vec3d& a, const Vec3d& b) { return frame_of(a, b) * frame_of(a0, b0).transpose(); }
bool pair_ok(const Vec3d& a, const Vec3d& b) {
  const double na = a.norm(), nb = b.norm();
  return na > 1e-6 && nb > 1e-6 && a.cross(b).norm() > 0.05 * na * nb;  // at least ~3° apart
}
Mat3d axis_rotation(const Vec3d& axis, double angle) { return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(); }
// The rotation r^fraction (same axis, a fraction of the angle).
Mat3d fraction_of(const Mat3d& r, double fraction) { return core::rodrigues(fraction * core::axis_angle_from_matrix(r)); }
// Caps a rotation's angle at `max_angle`.
Mat3d capped(const Mat3d& r, double max_angle) {
  const Vec3d aa = core::axis_angle_from_matrix(r);
  const double a = aa.norm();
  return a > max_angle ? core::rodrigues(aa * (max_angle / a)) : r;
}
double angle_between(const Vec3d& a, const Vec3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

// A hinge: the flexion θ about `axis0` (in the upper bone's frame) for which the rest bones
// (d0, Rot(θ) f0) make the tracked angle between (d, f). Searched over [0, max_flexion].
double hinge_flexion(const Vec3d& d0, const Vec3d& f0, const Vec3d& axis0, const Vec3d& d, const Vec3d& f, double max_flexion) {
  const double target = angle_between(d, f);
  auto g = [&](double t) { return angle_between(d0, axis_rotation(axis0, t) * f0) - target; };
  constexpr int kSteps = 90;
  double best = 0, best_err = std::fabs(g(0));
  double lo = 0, hi = 0;
  bool bracket = false;
  double prev = g(0);
  for (int i = 1; i <= kSteps; ++i) {
    const double t = max_flexion * i / kSteps;
    const double v = g(t);
    if (std::fabs(v) < best_err) best = t, best_err = std::fabs(v);
    if (!bracket && (prev <= 0) != (v <= 0)) {
      lo = max_flexion * (i - 1) / kSteps, hi = t, bracket = true;
    }
    prev = v;
  }
  if (!bracket) return best;
  double glo = g(lo);
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi), gm = g(mid);
    if ((gm <= 0) == (glo <= 0)) {
      lo = mid, glo = gm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

// Total rotation each joint may take (the hinges' flexion is limited apart).
constexpr std::array<double, 22> kMaxAngle = {
    kPi,       130 * kDeg, 130 * kDeg, 40 * kDeg,  150 * kDeg, 150 * kDeg, 40 * kDeg,  60 * kDeg,
    60 * kDeg, 40 * kDeg,  30 * kDeg,  30 * kDeg,  60 * kDeg,  30 * kDeg,  30 * kDeg,  60 * kDeg,
    170 * kDeg, 170 * kDeg, 150 * kDeg, 150 * kDeg, 90 * kDeg, 90 * kDeg};
constexpr double kMaxFlexion = 155 * kDeg;

}  // namespace

Landmarks landmarks_of_pose(const core::PoseParams& pose, std::span<const float> joint_rest) {
  std::array<core::Affine34, core::kNumJoints> skin{};
  std::array<core::Mat34d, core::kNumJoints> global{};
  core::forward_kinematics(pose, core::kSmplxParents, joint_rest, skin, global);
  auto rest = [&](int j) {
    return Vec3d(joint_rest[static_cast<size_t>(3 * j)], joint_rest[static_cast<size_t>(3 * j + 1)], joint_rest[static_cast<size_t>(3 * j + 2)]);
  };
  auto posed = [&](int j, const Vec3d& rest_point) {
    const auto& g = global[static_cast<size_t>(j)];
    return Vec3d(g.block<3, 3>(0, 0) * (rest_point - rest(j)) + g.col(3));
  };
  Landmarks out;
  for (const auto& [landmark, joint] : kJointLandmarks) out[static_cast<size_t>(landmark)] = {posed(joint, rest(joint)), 1.0};
  for (const auto& a : attached_landmarks()) out[static_cast<size_t>(a.landmark)] = {posed(a.joint, rest(a.joint) + a.offset), 1.0};
  out[kLeftFootIndex] = {posed(10, rest(10) + kToeOffset), 1.0};
  out[kRightFootIndex] = {posed(11, rest(11) + kToeOffset), 1.0};
  return out;
}

double OneEuroFilter::filter(double value, double dt) {
  if (!have_ || !(dt > 0)) {
    have_ = true;
    value_ = value;
    derivative_ = 0;
    return value;
  }
  auto alpha = [dt](double cutoff) {
    const double tau = 1.0 / (2 * kPi * cutoff);
    return 1.0 / (1.0 + tau / dt);
  };
  const double d = (value - value_) / dt;
  derivative_ += alpha(d_cutoff_) * (d - derivative_);
  const double cutoff = min_cutoff_ + beta_ * std::fabs(derivative_);
  value_ += alpha(cutoff) * (value - value_);
  return value_;
}

LandmarkSolver::LandmarkSolver(std::span<const float> joint_rest, LandmarkSolverOptions options) : options_(options) {
  rest_.resize(core::kNumJoints);
  for (int j = 0; j < core::kNumJoints; ++j) {
    rest_[static_cast<size_t>(j)] = Vec3d(joint_rest[static_cast<size_t>(3 * j)], joint_rest[static_cast<size_t>(3 * j + 1)],
                                          joint_rest[static_cast<size_t>(3 * j + 2)]);
  }
  core::PoseParams zero{};
  rest_landmarks_ = landmarks_of_pose(zero, joint_rest);
  reset();
}

void LandmarkSolver::reset() {
  local_.fill(Mat3d::Identity());
  translation_ = Vec3d::Zero();
  filters_.assign(3 * kNumPoseLandmarks,
                  OneEuroFilter(options_.filter_min_cutoff_hz, options_.filter_beta, options_.filter_derivative_cutoff_hz));
}

core::PoseParams LandmarkSolver::solve(const Landmarks& input, double dt, SolveReport* report) {
  if (!std::isfinite(dt) || dt < 0) dt = 0;
  const auto& parents = core::kSmplxParents;
  // Usable landmarks: finite, visible, near the hips; filtered.
  std::array<bool, kNumPoseLandmarks> ok{};
  Landmarks lm = input;
  auto finite = [](const Landmark& l) { return l.position.allFinite() && std::isfinite(l.visibility); };
  const bool hips_seen = finite(input[kLeftHip]) && finite(input[kRightHip]) && input[kLeftHip].visibility >= options_.min_visibility &&
                         input[kRightHip].visibility >= options_.min_visibility;
  const Vec3d hip_centre = hips_seen ? Vec3d(0.5 * (input[kLeftHip].position + input[kRightHip].position)) : Vec3d::Zero();
  SolveReport r;
  double visibility_sum = 0;
  for (int i = 0; i < kNumPoseLandmarks; ++i) {
    const Landmark& l = input[static_cast<size_t>(i)];
    ok[static_cast<size_t>(i)] = hips_seen && finite(l) && l.visibility >= options_.min_visibility &&
                                 (l.position - hip_centre).norm() <= options_.max_landmark_distance_m;
    if (!ok[static_cast<size_t>(i)]) continue;
    ++r.landmarks_used;
    visibility_sum += std::min(1.0, l.visibility);
    if (options_.filter) {
      for (int a = 0; a < 3; ++a) lm[static_cast<size_t>(i)].position[a] = filters_[static_cast<size_t>(3 * i + a)].filter(l.position[a], dt);
    }
  }
  r.body_found = hips_seen && ok[kLeftHip] && ok[kRightHip];
  r.confidence = r.landmarks_used ? visibility_sum / r.landmarks_used : 0;
  auto P = [&](int i) -> const Vec3d& { return lm[static_cast<size_t>(i)].position; };
  auto R0 = [&](int i) -> const Vec3d& { return rest_landmarks_[static_cast<size_t>(i)].position; };
  auto all = [&](std::initializer_list<int> ids) {
    for (int i : ids) {
      if (!ok[static_cast<size_t>(i)]) return false;
    }
    return true;
  };
  auto J = [&](int j) -> const Vec3d& { return rest_[static_cast<size_t>(j)]; };

  // What this frame decides, as local rotations (nullopt: held, easing to rest).
  std::array<std::optional<Mat3d>, 22> solved{};
  std::array<std::optional<Mat3d>, 22> target_global{};  // for joints solved as world rotations
  // A straight limb shows no twist: only its bone's tracked direction (and the rest one).
  std::array<std::optional<std::pair<Vec3d, Vec3d>>, 22> direction_only{};
  if (r.body_found) {
    const Vec3d hip_mid = 0.5 * (P(kLeftHip) + P(kRightHip)), hip_mid0 = 0.5 * (R0(kLeftHip) + R0(kRightHip));
    const Vec3d across = P(kLeftHip) - P(kRightHip), across0 = R0(kLeftHip) - R0(kRightHip);
    const bool shoulders = all({kLeftShoulder, kRightShoulder});
    Mat3d pelvis;
    Mat3d chest;
    if (shoulders) {
      const Vec3d sh_mid = 0.5 * (P(kLeftShoulder) + P(kRightShoulder)), sh_mid0 = 0.5 * (R0(kLeftShoulder) + R0(kRightShoulder));
      pelvis = align(across0, sh_mid0 - hip_mid0, across, sh_mid - hip_mid);
      chest = align(R0(kLeftShoulder) - R0(kRightShoulder), sh_mid0 - hip_mid0, P(kLeftShoulder) - P(kRightShoulder), sh_mid - hip_mid);
      // The turn from the pelvis to the chest, shared by the three spine joints.
      const Mat3d third = fraction_of(pelvis.transpose() * chest, 1.0 / 3.0);
      solved[3] = solved[6] = solved[9] = third;
    } else {
      // No shoulders: the pelvis keeps its last tilt about the hips' axis.
      pelvis = align(across0, Vec3d::UnitY(), across, local_[0] * Vec3d::UnitY());
      chest = pelvis;
    }
    target_global[0] = pelvis;
    solved[13] = solved[14] = Mat3d::Identity();  // collars at rest
    solved[10] = solved[11] = Mat3d::Identity();  // toes at rest
    // Root translation: the hips' midpoint where the pelvis puts it.
    if (options_.translate) translation_ = hip_mid - J(0) - pelvis * (hip_mid0 - J(0));

    // Head: ears across, nose forward; the turn from the chest shared by neck and head.
    if (shoulders && all({kNose, kLeftEar, kRightEar})) {
      const Vec3d ear_mid = 0.5 * (P(kLeftEar) + P(kRightEar)), ear_mid0 = 0.5 * (R0(kLeftEar) + R0(kRightEar));
      const Mat3d head = align(R0(kLeftEar) - R0(kRightEar), R0(kNose) - ear_mid0, P(kLeftEar) - P(kRightEar), P(kNose) - ear_mid);
      const Mat3d half = fraction_of(chest.transpose() * head, 0.5);
      solved[12] = solved[15] = half;
    }

    // Limbs: a hinge's flexion from the angle between its two bones, then the upper bone's full
    // rotation (twist included) from the pair; the hand and the foot from three points each.
    struct Limb {
      int upper, lower, end;         // joints: hip/shoulder, knee/elbow, ankle/wrist
      int l_upper, l_lower, l_end;   // their landmarks
      Vec3d axis0;                   // the hinge axis at rest, in the upper bone's frame
    };
    const std::array<Limb, 4> limbs = {{{1, 4, 7, kLeftHip, kLeftKnee, kLeftAnkle, Vec3d::UnitX()},
                                        {2, 5, 8, kRightHip, kRightKnee, kRightAnkle, Vec3d::UnitX()},
                                        {16, 18, 20, kLeftShoulder, kLeftElbow, kLeftWrist, -Vec3d::UnitY()},
                                        {17, 19, 21, kRightShoulder, kRightElbow, kRightWrist, Vec3d::UnitY()}}};
    for (const Limb& limb : limbs) {
      if (!all({limb.l_upper, limb.l_lower, limb.l_end})) continue;
      const Vec3d d = P(limb.l_lower) - P(limb.l_upper), f = P(limb.l_end) - P(limb.l_lower);
      const Vec3d d0 = J(limb.lower) - J(limb.upper), f0 = J(limb.end) - J(limb.lower);
      if (d.norm() < 1e-6 || f.norm() < 1e-6) continue;
      double theta = hinge_flexion(d0, f0, limb.axis0, d, f, kMaxFlexion);
      if (options_.joint_limits) theta = std::clamp(theta, 0.0, kMaxFlexion);
      const Mat3d hinge = axis_rotation(limb.axis0, theta);
      solved[static_cast<size_t>(limb.lower)] = hinge;
      const Vec3d bent0 = hinge * f0;
      if (pair_ok(d0, bent0) && pair_ok(d, f)) {
        target_global[static_cast<size_t>(limb.upper)] = align(d0, bent0, d, f);
      } else {
        direction_only[static_cast<size_t>(limb.upper)] = std::make_pair(d, d0);
      }
    }
    // Hands: index and pinky about the wrist. Feet: heel, toe and ankle.
    auto hand = [&](int joint, int wrist, int index, int pinky) {
      if (!all({wrist, index, pinky})) return;
      target_global[static_cast<size_t>(joint)] = align(0.5 * (R0(index) + R0(pinky)) - R0(wrist), R0(index) - R0(pinky),
                                                        0.5 * (P(index) + P(pinky)) - P(wrist), P(index) - P(pinky));
    };
    auto foot = [&](int joint, int ankle, int heel, int toe) {
      if (!all({ankle, heel, toe})) return;
      target_global[static_cast<size_t>(joint)] = align(R0(toe) - R0(heel), R0(ankle) - R0(heel), P(toe) - P(heel), P(ankle) - P(heel));
    };
    hand(20, kLeftWrist, kLeftIndex, kLeftPinky);
    hand(21, kRightWrist, kRightIndex, kRightPinky);
    foot(7, kLeftAnkle, kLeftHeel, kLeftFootIndex);
    foot(8, kRightAnkle, kRightHeel, kRightFootIndex);
  }

  // Locals in hierarchy order, each against its parent's final rotation; what is not decided
  // holds its last local and eases towards rest.
  const double ease = options_.rest_time_constant_s > 0 ? 1.0 - std::exp(-dt / options_.rest_time_constant_s) : 1.0;
  std::array<Mat3d, 22> global{};
  for (int j = 0; j < 22; ++j) {
    const int parent = parents[static_cast<size_t>(j)];
    const Mat3d parent_global = parent < 0 ? Mat3d::Identity() : global[static_cast<size_t>(parent)];
    std::optional<Mat3d> local = solved[static_cast<size_t>(j)];
    if (const auto& tg = target_global[static_cast<size_t>(j)]) {
      local = Mat3d(parent_global.transpose() * *tg);
    } else if (const auto& dir = direction_only[static_cast<size_t>(j)]) {
      // The minimal turn of the bone onto its tracked direction from where its last local puts
      // it: the twist it had relative to its parent stays.
      const Mat3d held = parent_global * local_[static_cast<size_t>(j)];
      const Mat3d turn = Quatd::FromTwoVectors(held * dir->second, dir->first).toRotationMatrix();
      local = Mat3d(parent_global.transpose() * turn * held);
    }
    Mat3d chosen;
    if (local) {
      chosen = options_.joint_limits && j > 0 ? capped(*local, kMaxAngle[static_cast<size_t>(j)]) : *local;
    } else {
      chosen = fraction_of(local_[static_cast<size_t>(j)], 1.0 - ease);  // towards rest
      if (r.body_found) r.held_joints.push_back(j);
    }
    // Keep the matrix a rotation (repeated composition drifts).
    chosen = Quatd(chosen).normalized().toRotationMatrix();
    local_[static_cast<size_t>(j)] = chosen;
    global[static_cast<size_t>(j)] = parent_global * chosen;
  }
  if (!r.body_found) {
    for (int j = 0; j < 22; ++j) r.held_joints.push_back(j);
  }

  core::PoseParams p{};
  for (int a = 0; a < 3; ++a) p[static_cast<size_t>(a)] = static_cast<float>(options_.translate ? translation_[a] : 0.0);
  for (int j = 0; j < 22; ++j) {
    const Vec3d aa = core::axis_angle_from_matrix(local_[static_cast<size_t>(j)]);
    const size_t base = j == 0 ? core::kGlobalOrient : static_cast<size_t>(core::kBodyPose + 3 * (j - 1));
    for (int a = 0; a < 3; ++a) p[base + static_cast<size_t>(a)] = static_cast<float>(aa[a]);
  }
  if (!core::validate_pose(p)) {  // cannot happen with finite rotations; never hand out a bad pose
    p.fill(0.0f);
    translation_.setZero();
    local_.fill(Mat3d::Identity());
  }
  if (report) *report = std::move(r);
  return p;
}

}  // namespace splatcast::mocap
