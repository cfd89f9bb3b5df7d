// Body landmarks → the 79 pose parameters (DESIGN §3): the step between a tracker that sees a
// person (MediaPipe Pose's 33 landmarks, in the browser or run offline over a recording) and the
// skeleton every client poses. One implementation, in C++: the camera-presence page and the
// capture importer both build on it (docs/decisions.md, "Landmarks to a pose").
//
// What 33 landmarks can and cannot say. They fix the torso (hips and shoulders), each limb's bone
// directions, the knee and elbow bends — and through the bend, each upper limb's twist —, the hand
// (wrist, index, pinky), the foot (ankle, heel, toe) and the head (nose, ears). They do not see
// the spine's three joints apart, the neck apart from the head, the collars, the toes or the
// fingers. The solver's conventions for those: the torso's turn from the hips to the shoulders is
// shared equally by spine1..3, the head's turn from the chest is shared equally by neck and head,
// collars and toes stay at rest; knees and elbows are hinges (their flexion alone), the forearm's
// twist goes to the wrist. A pose that follows those conventions comes back exactly from its own
// landmarks (test_landmarks: 1,000 random poses within 2° per joint).
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "splatcast/core/eigen.h"
#include "splatcast/core/pose.h"

namespace splatcast::mocap {

using core::Mat3d;
using core::Vec3d;

/// MediaPipe Pose's landmark indices (the person's own left and right).
enum PoseLandmark : int {
  kNose = 0,
  kLeftEyeInner, kLeftEye, kLeftEyeOuter, kRightEyeInner, kRightEye, kRightEyeOuter,
  kLeftEar, kRightEar, kMouthLeft, kMouthRight,
  kLeftShoulder, kRightShoulder, kLeftElbow, kRightElbow, kLeftWrist, kRightWrist,
  kLeftPinky, kRightPinky, kLeftIndex, kRightIndex, kLeftThumb, kRightThumb,
  kLeftHip, kRightHip, kLeftKnee, kRightKnee, kLeftAnkle, kRightAnkle,
  kLeftHeel, kRightHeel, kLeftFootIndex, kRightFootIndex,
  kNumPoseLandmarks
};

/// One landmark in our world frame: metres, +Y up, a person facing the camera faces +Z.
/// `visibility` in [0, 1] (the tracker's confidence that the point is visible and in frame).
struct Landmark {
  Vec3d position = Vec3d::Zero();
  double visibility = 0;
};
using Landmarks = std::array<Landmark, kNumPoseLandmarks>;

/// Where the 33 landmarks of a body posed by `pose` lie on the skeleton `joint_rest` ([55, 3]):
/// joints where a joint is (shoulders, elbows, wrists, hips, knees, ankles), the others at fixed
/// points of the head, hands and feet. Every visibility is 1. For tests and fixtures, and the
/// landmark model the solver inverts.
Landmarks landmarks_of_pose(const core::PoseParams& pose, std::span<const float> joint_rest);

/// A One Euro filter on one value (Casiez et al. 2012): a cutoff frequency that rises with the
/// speed, so a still value is smoothed hard and a moving one follows with little lag.
class OneEuroFilter {
 public:
  OneEuroFilter(double min_cutoff_hz, double beta, double derivative_cutoff_hz)
      : min_cutoff_(min_cutoff_hz), beta_(beta), d_cutoff_(derivative_cutoff_hz) {}
  double filter(double value, double dt_seconds);
  void reset() { have_ = false; }

 private:
  double min_cutoff_, beta_, d_cutoff_;
  bool have_ = false;
  double value_ = 0, derivative_ = 0;
};

struct LandmarkSolverOptions {
  double min_visibility = 0.5;  // a landmark below this, or not finite, is not used
  // A joint whose landmarks are hidden holds its last rotation and eases to rest with this time
  // constant; a body with no hips (the person is gone) eases whole, the root held where it was.
  double rest_time_constant_s = 1.0;
  bool filter = true;           // One Euro on every landmark coordinate, before solving
  double filter_min_cutoff_hz = 1.0;  // a still person: landmark jitter above ~1 Hz removed
  double filter_beta = 8.0;           // per m/s: the cutoff rises fast with the speed of a limb
  double filter_derivative_cutoff_hz = 1.0;
  bool translate = true;        // root translation from the hips; false: held on the spot
  bool joint_limits = true;     // clamp hinge flexion and each joint's total rotation
  double max_landmark_distance_m = 5.0;  // farther from the hips: out of range, not used
};

/// What the last solve made of its input (for the page's overlay and the importer's report).
struct SolveReport {
  int landmarks_used = 0;         // of 33
  bool body_found = false;        // both hips usable
  std::vector<int> held_joints;   // joints holding (easing to rest) for want of landmarks
  double confidence = 0;          // mean visibility of the landmarks used, 0 when none
};

class LandmarkSolver {
 public:
  /// `joint_rest`: the avatar's rest skeleton ([55, 3], metres), the bones the pose is solved for.
  explicit LandmarkSolver(std::span<const float> joint_rest, LandmarkSolverOptions options = {});

  /// One frame, `dt` seconds after the previous one (0 for the first). Never fails: what cannot
  /// be seen holds and eases to rest, and the result always passes core::validate_pose.
  core::PoseParams solve(const Landmarks& landmarks, double dt_seconds, SolveReport* report = nullptr);

  /// Forget the past (filters, held joints): the next frame is a first frame.
  void reset();

 private:
  std::vector<Vec3d> rest_;  // the 55 rest joints
  Landmarks rest_landmarks_;
  LandmarkSolverOptions options_;
  std::array<Mat3d, 22> local_{};     // the last local rotations
  Vec3d translation_ = Vec3d::Zero();
  std::vector<OneEuroFilter> filters_;  // 3 per landmark
};

}  // namespace splatcast::mocap
