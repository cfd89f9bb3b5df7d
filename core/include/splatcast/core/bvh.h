// BVH motion capture: parsing (with limits and line numbers) and retargeting onto the 79 SMPL-X
// pose parameters by joint name, with rest-pose alignment of bone directions.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "splatcast/core/motion.h"
#include "splatcast/core/result.h"

namespace splatcast::core {

enum class BvhChannel : uint8_t { kXpos, kYpos, kZpos, kXrot, kYrot, kZrot };

struct BvhJoint {
  std::string name;
  int parent = -1;
  std::array<double, 3> offset{};
  std::vector<BvhChannel> channels;
  size_t first_channel = 0;  // index of this joint's first value in a frame
  bool has_end_site = false;
  std::array<double, 3> end_site{};
};

struct BvhFile {
  std::vector<BvhJoint> joints;  // parents before children
  size_t channels_per_frame = 0;
  size_t frame_count = 0;
  double frame_time = 0;     // seconds
  std::vector<float> motion; // [frames, channels_per_frame], degrees and file units
};

struct BvhLimits {
  size_t max_joints = 1024;
  size_t max_depth = 128;
  size_t max_frames = 1'000'000;
  size_t max_values = 64u << 20;  // frames × channels
  uint64_t max_file_bytes = 512ull << 20;
};

Result<BvhFile> parse_bvh(std::string_view text, const BvhLimits& limits = {});
Result<BvhFile> read_bvh(const std::filesystem::path& path, const BvhLimits& limits = {});

/// How a retarget mapped the rig (for logs and the `splatcast bvh` report).
struct BvhRetargetReport {
  std::array<int, 22> source_of_joint{};  // SMPL-X joint 0..21 → BVH joint, -1 when unmapped
  double scale = 1.0;                     // target metres per source unit
  std::string facing;                     // how the source basis was turned onto +Y up, +Z forward
};

/// Retargets every frame onto a skeleton with rest joints `target_rest` ([55, 3], SMPL-X order).
/// Needs at least the hips, both upper legs and the head to be recognisable by name.
Result<PoseSequence> retarget_bvh(const BvhFile& bvh, std::span<const float> target_rest,
                                  BvhRetargetReport* report = nullptr);

}  // namespace splatcast::core
