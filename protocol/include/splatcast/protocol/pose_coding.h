// The fixed-point pose coding of PoseFrame.coded (docs/pose-coding.md): the 79 parameters as
// integers on fixed steps, sent as a key frame (every value, fixed widths) or as a delta (the
// differences from an earlier frame of the same stream, in groups of one width each). The server
// encodes each frame once per stream and node (PoseStreamEncoder); each viewer's outbox picks the
// delta only when that viewer was sent the delta's reference, else the key frame, so latest-wins
// may replace any frame (outbox.h). Viewers decode with one PoseStreamDecoder per stream.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "splatcast/core/pose.h"
#include "splatcast/protocol/outbox.h"

namespace splatcast::protocol {

/// The 79 parameters in fixed point: value = integer × step of its kind.
using FixedPose = std::array<int32_t, core::kPoseSize>;

inline constexpr double kRootStep = 1.0 / 4096;                       // metres (0.24 mm)
inline constexpr double kAngleStep = 6.283185307179586 / 5120;        // radians per axis-angle component (0.070°)
inline constexpr double kExpressionStep = 1.0 / 256;                  // FLAME coefficient
// The largest magnitude of each kind, from core::validate_pose's bounds (±1000 m, |ω| ≤ 6.2832,
// ±10): what key frames hold in 24, 14 and 13 bits, and what a decoded frame may reach.
inline constexpr int32_t kMaxRootFixed = 4096000;
inline constexpr int32_t kMaxAngleFixed = 5120;
inline constexpr int32_t kMaxExpressionFixed = 2560;

/// The first byte of PoseFrame.coded.
inline constexpr uint8_t kCodedKey = 1;
inline constexpr uint8_t kCodedDelta = 2;
/// A key frame: the kind byte, then 3 × 24 + 66 × 14 + 10 × 13 bits.
inline constexpr size_t kKeyFrameBytes = 1 + (3 * 24 + 66 * 14 + 10 * 13 + 7) / 8;
/// A delta differs from its reference by at most this many bits of zigzag per value.
inline constexpr int kMaxDeltaBits = 15;

/// Rounds a checked pose (core::validate_pose) to the fixed steps.
FixedPose to_fixed(std::span<const float> pose);
/// The parameters a fixed pose stands for.
void from_fixed(const FixedPose& fixed, core::PoseParams& pose);

/// PoseFrame.coded of a key frame.
void write_key(const FixedPose& fixed, std::string& out);
/// PoseFrame.coded of a delta from `reference`, the frame `gap` sequence numbers earlier and
/// captured `capture_step_us` before this one (a delta's PoseFrame leaves capture_time_us unset).
/// False (and `out` unspecified) when a difference needs more than kMaxDeltaBits: send a key frame.
bool write_delta(const FixedPose& fixed, const FixedPose& reference, uint64_t gap, int64_t capture_step_us, std::string& out);

/// What a viewer made of one frame of a stream.
enum class PoseDecode {
  kDecoded,   // the pose is the frame's
  kNeedsKey,  // a delta whose reference this decoder does not hold (skip it; a key frame follows)
  kInvalid,   // malformed or out of range: `why` says what; the decoder's state is unchanged
};

/// One stream's frames, on the viewer's side: f16 frames (`pose`), key frames and deltas.
class PoseStreamDecoder {
 public:
  PoseDecode decode(const proto::PoseFrame& frame, core::PoseParams& pose, std::string* why = nullptr);
  /// The capture time of the frame just decoded (a delta carries it as a difference).
  int64_t capture_time_us() const { return capture_time_us_; }
  /// The last decoded frame's fixed pose and sequence, when it can serve as a reference.
  bool has_reference() const { return has_reference_; }
  uint64_t reference_sequence() const { return sequence_; }

 private:
  bool has_reference_ = false;
  uint64_t sequence_ = 0;
  int64_t capture_time_us_ = 0;
  FixedPose fixed_{};
};

/// One stream's frames on one node, on the server's side: each frame's key form, and its delta
/// from the previous frame this encoder coded, unless a key frame is due for everyone (at least
/// one every `key_interval`) or a difference is too large. Not thread-safe (the room's lock).
class PoseStreamEncoder {
 public:
  explicit PoseStreamEncoder(Clock::duration key_interval = std::chrono::seconds(1)) : key_interval_(key_interval) {}
  /// The coded forms of `frame`, a ServerMessage whose PoseFrame the hub accepted. Null when its
  /// pose does not decode (never for a frame the hub checked).
  SharedCodedFrame encode(const SharedMessage& frame, Clock::time_point now);

 private:
  Clock::duration key_interval_;
  bool has_previous_ = false;
  uint64_t previous_sequence_ = 0;
  int64_t previous_capture_us_ = 0;
  FixedPose previous_{};
  Clock::time_point last_key_{};
};

}  // namespace splatcast::protocol
