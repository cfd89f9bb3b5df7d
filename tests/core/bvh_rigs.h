// BVH rigs unlike ours, built from a known SMPL-X motion: other joint names and prefixes, a
// ground-trajectory node above the pelvis, rest poses that are not a T-pose (an A-pose, arms down
// with bent elbows, a tilted pelvis), Z-up worlds, centimetres. Each rig's motion is exactly the
// known one, so a correct retarget gives back the original pose (the C++ and the browser tests).
#pragma once

#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "splatcast/core/motion.h"

namespace splatcast::test {

enum class RigNaming { kMixamo, kUnity, kUnreal, kBlender };
enum class RigTrajectory { kNone, kWithHeading, kPositionOnly };
enum class RigRest { kTPose, kAPose, kArmsDownBent };

struct RigVariant {
  std::string label;
  RigNaming naming = RigNaming::kMixamo;
  std::string prefix;                  // "mixamorig:", "joint_", or none
  bool z_up = false;
  double units_per_metre = 1.0;        // 100: centimetres
  RigTrajectory trajectory = RigTrajectory::kNone;
  RigRest rest = RigRest::kTPose;
  double pelvis_tilt_degrees = 0;      // the rest pelvis tilted forward about its left axis
  std::string rotation_order = "ZXY";  // channel order, as in the file
  // The zero-rotation rest lies: every bone from the hips up along +X, the legs along +X too (as
  // some Maya and MotionBuilder exports), while the hips' offset and the rotations stand it up.
  bool lying_rest = false;
  bool six_channels = false;           // every joint carries position channels (its offset)
};

/// For test names: the label.
inline void PrintTo(const RigVariant& v, std::ostream* os) { *os << v.label; }

/// The variants the retarget must handle (each combination exercised at least once).
std::vector<RigVariant> rig_variants();

/// A known SMPL-X motion with travel, turns, leg and arm movement (walk, then wave), 30 fps.
core::PoseSequence known_motion();

struct BuiltRig {
  std::string bvh;               // the file's text
  core::PoseSequence expected;   // what the retarget must give back (root relative to frame 0 horizontally)
};

/// The rig of `variant` playing `motion` on the skeleton `target_rest` ([55, 3]).
BuiltRig build_rig(const RigVariant& variant, const core::PoseSequence& motion, std::span<const float> target_rest);

}  // namespace splatcast::test
