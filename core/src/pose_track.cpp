// Pose-track serialization and the extension-dispatching pose source reader.
#include "splatcast/core/pose_track.h"

#include <cmath>
#include <cstring>

#include "splatcast/core/bvh.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/half.h"
#include "splatcast/core/npz.h"
#include "splatcast/core/skeleton.h"

namespace splatcast::core {
namespace {

template <typename T>
void put(std::vector<std::byte>& out, size_t& at, T v) {
  std::memcpy(out.data() + at, &v, sizeof(T));
  at += sizeof(T);
}

template <typename T>
T get(const std::byte* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

}  // namespace

PoseTrack track_from_sequence(const PoseSequence& seq) {
  PoseTrack t;
  t.fps = static_cast<float>(seq.fps);
  t.frames = seq.frames;
  t.time_us.resize(seq.frames.size());
  for (size_t i = 0; i < seq.frames.size(); ++i) t.time_us[i] = std::llround(static_cast<double>(i) * 1e6 / seq.fps);
  return t;
}

PoseSequence sequence_from_track(const PoseTrack& track) {
  PoseSequence s;
  s.fps = track.fps;
  s.frames = track.frames;
  s.source = "pose track";
  return s;
}

std::vector<std::byte> serialize_pose_track(const PoseTrack& track) {
  const size_t f = track.frames.size();
  std::vector<std::byte> out(kPoseTrackHeaderBytes + f * kPoseTrackRecordBytes);
  size_t at = 0;
  std::memcpy(out.data(), kPoseTrackMagic, 8);
  at = 8;
  put<uint32_t>(out, at, kPoseTrackVersion);
  put<uint32_t>(out, at, kPoseSize);
  put<uint32_t>(out, at, static_cast<uint32_t>(f));
  put<float>(out, at, track.fps);
  for (size_t i = 0; i < f; ++i) {
    put<int64_t>(out, at, i < track.time_us.size() ? track.time_us[i] : 0);
    for (int c = 0; c < 3; ++c) put<float>(out, at, track.frames[i][static_cast<size_t>(c)]);
    for (int c = 3; c < kPoseSize; ++c) put<uint16_t>(out, at, float_to_half(track.frames[i][static_cast<size_t>(c)]));
  }
  return out;
}

Result<PoseTrack> parse_pose_track(std::span<const std::byte> bytes) {
  if (bytes.size() < kPoseTrackHeaderBytes) {
    return make_error("pose track: {} bytes, shorter than the {}-byte header", bytes.size(), kPoseTrackHeaderBytes);
  }
  if (std::memcmp(bytes.data(), kPoseTrackMagic, 8) != 0) return make_error("pose track: bad magic (expected SPLATPTK)");
  const auto version = get<uint32_t>(bytes.data() + 8);
  if (version != kPoseTrackVersion) return make_error("pose track: version {} (this build reads {})", version, kPoseTrackVersion);
  const auto params = get<uint32_t>(bytes.data() + 12);
  if (params != kPoseSize) return make_error("pose track: {} parameters per frame (need {})", params, kPoseSize);
  const auto frames = get<uint32_t>(bytes.data() + 16);
  if (frames > kMaxPoseTrackFrames) return make_error("pose track: frame count {} above the limit {}", frames, kMaxPoseTrackFrames);
  const uint64_t expected = kPoseTrackHeaderBytes + uint64_t{frames} * kPoseTrackRecordBytes;
  if (bytes.size() != expected) {
    return make_error("pose track: frame count {} needs {} bytes, the file has {}", frames, expected, bytes.size());
  }
  PoseTrack t;
  t.fps = get<float>(bytes.data() + 20);
  if (!std::isfinite(t.fps) || t.fps <= 0.0f || t.fps > 10000.0f) return make_error("pose track: fps {} outside (0, 10000]", t.fps);
  t.time_us.resize(frames);
  t.frames.resize(frames);
  const std::byte* p = bytes.data() + kPoseTrackHeaderBytes;
  for (uint32_t i = 0; i < frames; ++i, p += kPoseTrackRecordBytes) {
    t.time_us[i] = get<int64_t>(p);
    if (t.time_us[i] < 0) return make_error("pose track: frame {} timestamp {} µs is negative", i, t.time_us[i]);
    if (i > 0 && t.time_us[i] < t.time_us[i - 1]) {
      return make_error("pose track: frame {} timestamp {} µs goes back in time (previous {})", i, t.time_us[i], t.time_us[i - 1]);
    }
    for (int c = 0; c < 3; ++c) t.frames[i][static_cast<size_t>(c)] = get<float>(p + 8 + 4 * c);
    for (int c = 3; c < kPoseSize; ++c) {
      t.frames[i][static_cast<size_t>(c)] = half_to_float(get<uint16_t>(p + 20 + 2 * (c - 3)));
    }
    if (auto s = validate_pose(t.frames[i]); !s) return make_error("pose track: frame {}: {}", i, s.message());
  }
  return t;
}

Status write_pose_track(const PoseTrack& track, const std::filesystem::path& path) {
  return write_file_atomic(path, serialize_pose_track(track), "pose track");
}

Result<PoseTrack> read_pose_track(const std::filesystem::path& path) {
  auto bytes = read_file_bytes(path, kPoseTrackHeaderBytes + uint64_t{kMaxPoseTrackFrames} * kPoseTrackRecordBytes, "pose track");
  if (!bytes) return bytes.error();
  auto track = parse_pose_track(*bytes);
  if (!track) return make_error("{}: {}", path.string(), track.message());
  return track;
}

Result<PoseSequence> read_pose_source(const std::filesystem::path& path, std::vector<std::string>* warnings) {
  const auto ext = path.extension().string();
  if (ext == ".spt") {
    auto t = read_pose_track(path);
    if (!t) return t.error();
    PoseSequence s = sequence_from_track(*t);
    s.source = path.string();
    return s;
  }
  if (ext == ".bvh") {
    auto bvh = read_bvh(path);
    if (!bvh) return bvh.error();
    BvhRetargetReport report;
    auto seq = retarget_bvh(*bvh, standard_rest_joints(), &report);
    if (!seq) return make_error("{}: {}", path.string(), seq.message());
    if (warnings) {
      for (const auto& w : report.warnings) warnings->push_back(path.string() + ": " + w);
    }
    seq->source = path.string();
    return seq;
  }
  if (ext == ".npz") return read_amass_npz(path);
  return make_error("{}: unknown pose source extension '{}' (use .spt, .bvh or .npz)", path.string(), ext);
}

}  // namespace splatcast::core
