// Pose frame validation (length, finiteness, ranges), shared by every pose input.
#include "splatcast/core/pose.h"

#include <cmath>

namespace splatcast::core {

Status validate_pose(std::span<const float> pose) {
  if (pose.size() != kPoseSize) return make_error("pose: {} values (need {})", pose.size(), kPoseSize);
  for (size_t i = 0; i < pose.size(); ++i) {
    if (!std::isfinite(pose[i])) return make_error("pose[{}]: not finite", i);
  }
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(pose[static_cast<size_t>(i)]) > kMaxRootTranslation) {
      return make_error("pose[{}]: root translation {} m beyond ±{} m", i, pose[static_cast<size_t>(i)], kMaxRootTranslation);
    }
  }
  for (int j = 0; j < 1 + kNumBodyPoseJoints; ++j) {
    const size_t b = static_cast<size_t>(kGlobalOrient + 3 * j);
    const float norm = std::sqrt(pose[b] * pose[b] + pose[b + 1] * pose[b + 1] + pose[b + 2] * pose[b + 2]);
    if (norm > kMaxAxisAngle) return make_error("pose[{}..{}]: joint {} axis-angle |w| = {} exceeds {}", b, b + 2, j, norm, kMaxAxisAngle);
  }
  for (int e = 0; e < kNumExpression; ++e) {
    const size_t i = static_cast<size_t>(kExpression + e);
    if (std::fabs(pose[i]) > kMaxExpression) return make_error("pose[{}]: expression {} beyond ±{}", i, pose[i], kMaxExpression);
  }
  return ok_status();
}

}  // namespace splatcast::core
