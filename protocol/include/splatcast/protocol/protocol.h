// The wire protocol's rules (DESIGN.md §7), shared by the server, the clients and the fuzzer:
// pose frame packing (3 × f32 + 76 × f16 in 164 bytes), decoding of untrusted envelopes with limits, and the
// checks every message passes before the room hub acts on it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "splatcast/core/pose.h"
#include "splatcast/session.pb.h"

namespace splatcast::protocol {

/// PoseFrame.pose: 3 × f32 root translation, then 76 × f16.
inline constexpr size_t kPoseBytes = 3 * 4 + 2 * (core::kPoseSize - 3);
inline constexpr size_t kMaxRoomName = 64;
inline constexpr size_t kMaxIdentity = 128;
inline constexpr size_t kMaxDisplayName = 128;
inline constexpr size_t kContentIdLength = 64;

/// A refused message: the code the client sees and a message naming the problem.
struct Refusal {
  proto::ErrorCode code = proto::ERROR_UNSPECIFIED;
  std::string message;
};

/// Protobuf's base-128 varint, for bytes composed by hand (the WebSocket batch envelope, the pose
/// coding): the bytes of `value`, and appending them to `out`.
size_t varint_size(uint64_t value);
void append_varint(uint64_t value, std::string& out);
/// Writes `value` as a protobuf varint to `out` (room for 10 bytes); returns how many bytes.
size_t put_varint(uint64_t value, uint8_t* out);

/// Microseconds since the Unix epoch (system clock): capture and receive times on the wire.
int64_t unix_time_us();

/// Packs the 79 parameters of `pose` into `frame` (root translation f32, the rest f16).
void encode_pose(std::span<const float> pose, proto::PoseFrame& frame);

/// Unpacks and checks a frame: exactly 164 pose bytes, every value finite and
/// within core::validate_pose's bounds. The refusal names the field or parameter.
std::optional<Refusal> decode_pose(const proto::PoseFrame& frame, core::PoseParams& pose);

/// Room names: 1..64 of [A-Za-z0-9_.-], not starting with '.', so they are safe in URLs, logs and
/// NATS subjects.
std::optional<Refusal> check_room_name(std::string_view room);

/// Parses untrusted bytes as a ClientMessage: at most `max_bytes`, a well-formed protobuf, a body set.
std::optional<Refusal> decode_client_message(std::span<const std::byte> bytes, size_t max_bytes,
                                             proto::ClientMessage& message);

/// Semantic checks of a parsed message: string lengths, room syntax, avatar id syntax, pose frames.
std::optional<Refusal> check_client_message(const proto::ClientMessage& message);

/// Routes protobuf's own log lines (e.g. "invalid UTF-8" for every such message a peer sends) to
/// spdlog at debug level, so untrusted input cannot flood the log. Call once at start.
void route_protobuf_logs_to_debug();

/// The name of the message's body ("join", "frame", ...), for logs.
std::string_view body_name(const proto::ClientMessage& message);
std::string_view body_name(const proto::ServerMessage& message);

}  // namespace splatcast::protocol
