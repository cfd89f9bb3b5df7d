// Pose sequences and the built-in procedural motions (walk, wave, squat, idle).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "splatcast/core/pose.h"
#include "splatcast/core/result.h"

namespace splatcast::core {

struct PoseSequence {
  double fps = 30.0;
  std::vector<PoseParams> frames;
  std::string source;  // where the frames came from, for logs
};

/// Names accepted by procedural_motion.
std::vector<std::string> procedural_motion_names();

/// A looping procedural motion on the SMPL-X skeleton, `seconds` long at `fps`.
Result<PoseSequence> procedural_motion(std::string_view name, double seconds = 4.0, double fps = 30.0);

}  // namespace splatcast::core
