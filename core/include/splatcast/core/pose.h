// The 79 pose parameters of one frame (DESIGN.md §3) and their bounds.
#pragma once

#include <array>
#include <span>

#include "splatcast/core/result.h"

namespace splatcast::core {

inline constexpr int kPoseSize = 79;
inline constexpr int kRootTranslation = 0;  // [3] metres, world
inline constexpr int kGlobalOrient = 3;     // [3] axis-angle, joint 0
inline constexpr int kBodyPose = 6;         // [63] axis-angle, joints 1..21
inline constexpr int kNumBodyPoseJoints = 21;
inline constexpr int kExpression = 69;      // [10] FLAME coefficients
inline constexpr int kNumExpression = 10;

/// Largest accepted |axis-angle| (radians) and |root translation| (metres) of a frame.
inline constexpr float kMaxAxisAngle = 6.2832f;
inline constexpr float kMaxRootTranslation = 1000.0f;
inline constexpr float kMaxExpression = 10.0f;

using PoseParams = std::array<float, kPoseSize>;

/// The rest pose: all zeros.
inline PoseParams rest_pose() { return PoseParams{}; }

/// Checks length, finiteness and bounds; the error names the offending parameter.
Status validate_pose(std::span<const float> pose);

}  // namespace splatcast::core
