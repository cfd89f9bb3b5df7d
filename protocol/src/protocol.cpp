// Wire protocol rules: pose packing and the checks of untrusted envelopes.
#include "splatcast/protocol/protocol.h"

#include <fmt/format.h>
#include <google/protobuf/stubs/logging.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include "splatcast/core/half.h"

namespace splatcast::protocol {
namespace {

Refusal refuse(proto::ErrorCode code, std::string message) { return Refusal{code, std::move(message)}; }

bool is_hex_id(std::string_view s) {
  if (s.size() != kContentIdLength) return false;
  for (char c : s) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

}  // namespace

size_t varint_size(uint64_t value) {
  size_t n = 1;
  for (; value >= 0x80; value >>= 7) ++n;
  return n;
}

size_t put_varint(uint64_t value, uint8_t* out) {
  size_t n = 0;
  for (; value >= 0x80; value >>= 7) out[n++] = static_cast<uint8_t>((value & 0x7f) | 0x80);
  out[n++] = static_cast<uint8_t>(value);
  return n;
}

void append_varint(uint64_t value, std::string& out) {
  uint8_t bytes[10];
  out.append(reinterpret_cast<const char*>(bytes), put_varint(value, bytes));
}

int64_t unix_time_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void encode_pose(std::span<const float> pose, proto::PoseFrame& frame) {
  std::string& packed = *frame.mutable_pose();
  packed.resize(kPoseBytes);
  for (size_t i = 0; i < 3; ++i) {
    uint32_t bits;
    std::memcpy(&bits, &pose[i], 4);
    for (int b = 0; b < 4; ++b) packed[4 * i + static_cast<size_t>(b)] = static_cast<char>((bits >> (8 * b)) & 0xff);
  }
  for (size_t i = 3; i < core::kPoseSize; ++i) {
    const uint16_t h = core::float_to_half(pose[i]);
    packed[12 + 2 * (i - 3)] = static_cast<char>(h & 0xff);
    packed[12 + 2 * (i - 3) + 1] = static_cast<char>(h >> 8);
  }
}

std::optional<Refusal> decode_pose(const proto::PoseFrame& frame, core::PoseParams& pose) {
  if (frame.pose().size() != kPoseBytes) {
    return refuse(proto::ERROR_INVALID_FRAME, fmt::format("frame.pose: {} bytes (need {}: 3 f32 root translation, 76 f16)",
                                                          frame.pose().size(), kPoseBytes));
  }
  const auto* bytes = reinterpret_cast<const uint8_t*>(frame.pose().data());
  for (size_t i = 0; i < 3; ++i) {
    const uint32_t bits = static_cast<uint32_t>(bytes[4 * i]) | (static_cast<uint32_t>(bytes[4 * i + 1]) << 8) |
                          (static_cast<uint32_t>(bytes[4 * i + 2]) << 16) | (static_cast<uint32_t>(bytes[4 * i + 3]) << 24);
    std::memcpy(&pose[i], &bits, 4);
  }
  for (size_t i = 3; i < core::kPoseSize; ++i) {
    const auto h = static_cast<uint16_t>(bytes[12 + 2 * (i - 3)] | (bytes[12 + 2 * (i - 3) + 1] << 8));
    pose[i] = core::half_to_float(h);
  }
  if (auto status = core::validate_pose(pose); !status) {
    return refuse(proto::ERROR_INVALID_FRAME, "frame: " + status.message());
  }
  return std::nullopt;
}

std::optional<Refusal> check_room_name(std::string_view room) {
  if (room.empty()) return refuse(proto::ERROR_INVALID_ROOM, "join.room: empty");
  if (room.size() > kMaxRoomName) {
    return refuse(proto::ERROR_INVALID_ROOM, fmt::format("join.room: {} characters (at most {})", room.size(), kMaxRoomName));
  }
  if (room[0] == '.') return refuse(proto::ERROR_INVALID_ROOM, "join.room: starts with '.'");
  for (char c : room) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '-' || c == '.';
    if (!ok) {
      return refuse(proto::ERROR_INVALID_ROOM,
                    fmt::format("join.room: character 0x{:02x} not allowed (use A-Z a-z 0-9 _ - .)", static_cast<uint8_t>(c)));
    }
  }
  return std::nullopt;
}

std::optional<Refusal> decode_client_message(std::span<const std::byte> bytes, size_t max_bytes,
                                             proto::ClientMessage& message) {
  if (bytes.size() > max_bytes) {
    return refuse(proto::ERROR_MESSAGE_TOO_LARGE,
                  fmt::format("message of {} bytes exceeds the limit of {} bytes", bytes.size(), max_bytes));
  }
  if (!message.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return refuse(proto::ERROR_BAD_MESSAGE,
                  fmt::format("{} bytes are not a ClientMessage (truncated or malformed protobuf, or a string that is not UTF-8)", bytes.size()));
  }
  return check_client_message(message);
}

std::optional<Refusal> check_client_message(const proto::ClientMessage& message) {
  switch (message.body_case()) {
    case proto::ClientMessage::BODY_NOT_SET:
      return refuse(proto::ERROR_BAD_MESSAGE, "ClientMessage without a body (join, leave, frame, ping or read_check_answer)");
    case proto::ClientMessage::kJoin: {
      const auto& join = message.join();
      if (auto r = check_room_name(join.room())) return r;
      if (join.identity().size() > kMaxIdentity) {
        return refuse(proto::ERROR_BAD_MESSAGE, fmt::format("join.identity: {} bytes (at most {})", join.identity().size(), kMaxIdentity));
      }
      if (join.display_name().size() > kMaxDisplayName) {
        return refuse(proto::ERROR_BAD_MESSAGE,
                      fmt::format("join.display_name: {} bytes (at most {})", join.display_name().size(), kMaxDisplayName));
      }
      if (!join.avatar_id().empty() && !is_hex_id(join.avatar_id())) {
        return refuse(proto::ERROR_UNKNOWN_AVATAR, "join.avatar_id: not a content id (64 lower-case hex digits)");
      }
      if (!proto::PoseCoding_IsValid(join.pose_coding())) {
        return refuse(proto::ERROR_BAD_MESSAGE, fmt::format("join.pose_coding: unknown coding {} (0 f16, 1 delta)", join.pose_coding()));
      }
      return std::nullopt;
    }
    case proto::ClientMessage::kFrame: {
      // Bounded so that the server's receive-time arithmetic (now - capture) cannot overflow.
      if (const int64_t t = message.frame().capture_time_us(); t < -(int64_t{1} << 62) || t > (int64_t{1} << 62)) {
        return refuse(proto::ERROR_INVALID_FRAME, fmt::format("frame.capture_time_us: {} is not a time (µs since the Unix epoch)", t));
      }
      if (!message.frame().coded().empty()) {
        return refuse(proto::ERROR_INVALID_FRAME, "frame.coded: the fixed-point coding goes from server to viewer only; publish frame.pose");
      }
      core::PoseParams pose{};
      return decode_pose(message.frame(), pose);
    }
    case proto::ClientMessage::kLeave:
    case proto::ClientMessage::kPing:
    case proto::ClientMessage::kReadCheckAnswer:
      return std::nullopt;
  }
  return refuse(proto::ERROR_BAD_MESSAGE, "unknown message body");
}

void route_protobuf_logs_to_debug() {
  google::protobuf::SetLogHandler([](google::protobuf::LogLevel level, const char* file, int line, const std::string& message) {
    if (level >= google::protobuf::LOGLEVEL_FATAL) {
      spdlog::critical("protobuf {}:{}: {}", file, line, message);
    } else {
      spdlog::debug("protobuf: {}", message);
    }
  });
}

std::string_view body_name(const proto::ClientMessage& message) {
  switch (message.body_case()) {
    case proto::ClientMessage::kJoin: return "join";
    case proto::ClientMessage::kLeave: return "leave";
    case proto::ClientMessage::kFrame: return "frame";
    case proto::ClientMessage::kPing: return "ping";
    case proto::ClientMessage::kReadCheckAnswer: return "read_check_answer";
    case proto::ClientMessage::BODY_NOT_SET: break;
  }
  return "none";
}

std::string_view body_name(const proto::ServerMessage& message) {
  switch (message.body_case()) {
    case proto::ServerMessage::kWelcome: return "welcome";
    case proto::ServerMessage::kParticipantJoined: return "participant_joined";
    case proto::ServerMessage::kParticipantLeft: return "participant_left";
    case proto::ServerMessage::kFrame: return "frame";
    case proto::ServerMessage::kError: return "error";
    case proto::ServerMessage::kPong: return "pong";
    case proto::ServerMessage::kDisconnect: return "disconnect";
    case proto::ServerMessage::kAvatarsChanged: return "avatars_changed";
    case proto::ServerMessage::kBatch: return "batch";
    case proto::ServerMessage::kReadCheck: return "read_check";
    case proto::ServerMessage::BODY_NOT_SET: break;
  }
  return "none";
}

}  // namespace splatcast::protocol
