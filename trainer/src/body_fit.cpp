// Subject skeleton from bone lengths; per-frame inverse kinematics; the fitted body's reprojection.
#include "splatcast/train/body_fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <optional>

#include "splatcast/cli/args.h"
#include "splatcast/core/image.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/mocap/landmarks.h"

namespace splatcast::train {
namespace {

using core::make_error;
using core::Mat3d;
using core::Vec3d;
namespace m = mocap;

Vec3d joint(const std::vector<float>& r, int j) {
  return Vec3d(r[static_cast<size_t>(3 * j)], r[static_cast<size_t>(3 * j + 1)], r[static_cast<size_t>(3 * j + 2)]);
}
void set_joint(std::vector<float>& r, int j, const Vec3d& p) {
  for (int a = 0; a < 3; ++a) r[static_cast<size_t>(3 * j + a)] = static_cast<float>(p[a]);
}
bool descends_from(int j, int ancestor) {
  for (; j >= 0; j = core::kSmplxParents[static_cast<size_t>(j)]) {
    if (j == ancestor) return true;
  }
  return false;
}
// Moves joint j and everything it carries by `delta`.
void move_subtree(std::vector<float>& r, int j, const Vec3d& delta) {
  for (int d = 0; d < core::kNumJoints; ++d) {
    if (descends_from(d, j)) set_joint(r, d, joint(r, d) + delta);
  }
}

// A bone measured between two landmarks on both sides of the body.
struct Measured {
  const char* name;
  int a_left, b_left, a_right, b_right;  // landmarks
  int joint_a_left, joint_b_left;        // the joints they are (for the template's length)
};
constexpr Measured kLimbs[] = {
    {"upper arm", m::kLeftShoulder, m::kLeftElbow, m::kRightShoulder, m::kRightElbow, 16, 18},
    {"forearm", m::kLeftElbow, m::kLeftWrist, m::kRightElbow, m::kRightWrist, 18, 20},
    {"thigh", m::kLeftHip, m::kLeftKnee, m::kRightHip, m::kRightKnee, 1, 4},
    {"shin", m::kLeftKnee, m::kLeftAnkle, m::kRightKnee, m::kRightAnkle, 4, 7},
};

constexpr int kBodyParams = 69;  // the root translation, the global orientation, 21 joints

// The Jacobian of `residuals` (a pose → Eigen::VectorXd) in the body parameters at `x`, where it is
// `r`: forward differences of 1e-4.
template <class Residuals>
Eigen::MatrixXd numeric_jacobian(const core::PoseParams& x, const Eigen::VectorXd& r, Residuals&& residuals) {
  constexpr double h = 1e-4;
  Eigen::MatrixXd jac(r.size(), kBodyParams);
  for (int k = 0; k < kBodyParams; ++k) {
    core::PoseParams xp = x;
    xp[static_cast<size_t>(k)] += static_cast<float>(h);
    jac.col(k) = (residuals(xp) - r) / h;
  }
  return jac;
}

// Gauss–Newton on the 69 body parameters (root translation, global orientation, 21 joints): the
// body landmarks' distances to `targets` (where given), plus prior·(x − start). Numeric Jacobian.
core::PoseParams refine_pose(const core::PoseParams& start, const m::Landmarks& targets, std::span<const float> rest, double prior, int iterations) {
  constexpr int kParams = kBodyParams;
  std::vector<int> used;
  for (int l : kBodyLandmarks) {
    if (targets[static_cast<size_t>(l)].visibility > 0) used.push_back(l);
  }
  if (used.size() < 6) return start;
  const auto residuals = [&](const core::PoseParams& p) {
    const m::Landmarks f = m::landmarks_of_pose(p, rest);
    Eigen::VectorXd r(static_cast<Eigen::Index>(3 * used.size() + kParams));
    for (size_t i = 0; i < used.size(); ++i) {
      r.segment<3>(static_cast<Eigen::Index>(3 * i)) = f[static_cast<size_t>(used[i])].position - targets[static_cast<size_t>(used[i])].position;
    }
    for (int k = 0; k < kParams; ++k) r[static_cast<Eigen::Index>(3 * used.size()) + k] = prior * (p[static_cast<size_t>(k)] - start[static_cast<size_t>(k)]);
    return r;
  };
  core::PoseParams x = start;
  Eigen::VectorXd r = residuals(x);
  for (int it = 0; it < iterations; ++it) {
    const Eigen::MatrixXd jac = numeric_jacobian(x, r, residuals);
    const Eigen::VectorXd step = (jac.transpose() * jac + 1e-6 * Eigen::MatrixXd::Identity(kParams, kParams)).ldlt().solve(-jac.transpose() * r);
    core::PoseParams next = x;
    for (int k = 0; k < kParams; ++k) next[static_cast<size_t>(k)] += static_cast<float>(step[k]);
    if (!core::validate_pose(next)) break;
    const Eigen::VectorXd rn = residuals(next);
    if (rn.squaredNorm() >= r.squaredNorm()) break;
    x = next;
    r = rn;
    if (step.norm() < 1e-5) break;
  }
  return x;
}

// One camera's 2D view of one body landmark, for the refinement in the views.
struct ViewLandmark {
  int camera, landmark;
  double x, y;   // recording pixels
  double weight; // the tracker's visibility
};

// Levenberg–Marquardt on the 69 body parameters against the tracked 2D landmarks of some views:
// the residual is each view's reprojection error in source pixels (what the fit is judged on),
// scaled by the square root of the landmark's visibility, under a Huber kernel at
// `o.views_huber_px` (iteratively reweighted) so that a view the tracker got wrong pulls like one
// at the kernel's corner, not by its square; plus prior_px·(x − start) per radian or metre.
// `cameras` are in our world. Numeric Jacobian. Fewer than 12 views: `start` as it is.
core::PoseParams refine_pose_in_views(const core::PoseParams& start, const std::vector<ViewLandmark>& views, const std::vector<core::Camera>& cameras,
                                      const std::vector<double>& scales, std::span<const float> rest, double prior_px, const BodyFitOptions& o) {
  constexpr int kParams = kBodyParams;
  if (views.size() < 12) return start;
  const auto n = static_cast<Eigen::Index>(2 * views.size());
  // The plain (unweighted by Huber) residuals of every view, pixels over the camera's scale.
  const auto reprojection = [&](const core::PoseParams& p) {
    Eigen::VectorXd r(n);
    const m::Landmarks f = m::landmarks_of_pose(p, rest);
    for (size_t i = 0; i < views.size(); ++i) {
      const auto& v = views[i];
      const Vec3d q = f[static_cast<size_t>(v.landmark)].position;
      const auto px = project(cameras[static_cast<size_t>(v.camera)], {q[0], q[1], q[2]});
      const double s = std::sqrt(v.weight) / scales[static_cast<size_t>(v.camera)];
      // Behind the camera: no pull either way (the prior and the other views decide).
      r[static_cast<Eigen::Index>(2 * i)] = px ? s * ((*px)[0] - v.x) : 0;
      r[static_cast<Eigen::Index>(2 * i + 1)] = px ? s * ((*px)[1] - v.y) : 0;
    }
    return r;
  };
  const auto cost = [&](const core::PoseParams& p, const Eigen::VectorXd& r) {
    double c = 0;
    for (Eigen::Index i = 0; i < n; i += 2) {
      const double e = std::hypot(r[i], r[i + 1]);
      c += e <= o.views_huber_px ? 0.5 * e * e : o.views_huber_px * (e - 0.5 * o.views_huber_px);
    }
    for (int k = 0; k < kParams; ++k) {
      const double d = prior_px * (p[static_cast<size_t>(k)] - start[static_cast<size_t>(k)]);
      c += 0.5 * d * d;
    }
    return c;
  };
  core::PoseParams x = start;
  Eigen::VectorXd r = reprojection(x);
  double c = cost(x, r);
  double damping = 1e-3;
  for (int it = 0; it < o.views_iterations; ++it) {
    const Eigen::MatrixXd jac = numeric_jacobian(x, r, reprojection);
    // Huber's weights at the current residuals, one per view (both of its rows).
    Eigen::VectorXd w(n);
    for (Eigen::Index i = 0; i < n; i += 2) {
      const double e = std::hypot(r[i], r[i + 1]);
      w[i] = w[i + 1] = e <= o.views_huber_px ? 1.0 : o.views_huber_px / e;
    }
    const double p2 = prior_px * prior_px;
    Eigen::MatrixXd normal = jac.transpose() * w.asDiagonal() * jac;
    Eigen::VectorXd gradient = jac.transpose() * (w.asDiagonal() * r);
    for (int k = 0; k < kParams; ++k) {
      normal(k, k) += p2 + 1e-6;
      gradient[k] += p2 * (x[static_cast<size_t>(k)] - start[static_cast<size_t>(k)]);
    }
    // Levenberg–Marquardt: a step that does not lower the cost is retried shorter.
    bool moved = false;
    double step_norm = 0;
    for (int tries = 0; tries < 6 && !moved; ++tries, damping *= 10) {
      Eigen::MatrixXd damped = normal;
      for (int k = 0; k < kParams; ++k) damped(k, k) *= 1 + damping;
      const Eigen::VectorXd step = damped.ldlt().solve(-gradient);
      core::PoseParams next = x;
      for (int k = 0; k < kParams; ++k) next[static_cast<size_t>(k)] += static_cast<float>(step[k]);
      if (!core::validate_pose(next)) continue;
      Eigen::VectorXd rp = reprojection(next);
      const double cn = cost(next, rp);
      if (cn >= c) continue;
      x = next;
      r = std::move(rp);
      c = cn;
      moved = true;
      step_norm = step.norm();
    }
    if (!moved || step_norm < 1e-5) break;
    damping = std::max(damping / 100, 1e-6);  // ×10 by the loop's step: a tenth of what worked
  }
  return x;
}

// Each frame's pose averaged over its neighbours by a Gaussian of `sigma` frames (out to 3σ, the
// weights renormalised at the take's ends): the root's translation as it is, every rotation (the
// root's and the 21 joints', axis-angle) as a unit quaternion, each neighbour's taken on the same
// side as the frame's own, the weighted sum normalised.
std::vector<core::PoseParams> smooth_poses(const std::vector<core::PoseParams>& poses, double sigma) {
  std::vector<core::PoseParams> out = poses;
  if (sigma <= 0) return out;
  const int reach = std::max(1, static_cast<int>(std::ceil(3 * sigma)));
  const auto n = static_cast<int>(poses.size());
  constexpr size_t kRotations = 22;  // the root's orientation and 21 joints
  std::vector<std::array<Eigen::Vector4d, kRotations>> quaternions(poses.size());  // (x, y, z, w)
  for (size_t k = 0; k < poses.size(); ++k) {
    for (size_t r = 0; r < kRotations; ++r) {
      const size_t first = 3 + 3 * r;
      const Vec3d w(poses[k][first], poses[k][first + 1], poses[k][first + 2]);
      quaternions[k][r] = core::Quatd(core::rodrigues(w)).coeffs();
    }
  }
  for (int k = 0; k < n; ++k) {
    Vec3d translation = Vec3d::Zero();
    std::array<Eigen::Vector4d, kRotations> rotations;
    rotations.fill(Eigen::Vector4d::Zero());
    double weights = 0;
    for (int j = std::max(0, k - reach); j <= std::min(n - 1, k + reach); ++j) {
      const double w = std::exp(-0.5 * (j - k) * (j - k) / (sigma * sigma));
      const auto& p = poses[static_cast<size_t>(j)];
      translation += w * Vec3d(p[0], p[1], p[2]);
      for (size_t r = 0; r < kRotations; ++r) {
        const Eigen::Vector4d& own = quaternions[static_cast<size_t>(k)][r];
        const Eigen::Vector4d& q = quaternions[static_cast<size_t>(j)][r];
        rotations[r] += w * (q.dot(own) < 0 ? -q : q);
      }
      weights += w;
    }
    auto& o = out[static_cast<size_t>(k)];
    for (size_t a = 0; a < 3; ++a) o[a] = static_cast<float>(translation[static_cast<Eigen::Index>(a)] / weights);
    for (size_t r = 0; r < kRotations; ++r) {
      const Vec3d v = core::axis_angle_from_matrix(core::Quatd(rotations[r].normalized()).toRotationMatrix());
      for (size_t a = 0; a < 3; ++a) o[3 + 3 * r + a] = static_cast<float>(v[static_cast<Eigen::Index>(a)]);
    }
  }
  return out;
}

}  // namespace

Mat3d z_up_to_y_up() {
  Mat3d r;
  r << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return r;
}

double leg_length(std::span<const float> r) {
  const auto at = [&](size_t j) { return Vec3d(r[3 * j], r[3 * j + 1], r[3 * j + 2]); };
  return (at(1) - at(4)).norm() + (at(4) - at(7)).norm();
}

void stand_on_floor(std::span<float> r, double scale) {
  const std::vector<float> standard = core::standard_rest_joints();
  const auto foot = [](std::span<const float> joints) { return std::min(joints[3 * 10 + 1], joints[3 * 11 + 1]); };
  const double lift = foot(standard) * scale - foot(r);
  for (size_t j = 0; j < r.size() / 3; ++j) r[3 * j + 1] = static_cast<float>(r[3 * j + 1] + lift);
}

core::Camera camera_in_our_world(const core::Camera& camera, const Mat3d& to_ours) {
  Mat3d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = camera.rotation[static_cast<size_t>(3 * i + j)];
  }
  const Mat3d turned = r * to_ours.transpose();
  core::Camera out = camera;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.rotation[static_cast<size_t>(3 * i + j)] = turned(i, j);
  }
  return out;
}

core::Result<SubjectSkeleton> fit_skeleton(const Triangulation& t, const Mat3d& to_ours) {
  const auto point = [&](const TriangulatedFrame& f, int l) -> std::optional<Vec3d> {
    const auto& p = f.points[static_cast<size_t>(l)];
    if (!p) return std::nullopt;
    return Vec3d(to_ours * Vec3d((*p)[0], (*p)[1], (*p)[2]));
  };
  const auto lengths = [&](int a, int b, std::vector<double>& out) {
    for (const auto& f : t.frames) {
      const auto pa = point(f, a), pb = point(f, b);
      if (pa && pb) out.push_back((*pa - *pb).norm());
    }
  };
  const auto mid = [&](const TriangulatedFrame& f, int a, int b) -> std::optional<Vec3d> {
    const auto pa = point(f, a), pb = point(f, b);
    if (!pa || !pb) return std::nullopt;
    return Vec3d(0.5 * (*pa + *pb));
  };
  SubjectSkeleton s;
  std::vector<float> r = core::standard_rest_joints();
  const auto stat = [&](const char* name, std::vector<double> v, double template_m) -> core::Result<BoneLength> {
    if (v.size() < 3) return make_error("the {} was triangulated in {} frames: too few to measure (is the person in view of two cameras?)", name, v.size());
    BoneLength b{name, cli::percentile(v, 0.5), 0, v.size(), template_m};
    b.spread = (cli::percentile(v, 0.9) - cli::percentile(v, 0.1)) / 2 / b.median_m;
    return b;
  };
  // Measurements.
  std::vector<BoneLength> limbs;
  for (const auto& l : kLimbs) {
    std::vector<double> v;
    lengths(l.a_left, l.b_left, v);
    lengths(l.a_right, l.b_right, v);
    auto b = stat(l.name, v, (joint(r, l.joint_a_left) - joint(r, l.joint_b_left)).norm());
    if (!b) return b.error();
    limbs.push_back(*b);
  }
  std::vector<double> torso, shoulders, hips;
  for (const auto& f : t.frames) {
    const auto sh = mid(f, m::kLeftShoulder, m::kRightShoulder), hp = mid(f, m::kLeftHip, m::kRightHip);
    if (sh && hp) torso.push_back((*sh - *hp).norm());
  }
  lengths(m::kLeftShoulder, m::kRightShoulder, shoulders);
  lengths(m::kLeftHip, m::kRightHip, hips);
  const Vec3d mid_shoulder0 = 0.5 * (joint(r, 16) + joint(r, 17)), mid_hip0 = 0.5 * (joint(r, 1) + joint(r, 2));
  auto torso_b = stat("torso (hips to shoulders)", torso, (mid_shoulder0 - mid_hip0).norm());
  auto shoulder_b = stat("shoulder width", shoulders, (joint(r, 16) - joint(r, 17)).norm());
  auto hip_b = stat("hip width", hips, (joint(r, 1) - joint(r, 2)).norm());
  if (!torso_b) return torso_b.error();
  if (!shoulder_b) return shoulder_b.error();
  if (!hip_b) return hip_b.error();

  // 1. Everything in proportion to the legs (the tallest measured chain), about the floor below the pelvis.
  const double leg0 = limbs[2].template_m + limbs[3].template_m, leg = limbs[2].median_m + limbs[3].median_m;
  s.scale = leg / leg0;
  const Vec3d floor0(joint(r, 0)[0], 0, joint(r, 0)[2]);
  for (int j = 0; j < core::kNumJoints; ++j) set_joint(r, j, floor0 + s.scale * (joint(r, j) - floor0));
  // 2. The torso: the spine's joints stretched about the mid-hip point; what they carry moves with them.
  {
    const Vec3d h = 0.5 * (joint(r, 1) + joint(r, 2));
    const double f = torso_b->median_m / (0.5 * (joint(r, 16) + joint(r, 17)) - h).norm();
    std::vector<Vec3d> delta(core::kNumJoints, Vec3d::Zero());
    for (int j = 1; j < core::kNumJoints; ++j) {  // parents come before children
      const int p = core::kSmplxParents[static_cast<size_t>(j)];
      const bool spine = j == 3 || j == 6 || j == 9 || j == 12 || j == 15;
      if (spine) delta[static_cast<size_t>(j)] = (h + f * (joint(r, j) - h)) - joint(r, j);
      else if (descends_from(j, 3)) delta[static_cast<size_t>(j)] = delta[static_cast<size_t>(p)];
    }
    for (int j = 0; j < core::kNumJoints; ++j) set_joint(r, j, joint(r, j) + delta[static_cast<size_t>(j)]);
  }
  // 3. Shoulder and hip widths: each side's subtree slides along the line between them.
  const auto widen = [&](int left, int right, double target) {
    const Vec3d across = joint(r, left) - joint(r, right);
    const Vec3d step = 0.5 * (target - across.norm()) * across.normalized();
    move_subtree(r, left, step);
    move_subtree(r, right, -step);
  };
  widen(16, 17, shoulder_b->median_m);
  widen(1, 2, hip_b->median_m);
  // 4. The eight limb bones, upper before lower: the child and all it carries slide along the bone.
  const std::pair<int, int> bones[][2] = {{{16, 18}, {17, 19}}, {{18, 20}, {19, 21}}, {{1, 4}, {2, 5}}, {{4, 7}, {5, 8}}};
  for (size_t b = 0; b < 4; ++b) {
    for (const auto& [a, c] : bones[b]) {
      const Vec3d dir = (joint(r, c) - joint(r, a)).normalized();
      move_subtree(r, c, joint(r, a) + limbs[b].median_m * dir - joint(r, c));
    }
  }
  stand_on_floor(r, s.scale);  // the feet back on the floor
  s.joint_rest = std::move(r);
  s.bones = limbs;
  s.bones.push_back(*torso_b);
  s.bones.push_back(*shoulder_b);
  s.bones.push_back(*hip_b);
  return s;
}

BodyFit fit_poses(const Recording& rec, const std::vector<CameraTrack>& tracks, const Triangulation& t, const SubjectSkeleton& skeleton,
                  const Mat3d& to_ours, double fps, const BodyFitOptions& options) {
  BodyFit out;
  m::LandmarkSolverOptions so;
  so.filter = options.smooth;
  so.filter_min_cutoff_hz = options.smooth_min_cutoff_hz;
  so.filter_beta = options.smooth_beta;
  so.joint_limits = options.joint_limits;
  m::LandmarkSolver solver(skeleton.joint_rest, so);
  const double dt = fps > 0 ? 1.0 / fps : 1.0 / 30;
  const Mat3d to_world = to_ours.transpose();
  out.cameras.resize(rec.cameras.size());
  for (size_t c = 0; c < rec.cameras.size(); ++c) out.cameras[c].camera = rec.cameras[c].id;
  std::vector<double> distances;
  std::vector<core::Camera> cameras_ours;
  std::vector<double> scales;
  for (const auto& c : rec.cameras) {
    cameras_ours.push_back(camera_in_our_world(c.camera, to_ours));
    scales.push_back(c.scale);
  }
  // The triangulated points of frame k, in our world.
  const auto points = [&](size_t k) {
    m::Landmarks in{};
    for (int l = 0; l < kTrackedLandmarks; ++l) {
      const auto& p = t.frames[k].points[static_cast<size_t>(l)];
      if (p) in[static_cast<size_t>(l)] = {to_ours * Vec3d((*p)[0], (*p)[1], (*p)[2]), 1.0};
    }
    return in;
  };
  // The 2D landmarks frame k's pose is refined on.
  const auto views_of = [&](size_t k) {
    std::vector<ViewLandmark> views;
    for (size_t c = 0; c < rec.cameras.size(); ++c) {
      const auto& f = tracks[c].frames[k];
      if (!f) continue;
      for (int l : kBodyLandmarks) {
        const auto& v = (*f)[static_cast<size_t>(l)];
        const bool kept = (t.frames[k].views[static_cast<size_t>(l)] >> c) & 1u;
        if (v.visibility >= options.views_min_visibility && (kept || !options.views_kept_only)) views.push_back({static_cast<int>(c), l, v.x, v.y, v.visibility});
      }
    }
    return views;
  };
  for (size_t k = 0; k < t.frames.size(); ++k) {
    const m::Landmarks in = points(k);
    m::SolveReport report;
    core::PoseParams pose = solver.solve(in, k == 0 ? 0 : dt, &report);
    if (options.refine) pose = refine_pose(pose, in, skeleton.joint_rest, options.refine_prior, options.refine_iterations);
    if (options.refine_views) pose = refine_pose_in_views(pose, views_of(k), cameras_ours, scales, skeleton.joint_rest, options.views_prior_px, options);
    if (!report.body_found) ++out.frames_without_body;
    out.poses.push_back(pose);
  }
  // Over time: the per-frame poses smoothed over their neighbours (a Gaussian of
  // `temporal_sigma_frames`, zero phase: the whole take is known) — the tracker's frame-to-frame
  // noise out of the motion — and, with `temporal_prior_px`, each refined again in its views
  // pulled towards the smoothed pose, so what the views insist on comes back.
  if (options.temporal_sigma_frames > 0 && out.poses.size() >= 3) {
    out.poses = smooth_poses(out.poses, options.temporal_sigma_frames);
    if (options.refine_views && options.temporal_prior_px > 0) {
      for (size_t k = 0; k < out.poses.size(); ++k) {
        out.poses[k] = refine_pose_in_views(out.poses[k], views_of(k), cameras_ours, scales, skeleton.joint_rest, options.temporal_prior_px, options);
      }
    }
  }
  // The fitted body's landmarks against the triangulated points and every camera's 2D ones.
  std::vector<m::Landmarks> bodies;
  for (const auto& p : out.poses) bodies.push_back(m::landmarks_of_pose(p, skeleton.joint_rest));
  for (size_t k = 0; k < out.poses.size(); ++k) {
    const m::Landmarks in = points(k);
    const m::Landmarks& fitted = bodies[k];
    for (int l : kBodyLandmarks) {
      const Vec3d q = fitted[static_cast<size_t>(l)].position;
      if (in[static_cast<size_t>(l)].visibility > 0) distances.push_back((q - in[static_cast<size_t>(l)].position).norm());
      const Vec3d w = to_world * q;
      for (size_t c = 0; c < rec.cameras.size(); ++c) {
        const auto& f = tracks[c].frames[k];
        if (!f || (*f)[static_cast<size_t>(l)].visibility < 0.5f) continue;
        const auto px = project(rec.cameras[c].camera, {w[0], w[1], w[2]});
        if (!px) continue;
        const double e = std::hypot((*px)[0] - (*f)[static_cast<size_t>(l)].x, (*px)[1] - (*f)[static_cast<size_t>(l)].y) / rec.cameras[c].scale;
        out.cameras[c].errors.push_back(e);
        if ((t.frames[k].views[static_cast<size_t>(l)] >> c) & 1u) out.cameras[c].kept_errors.push_back(e);
      }
    }
  }
  for (auto& c : out.cameras) {
    std::vector<double> e = c.errors;  // percentile reorders; the errors stay in landmark order
    c.median = cli::percentile(e, 0.5);
    c.p90 = cli::percentile(e, 0.9);
    std::vector<double> kept = c.kept_errors;
    c.median_kept = cli::percentile(kept, 0.5);
  }
  out.median_distance_m = cli::percentile(distances, 0.5);
  // Jitter: the fitted landmarks' second difference over frames (a steady motion has little).
  std::vector<double> jerk;
  for (size_t k = 1; k + 1 < bodies.size(); ++k) {
    for (int l : kBodyLandmarks) {
      const auto at = [&](size_t f) { return bodies[f][static_cast<size_t>(l)].position; };
      jerk.push_back((at(k + 1) - 2 * at(k) + at(k - 1)).norm());
    }
  }
  out.median_jitter_m = jerk.empty() ? 0 : cli::percentile(jerk, 0.5);
  return out;
}

core::Status draw_fit(const Recording& rec, const std::vector<CameraTrack>& tracks, const BodyFit& fit, const SubjectSkeleton& skeleton,
                      const Mat3d& to_ours, int frame, int height, const std::filesystem::path& out_png) {
  if (frame < 0 || static_cast<size_t>(frame) >= fit.poses.size()) return make_error("draw: frame {} is not in the fit", frame);
  if (height < 16 || height > 4096) return make_error("draw: height {} outside 16..4096", height);
  // The skeleton's bones between its landmarks (MediaPipe's body lines).
  static const std::pair<int, int> kBones[] = {{11, 12}, {11, 13}, {13, 15}, {12, 14}, {14, 16}, {11, 23}, {12, 24}, {23, 24}, {23, 25}, {25, 27},
                                               {24, 26}, {26, 28}, {27, 29}, {29, 31}, {27, 31}, {28, 30}, {30, 32}, {28, 32}};
  const m::Landmarks body = m::landmarks_of_pose(fit.poses[static_cast<size_t>(frame)], skeleton.joint_rest);
  const Mat3d to_file = to_ours.transpose();
  std::vector<core::ImageRGB8> panels;
  int width = 0;
  for (size_t c = 0; c < rec.cameras.size(); ++c) {
    const auto& rc = rec.cameras[c];
    auto img = core::read_png(rec.image_path(rc.id, frame));
    if (!img) return img.error();
    const double s = static_cast<double>(height) / img->height;
    const core::Camera small = scaled_camera(rc.camera, s);
    core::ImageRGB8 p = Undistorter(rc.camera, LensDistortion{}, small).apply(*img);
    const auto plot = [&](double x, double y, int radius, uint8_t r, uint8_t g, uint8_t b) {
      for (int dy = -radius; dy <= radius; ++dy) {
        for (int dx = -radius; dx <= radius; ++dx) {
          const int u = static_cast<int>(std::floor(x)) + dx, v = static_cast<int>(std::floor(y)) + dy;
          if (u < 0 || v < 0 || u >= p.width || v >= p.height || dx * dx + dy * dy > radius * radius + 1) continue;
          uint8_t* px = &p.pixels[(static_cast<size_t>(v) * p.width + u) * 3];
          px[0] = r, px[1] = g, px[2] = b;
        }
      }
    };
    const auto at = [&](int l) -> std::optional<std::array<double, 2>> {
      const Vec3d w = to_file * body[static_cast<size_t>(l)].position;
      auto q = project(small, {w[0], w[1], w[2]});
      return q;
    };
    for (const auto& [a, b] : kBones) {
      const auto pa = at(a), pb = at(b);
      if (!pa || !pb) continue;
      const double len = std::hypot((*pb)[0] - (*pa)[0], (*pb)[1] - (*pa)[1]);
      for (int i = 0, n = static_cast<int>(len) + 1; i <= n; ++i) {
        const double t = static_cast<double>(i) / n;
        plot((*pa)[0] + t * ((*pb)[0] - (*pa)[0]), (*pa)[1] + t * ((*pb)[1] - (*pa)[1]), 1, 230, 30, 30);
      }
    }
    if (const auto& f = tracks[c].frames[static_cast<size_t>(frame)]) {
      for (int l : kBodyLandmarks) {
        const auto& lm = (*f)[static_cast<size_t>(l)];
        if (lm.visibility >= 0.5f) plot(lm.x * s, lm.y * s, 2, 40, 220, 60);
      }
    }
    width += p.width;
    panels.push_back(std::move(p));
  }
  core::ImageRGB8 out{width, height, std::vector<uint8_t>(static_cast<size_t>(width) * height * 3, 255)};
  int x0 = 0;
  for (const auto& p : panels) {
    for (int v = 0; v < std::min(p.height, height); ++v) {
      std::copy_n(&p.pixels[static_cast<size_t>(v) * p.width * 3], static_cast<size_t>(p.width) * 3, &out.pixels[(static_cast<size_t>(v) * width + x0) * 3]);
    }
    x0 += p.width;
  }
  return core::write_png(out_png, out);
}

namespace {

// One frame's visual hull: the voxels (centres at lo + (i + ½)·step) that at least two views, and
// every view seeing them but `misses`, have inside their masks, grown by one voxel. Views that do
// not see a voxel (behind, outside the picture) do not vote.
struct Hull {
  Vec3d lo, hi;
  double step = 0;
  int nx = 0, ny = 0, nz = 0;
  std::vector<uint8_t> occupied;
  bool at(const Vec3d& p) const {
    const int i = static_cast<int>((p[0] - lo[0]) / step), j = static_cast<int>((p[1] - lo[1]) / step), k = static_cast<int>((p[2] - lo[2]) / step);
    if (i < 0 || j < 0 || k < 0 || i >= nx || j >= ny || k >= nz) return false;
    return occupied[(static_cast<size_t>(i) * static_cast<size_t>(ny) + static_cast<size_t>(j)) * static_cast<size_t>(nz) + static_cast<size_t>(k)] != 0;
  }
};

Hull carve_hull(const std::vector<const core::Camera*>& cams, const std::vector<core::ImageRGB8>& masks, const Vec3d& lo, const Vec3d& hi, double step,
                int misses) {
  Hull h;
  h.lo = lo;
  h.hi = hi;
  h.step = step;
  h.nx = std::max(1, static_cast<int>(std::ceil((hi[0] - lo[0]) / step)));
  h.ny = std::max(1, static_cast<int>(std::ceil((hi[1] - lo[1]) / step)));
  h.nz = std::max(1, static_cast<int>(std::ceil((hi[2] - lo[2]) / step)));
  const auto index = [&](int i, int j, int k) { return (static_cast<size_t>(i) * static_cast<size_t>(h.ny) + static_cast<size_t>(j)) * static_cast<size_t>(h.nz) + static_cast<size_t>(k); };
  std::vector<uint8_t> kept(static_cast<size_t>(h.nx) * static_cast<size_t>(h.ny) * static_cast<size_t>(h.nz), 0);
  for (int i = 0; i < h.nx; ++i) {
    for (int j = 0; j < h.ny; ++j) {
      for (int k = 0; k < h.nz; ++k) {
        const std::array<double, 3> p = {lo[0] + (i + 0.5) * step, lo[1] + (j + 0.5) * step, lo[2] + (k + 0.5) * step};
        int seen = 0, inside = 0;
        for (size_t c = 0; c < cams.size(); ++c) {
          const auto q = project(*cams[c], p);
          if (!q || (*q)[0] < 0 || (*q)[1] < 0 || (*q)[0] >= cams[c]->width || (*q)[1] >= cams[c]->height) continue;
          ++seen;
          const size_t px = static_cast<size_t>((*q)[1]) * static_cast<size_t>(cams[c]->width) + static_cast<size_t>((*q)[0]);
          inside += masks[c].pixels[3 * px] > 127;
        }
        kept[index(i, j, k)] = inside >= 2 && seen - inside <= misses;
      }
    }
  }
  // Grown by one voxel (each axis in turn): a ray grazing the hull between voxel centres still hits.
  h.occupied = kept;
  for (int axis = 0; axis < 3; ++axis) {
    const std::vector<uint8_t> src = h.occupied;
    for (int i = 0; i < h.nx; ++i) {
      for (int j = 0; j < h.ny; ++j) {
        for (int k = 0; k < h.nz; ++k) {
          if (src[index(i, j, k)]) continue;
          const int d[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
          for (int sign : {-1, 1}) {
            const int a = i + sign * d[axis][0], b = j + sign * d[axis][1], c = k + sign * d[axis][2];
            if (a >= 0 && b >= 0 && c >= 0 && a < h.nx && b < h.ny && c < h.nz && src[index(a, b, c)]) h.occupied[index(i, j, k)] = 1;
          }
        }
      }
    }
  }
  return h;
}

// Where a camera is in the world: −Rᵀt.
Vec3d camera_centre(const core::Camera& cam) {
  const auto& r = cam.rotation;
  const auto& t = cam.translation;
  return Vec3d(-(r[0] * t[0] + r[3] * t[1] + r[6] * t[2]), -(r[1] * t[0] + r[4] * t[1] + r[7] * t[2]), -(r[2] * t[0] + r[5] * t[1] + r[8] * t[2]));
}

// Whether the ray through pixel (u, v) of `cam` (at `centre`) meets the hull: marched through the
// hull's box at half a voxel.
bool ray_meets(const core::Camera& cam, const Vec3d& centre, int u, int v, const Hull& h) {
  const auto& r = cam.rotation;
  const double x = (u + 0.5 - cam.cx) / cam.fx, y = (v + 0.5 - cam.cy) / cam.fy;
  const Vec3d dir = Vec3d(r[0] * x + r[3] * y + r[6], r[1] * x + r[4] * y + r[7], r[2] * x + r[5] * y + r[8]).normalized();
  double t0 = 0, t1 = 1e9;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(dir[a]) < 1e-12) {
      if (centre[a] < h.lo[a] || centre[a] > h.hi[a]) return false;
      continue;
    }
    double ta = (h.lo[a] - centre[a]) / dir[a], tb = (h.hi[a] - centre[a]) / dir[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  for (double s = t0; s <= t1; s += 0.5 * h.step) {
    if (h.at(centre + s * dir)) return true;
  }
  return false;
}

}  // namespace

core::Result<FittedCapture> write_fitted_capture(const Recording& rec, const BodyFit& fit, const SubjectSkeleton& skeleton, const Mat3d& to_ours,
                                                 const FittedCaptureOptions& o) {
  namespace fs = std::filesystem;
  if (o.output.empty()) return make_error("capture: no output folder");
  if (!(o.scale > 0.01 && o.scale <= 1)) return make_error("capture: scale {} is outside (0.01, 1]", o.scale);
  if (fit.poses.size() != rec.frames.size()) return make_error("capture: {} poses for {} frames", fit.poses.size(), rec.frames.size());
  if (o.held_out_frames < 0 || o.held_out_frames >= static_cast<int>(rec.frames.size())) {
    return make_error("capture: {} held-out frames of {} leave none to train on", o.held_out_frames, rec.frames.size());
  }
  if (o.hull && !(o.hull_voxel_m >= 0.005 && o.hull_voxel_m <= 0.5 && o.hull_margin_m >= 0 && o.hull_margin_m <= 2 && o.hull_misses >= 0)) {
    return make_error("capture: the hull's voxel must be 5 mm to 0.5 m, its margin 0 to 2 m, its misses at least 0");
  }
  std::error_code ec;
  if (fs::exists(o.output, ec) && !o.overwrite) return make_error("{}: already exists (choose another folder, or overwrite it)", o.output.string());
  FittedCapture out;
  Capture& c = out.capture;
  c.name = rec.name;
  c.source = rec.source;
  c.joint_rest = skeleton.joint_rest;
  for (const auto& id : o.held_out_cameras) {
    if (std::none_of(rec.cameras.begin(), rec.cameras.end(), [&](const RecordingCamera& rc) { return rc.id == id; })) {
      return make_error("capture: held-out camera '{}' is not in the recording", id);
    }
    c.held_out_cameras.insert(id);
  }
  if (c.held_out_cameras.size() >= rec.cameras.size()) return make_error("capture: every camera is held out: nothing to train on");
  const fs::path tmp = temporary_folder_for(o.output, "writing");
  TemporaryFolder guard{tmp};
  c.dir = tmp;
  for (const auto& rc : rec.cameras) c.cameras.push_back({rc.id, camera_in_our_world(scaled_camera(rc.camera, o.scale), to_ours)});
  const Mat3d to_file = to_ours.transpose();
  for (size_t k = 0; k < rec.frames.size(); ++k) {
    CaptureFrame f;
    f.index = static_cast<uint32_t>(rec.frames[k]);
    f.pose = fit.poses[k];
    c.frames.push_back(f);
    if (static_cast<int>(k) >= static_cast<int>(rec.frames.size()) - o.held_out_frames) c.held_out_frames.insert(f.index);
  }
  std::vector<Undistorter> resize;
  std::vector<const core::Camera*> cams;
  for (size_t ci = 0; ci < rec.cameras.size(); ++ci) {
    resize.emplace_back(rec.cameras[ci].camera, LensDistortion{}, c.cameras[ci].camera);
    cams.push_back(&rec.cameras[ci].camera);
    fs::create_directories(tmp / "images" / rec.cameras[ci].id, ec);
    fs::create_directories(tmp / "masks" / rec.cameras[ci].id, ec);
  }
  std::vector<double> in_box(rec.cameras.size(), 0), cut(rec.cameras.size(), 0);
  for (size_t k = 0; k < rec.frames.size(); ++k) {
    const int frame = rec.frames[k];
    const m::Landmarks body = m::landmarks_of_pose(fit.poses[k], skeleton.joint_rest);
    std::vector<core::ImageRGB8> images, masks;
    for (const auto& rc : rec.cameras) {
      auto img = core::read_png(rec.image_path(rc.id, frame));
      if (!img) return make_error("camera '{}', frame {}: {}", rc.id, frame, img.message());
      auto mask = core::read_png(rec.person_path(rc.id, frame));
      if (!mask) return make_error("camera '{}', frame {}: {} (run scripts/track-recording.mjs on the recording)", rc.id, frame, mask.message());
      if (mask->width != img->width || mask->height != img->height || img->width != rc.camera.width || img->height != rc.camera.height) {
        return make_error("camera '{}', frame {}: the image, its person mask and the camera differ in size", rc.id, frame);
      }
      // The fitted body's box in this view, grown by the margin: nobody else's pixels.
      double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
      for (const auto& l : body) {
        const Vec3d w = to_file * l.position;
        const auto q = project(rc.camera, {w[0], w[1], w[2]});
        if (!q) continue;
        x0 = std::min(x0, (*q)[0]), x1 = std::max(x1, (*q)[0]);
        y0 = std::min(y0, (*q)[1]), y1 = std::max(y1, (*q)[1]);
      }
      const double grow = o.mask_margin * std::max(x1 - x0, y1 - y0) + 4;
      x0 -= grow, x1 += grow, y0 -= grow, y1 += grow;
      for (int v = 0; v < mask->height; ++v) {
        for (int u = 0; u < mask->width; ++u) {
          if (u + 0.5 >= x0 && u + 0.5 <= x1 && v + 0.5 >= y0 && v + 0.5 <= y1) continue;
          const size_t p = (static_cast<size_t>(v) * static_cast<size_t>(mask->width) + static_cast<size_t>(u)) * 3;
          mask->pixels[p] = mask->pixels[p + 1] = mask->pixels[p + 2] = 0;
        }
      }
      images.push_back(std::move(*img));
      masks.push_back(std::move(*mask));
    }
    std::optional<Hull> hull;
    if (o.hull && rec.cameras.size() >= 2) {
      Vec3d lo = Vec3d::Constant(1e9), hi = Vec3d::Constant(-1e9);
      for (const auto& l : body) {
        const Vec3d w = to_file * l.position;
        lo = lo.cwiseMin(w);
        hi = hi.cwiseMax(w);
      }
      lo -= Vec3d::Constant(o.hull_margin_m);
      hi += Vec3d::Constant(o.hull_margin_m);
      hull = carve_hull(cams, masks, lo, hi, o.hull_voxel_m, o.hull_misses);
    }
    for (size_t ci = 0; ci < rec.cameras.size(); ++ci) {
      const auto& rc = rec.cameras[ci];
      const Vec3d centre = camera_centre(rc.camera);
      core::ImageRGB8 composite = images[ci], cleaned = masks[ci];
      for (size_t px = 0; px < cleaned.pixels.size() / 3; ++px) {
        const size_t p = 3 * px;
        uint8_t a = masks[ci].pixels[p];
        if (a > 127) in_box[ci] += 1;
        if (a > 0 && hull && !ray_meets(rc.camera, centre, static_cast<int>(px % static_cast<size_t>(cleaned.width)), static_cast<int>(px / static_cast<size_t>(cleaned.width)), *hull)) {
          if (a > 127) cut[ci] += 1;
          a = 0;
        }
        for (size_t ch = 0; ch < 3; ++ch) {
          composite.pixels[p + ch] = static_cast<uint8_t>((a * images[ci].pixels[p + ch] + (255 - a) * 255 + 127) / 255);
          cleaned.pixels[p + ch] = a;
        }
      }
      if (auto st = core::write_png(c.image_path(rc.id, static_cast<uint32_t>(frame)), resize[ci].apply(composite)); !st) return make_error("camera '{}': {}", rc.id, st.message());
      if (auto st = core::write_png(c.mask_path(rc.id, static_cast<uint32_t>(frame)), resize[ci].apply(cleaned)); !st) return make_error("camera '{}': {}", rc.id, st.message());
    }
  }
  for (size_t ci = 0; ci < rec.cameras.size(); ++ci) out.hull_removed.push_back(in_box[ci] > 0 ? cut[ci] / in_box[ci] : 0.0);
  if (auto st = write_capture_json(c); !st) return st.error();
  if (auto st = move_folder_into_place(tmp, o.output, o.overwrite); !st) return st.error();
  guard.release();
  c.dir = o.output;
  return out;
}

}  // namespace splatcast::train
