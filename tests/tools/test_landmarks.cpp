// The landmark solver (mocap/landmarks.h) against poses whose landmarks come from our own forward
// kinematics: exact landmarks give the pose back, noise degrades it smoothly, and hidden, NaN or
// far-off landmarks never break the output, which eases to rest instead of jumping.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "splatcast/core/skeleton.h"
#include "splatcast/mocap/landmarks.h"

namespace splatcast::mocap {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// The joints 33 landmarks decide (the others follow the solver's conventions).
constexpr std::array<int, 15> kObserved = {0, 1, 2, 4, 5, 7, 8, 12, 15, 16, 17, 18, 19, 20, 21};

Mat3d random_rotation(std::mt19937& rng, double max_angle) {
  std::normal_distribution<double> n(0, 1);
  Vec3d axis(n(rng), n(rng), n(rng));
  axis.normalize();
  std::uniform_real_distribution<double> u(0, max_angle);
  return Eigen::AngleAxisd(u(rng), axis).toRotationMatrix();
}

void set_local(core::PoseParams& p, int joint, const Mat3d& r) {
  const Vec3d aa = core::axis_angle_from_matrix(r);
  const size_t base = joint == 0 ? core::kGlobalOrient : static_cast<size_t>(core::kBodyPose + 3 * (joint - 1));
  for (int a = 0; a < 3; ++a) p[base + static_cast<size_t>(a)] = static_cast<float>(aa[a]);
}
Mat3d local_of(const core::PoseParams& p, int joint) {
  const size_t base = joint == 0 ? core::kGlobalOrient : static_cast<size_t>(core::kBodyPose + 3 * (joint - 1));
  return core::rodrigues(Vec3d(p[base], p[base + 1], p[base + 2]));
}
double angle_deg(const Mat3d& a, const Mat3d& b) { return core::axis_angle_from_matrix(a.transpose() * b).norm() / kDeg; }

// A plausible pose that follows the solver's conventions: any heading, hips and shoulders with
// three degrees of freedom, knees and elbows bent as hinges (15–120°), ankles, wrists and the head
// turned; spine, collars and toes at rest (what 33 landmarks cannot tell apart).
core::PoseParams plausible_pose(std::mt19937& rng) {
  core::PoseParams p{};
  std::uniform_real_distribution<double> u(-1, 1), bend(15 * kDeg, 120 * kDeg);
  for (int a = 0; a < 3; ++a) p[static_cast<size_t>(a)] = static_cast<float>(u(rng));
  set_local(p, 0, random_rotation(rng, kPi));
  for (int j : {1, 2}) set_local(p, j, random_rotation(rng, 60 * kDeg));
  for (int j : {4, 5}) set_local(p, j, Eigen::AngleAxisd(bend(rng), Vec3d::UnitX()).toRotationMatrix());
  for (int j : {7, 8}) set_local(p, j, random_rotation(rng, 25 * kDeg));
  for (int j : {16, 17}) set_local(p, j, random_rotation(rng, 70 * kDeg));
  set_local(p, 18, Eigen::AngleAxisd(bend(rng), -Vec3d::UnitY()).toRotationMatrix());
  set_local(p, 19, Eigen::AngleAxisd(bend(rng), Vec3d::UnitY()).toRotationMatrix());
  for (int j : {20, 21}) set_local(p, j, random_rotation(rng, 40 * kDeg));
  const Mat3d head_half = random_rotation(rng, 25 * kDeg);
  set_local(p, 12, head_half);
  set_local(p, 15, head_half);
  return p;
}

LandmarkSolverOptions exact_options() {
  LandmarkSolverOptions o;
  o.filter = false;
  return o;
}

TEST(LandmarkSolver, ExactLandmarksGiveThePoseBack) {
  const auto rest = core::standard_rest_joints();
  std::mt19937 rng(7);
  std::array<double, 22> worst{};
  double worst_root = 0;
  for (int n = 0; n < 1000; ++n) {
    const core::PoseParams truth = plausible_pose(rng);
    LandmarkSolver solver(rest, exact_options());
    SolveReport report;
    const core::PoseParams got = solver.solve(landmarks_of_pose(truth, rest), 0, &report);
    ASSERT_TRUE(core::validate_pose(got));
    EXPECT_EQ(report.landmarks_used, kNumPoseLandmarks);
    for (int j = 0; j < 22; ++j) worst[static_cast<size_t>(j)] = std::max(worst[static_cast<size_t>(j)], angle_deg(local_of(truth, j), local_of(got, j)));
    for (int a = 0; a < 3; ++a) worst_root = std::max(worst_root, std::fabs(double(got[static_cast<size_t>(a)]) - truth[static_cast<size_t>(a)]));
  }
  for (int j = 0; j < 22; ++j) {
    std::printf("%-15s worst %.4f deg\n", core::joint_name(j), worst[static_cast<size_t>(j)]);
    EXPECT_LT(worst[static_cast<size_t>(j)], 2.0) << core::joint_name(j);
  }
  EXPECT_LT(worst_root, 1e-3);
}

// Median error over the observed joints of 300 poses with Gaussian noise of `sigma` metres.
double median_error(double sigma) {
  const auto rest = core::standard_rest_joints();
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, sigma);
  std::vector<double> errors;
  for (int n = 0; n < 300; ++n) {
    const core::PoseParams truth = plausible_pose(rng);
    Landmarks lm = landmarks_of_pose(truth, rest);
    for (auto& l : lm) l.position += Vec3d(noise(rng), noise(rng), noise(rng));
    LandmarkSolver solver(rest, exact_options());
    const core::PoseParams got = solver.solve(lm, 0);
    for (int j : kObserved) errors.push_back(angle_deg(local_of(truth, j), local_of(got, j)));
  }
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  return errors[errors.size() / 2];
}

TEST(LandmarkSolver, NoiseDegradesItSmoothly) {
  const double e2 = median_error(0.002), e5 = median_error(0.005), e10 = median_error(0.01), e20 = median_error(0.02);
  std::printf("median joint error: %.2f deg at 2 mm, %.2f at 5 mm, %.2f at 10 mm, %.2f at 20 mm of landmark noise\n", e2, e5, e10, e20);
  EXPECT_LT(e2, e5);
  EXPECT_LT(e5, e10);
  EXPECT_LT(e10, e20);
  EXPECT_LT(e5, 6.0);
  EXPECT_LT(e20, 20.0);
}

TEST(LandmarkSolver, HiddenNanAndFarLandmarksHoldTheirJointsAndEaseToRest) {
  const auto rest = core::standard_rest_joints();
  std::mt19937 rng(3);
  const core::PoseParams truth = plausible_pose(rng);
  const Landmarks lm = landmarks_of_pose(truth, rest);
  LandmarkSolver solver(rest, exact_options());
  (void)solver.solve(lm, 0);

  // The left wrist NaN, the right knee a million metres away, the left elbow hidden.
  Landmarks bad = lm;
  bad[kLeftWrist].position = Vec3d(std::nan(""), 0, 0);
  bad[kRightKnee].position = Vec3d(1e6, 0, 0);
  bad[kLeftElbow].visibility = 0.1;
  SolveReport report;
  const core::PoseParams held = solver.solve(bad, 1.0 / 30, &report);
  ASSERT_TRUE(core::validate_pose(held));
  EXPECT_TRUE(report.body_found);
  for (int j : {16, 18, 20, 2, 5}) {
    EXPECT_NE(std::find(report.held_joints.begin(), report.held_joints.end(), j), report.held_joints.end()) << core::joint_name(j);
    // Held: within a few degrees of where it was (easing, not jumping).
    EXPECT_LT(angle_deg(local_of(truth, j), local_of(held, j)), 3.0) << core::joint_name(j);
  }
  for (int j : {1, 4, 17, 19, 21, 15}) EXPECT_LT(angle_deg(local_of(truth, j), local_of(held, j)), 2.0) << core::joint_name(j);

  // The person is gone (nothing visible): the body eases to rest, a little every frame.
  Landmarks gone = lm;
  for (auto& l : gone) l.visibility = 0;
  core::PoseParams previous = held;
  for (int f = 0; f < 180; ++f) {
    const core::PoseParams p = solver.solve(gone, 1.0 / 30, &report);
    ASSERT_TRUE(core::validate_pose(p));
    EXPECT_FALSE(report.body_found);
    for (int j = 0; j < 22; ++j) {
      EXPECT_LT(angle_deg(local_of(previous, j), local_of(p, j)), 6.0) << "frame " << f << " " << core::joint_name(j) << " jumped";
    }
    for (int a = 0; a < 3; ++a) EXPECT_EQ(p[static_cast<size_t>(a)], previous[static_cast<size_t>(a)]) << "the root is held";
    previous = p;
  }
  for (int j = 1; j < 22; ++j) EXPECT_LT(angle_deg(Mat3d::Identity(), local_of(previous, j)), 1.0) << core::joint_name(j);

  // Garbage everywhere: still a valid pose.
  Landmarks junk;
  std::mt19937 r2(5);
  std::uniform_real_distribution<double> any(-1e9, 1e9);
  for (int f = 0; f < 50; ++f) {
    for (auto& l : junk) l = {Vec3d(any(r2), any(r2), any(r2)), any(r2)};
    if (f % 7 == 0) junk[kLeftHip].position.x() = std::numeric_limits<double>::infinity();
    EXPECT_TRUE(core::validate_pose(solver.solve(junk, f % 3 ? 1.0 / 30 : -1)));
  }
}

TEST(LandmarkSolver, AStillPersonGivesAStillAvatar) {
  const auto rest = core::standard_rest_joints();
  std::mt19937 rng(9);
  const core::PoseParams truth = plausible_pose(rng);
  const Landmarks clean = landmarks_of_pose(truth, rest);
  std::normal_distribution<double> noise(0, 0.01);
  auto jitter = [&](bool filter) {
    LandmarkSolverOptions o;
    o.filter = filter;
    LandmarkSolver solver(rest, o);
    std::mt19937 r(1);
    std::vector<double> step;
    core::PoseParams last{};
    for (int f = 0; f < 150; ++f) {
      Landmarks lm = clean;
      for (auto& l : lm) l.position += Vec3d(noise(r), noise(r), noise(r));
      const core::PoseParams p = solver.solve(lm, 1.0 / 30);
      if (f >= 30) {  // after the filter settled
        double worst = 0;
        for (int j : kObserved) worst = std::max(worst, angle_deg(local_of(last, j), local_of(p, j)));
        step.push_back(worst);
      }
      last = p;
    }
    double mean = 0;
    for (double s : step) mean += s / static_cast<double>(step.size());
    return mean;
  };
  const double raw = jitter(false), filtered = jitter(true);
  std::printf("frame-to-frame change of the worst joint, 1 cm landmark noise: %.2f deg raw, %.2f deg filtered\n", raw, filtered);
  EXPECT_LT(filtered, 0.33 * raw);
}

}  // namespace
}  // namespace splatcast::mocap
