// Pose track (.spt): our compact recording of a pose stream, for capture and replay.
//
// Layout (little-endian): magic "SPLATPTK" (8), u32 version (1), u32 parameters per frame (79),
// u32 frame count F, f32 nominal fps, then F records of 172 bytes: i64 timestamp in microseconds
// (non-decreasing), 3 × f32 root translation, 76 × f16 (orientation, body pose, expression).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "splatcast/core/motion.h"
#include "splatcast/core/result.h"

namespace splatcast::core {

inline constexpr char kPoseTrackMagic[8] = {'S', 'P', 'L', 'A', 'T', 'P', 'T', 'K'};
inline constexpr uint32_t kPoseTrackVersion = 1;
inline constexpr size_t kPoseTrackHeaderBytes = 24;
inline constexpr size_t kPoseTrackRecordBytes = 8 + 3 * 4 + (kPoseSize - 3) * 2;
inline constexpr uint32_t kMaxPoseTrackFrames = 10'000'000;

struct PoseTrack {
  float fps = 30.0f;
  std::vector<int64_t> time_us;     // [F]
  std::vector<PoseParams> frames;   // [F]
};

/// Frames at 1/fps spacing starting at 0.
PoseTrack track_from_sequence(const PoseSequence& sequence);
PoseSequence sequence_from_track(const PoseTrack& track);

std::vector<std::byte> serialize_pose_track(const PoseTrack& track);
/// Validates magic, version, sizes, fps, timestamps and every pose (validate_pose).
Result<PoseTrack> parse_pose_track(std::span<const std::byte> bytes);

Status write_pose_track(const PoseTrack& track, const std::filesystem::path& path);
Result<PoseTrack> read_pose_track(const std::filesystem::path& path);

/// Reads any pose source by extension: .spt, .bvh (retargeted to the standard skeleton) or .npz.
/// `warnings` (optional) receives what a BVH retarget found worth a look (rest pose, unmapped
/// joints, low confidence), each prefixed with the path.
Result<PoseSequence> read_pose_source(const std::filesystem::path& path, std::vector<std::string>* warnings = nullptr);

}  // namespace splatcast::core
