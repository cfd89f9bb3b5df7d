// Fixed-point key frames and deltas of the pose (docs/pose-coding.md).
#include "splatcast/protocol/pose_coding.h"

#include "splatcast/protocol/protocol.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>

namespace splatcast::protocol {
namespace {

using core::kPoseSize;

// Which kind each parameter is: 0..2 root, 3..68 axis-angle components, 69..78 expression.
constexpr bool is_root(size_t i) { return i < 3; }
constexpr bool is_angle(size_t i) { return i >= 3 && i < static_cast<size_t>(core::kExpression); }
constexpr double step_of(size_t i) { return is_root(i) ? kRootStep : is_angle(i) ? kAngleStep : kExpressionStep; }
constexpr int32_t bound_of(size_t i) { return is_root(i) ? kMaxRootFixed : is_angle(i) ? kMaxAngleFixed : kMaxExpressionFixed; }
constexpr int key_bits_of(size_t i) { return is_root(i) ? 24 : is_angle(i) ? 14 : 13; }

// The delta's groups, each with one width: the root, each of the 22 joints, the expression.
struct Group {
  size_t first, count;
};
constexpr size_t kGroups = 1 + 22 + 1;
constexpr std::array<Group, kGroups> make_groups() {
  std::array<Group, kGroups> g{};
  g[0] = {0, 3};
  for (size_t j = 0; j < 22; ++j) g[1 + j] = {3 + 3 * j, 3};
  g[23] = {static_cast<size_t>(core::kExpression), static_cast<size_t>(core::kNumExpression)};
  return g;
}
constexpr auto kGroupTable = make_groups();
static_assert(3 + 66 + 10 == kPoseSize);

uint64_t zigzag(int64_t v) { return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63); }
int64_t unzigzag(uint64_t z) { return static_cast<int64_t>(z >> 1) ^ -static_cast<int64_t>(z & 1); }

// Bits least significant first, bytes in order; finish() writes the last, partial byte.
class BitWriter {
 public:
  explicit BitWriter(std::string& out) : out_(out) {}
  void put(uint64_t value, int bits) {  // bits <= 32
    pending_ |= (value & ((uint64_t{1} << bits) - 1)) << used_;
    used_ += bits;
    for (; used_ >= 8; used_ -= 8, pending_ >>= 8) out_.push_back(static_cast<char>(pending_ & 0xff));
  }
  void finish() {
    if (used_ > 0) out_.push_back(static_cast<char>(pending_ & 0xff));
    pending_ = 0;
    used_ = 0;
  }

 private:
  std::string& out_;
  uint64_t pending_ = 0;
  int used_ = 0;
};

class BitReader {
 public:
  explicit BitReader(std::string_view in) : in_(in) {}
  // False past the end.
  bool get(int bits, uint64_t& value) {
    value = 0;
    if (bits > 0 && pos_ + static_cast<size_t>(bits) > 8 * in_.size()) return false;
    for (int b = 0; b < bits; ++b, ++pos_) {
      if ((static_cast<uint8_t>(in_[pos_ >> 3]) >> (pos_ & 7)) & 1) value |= uint64_t{1} << b;
    }
    return true;
  }
  // The bits left over in the last byte are zero, and no byte is left over.
  bool at_clean_end() const {
    if ((pos_ + 7) / 8 != in_.size()) return false;
    for (size_t p = pos_; p < 8 * in_.size(); ++p) {
      if ((static_cast<uint8_t>(in_[p >> 3]) >> (p & 7)) & 1) return false;
    }
    return true;
  }

 private:
  std::string_view in_;
  size_t pos_ = 0;
};

int64_t sign_extend(uint64_t v, int bits) {
  const uint64_t sign = uint64_t{1} << (bits - 1);
  return static_cast<int64_t>((v ^ sign) - sign);
}

// A varint of at most 10 bytes; false when truncated or longer.
bool read_varint(std::string_view in, size_t& pos, uint64_t& value) {
  value = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    if (pos >= in.size()) return false;
    const auto byte = static_cast<uint8_t>(in[pos++]);
    value |= static_cast<uint64_t>(byte & 0x7f) << shift;
    if (!(byte & 0x80)) return true;
  }
  return false;
}

bool in_bounds(const FixedPose& fixed, std::string* why) {
  for (size_t i = 0; i < kPoseSize; ++i) {
    if (fixed[i] < -bound_of(i) || fixed[i] > bound_of(i)) {
      if (why) *why = fmt::format("frame.coded: parameter {} is {} steps (at most ±{})", i, fixed[i], bound_of(i));
      return false;
    }
  }
  return true;
}

}  // namespace

FixedPose to_fixed(std::span<const float> pose) {
  FixedPose fixed{};
  for (size_t i = 0; i < kPoseSize; ++i) {
    const double steps = std::nearbyint(static_cast<double>(pose[i]) / step_of(i));
    fixed[i] = static_cast<int32_t>(std::clamp(std::isfinite(steps) ? steps : 0.0, -static_cast<double>(bound_of(i)),
                                               static_cast<double>(bound_of(i))));
  }
  return fixed;
}

void from_fixed(const FixedPose& fixed, core::PoseParams& pose) {
  for (size_t i = 0; i < kPoseSize; ++i) pose[i] = static_cast<float>(fixed[i] * step_of(i));
}

void write_key(const FixedPose& fixed, std::string& out) {
  out.clear();
  out.reserve(kKeyFrameBytes);
  out.push_back(static_cast<char>(kCodedKey));
  BitWriter bits(out);
  for (size_t i = 0; i < kPoseSize; ++i) {
    const int width = key_bits_of(i);
    bits.put(static_cast<uint64_t>(fixed[i]), width);
  }
  bits.finish();
}

bool write_delta(const FixedPose& fixed, const FixedPose& reference, uint64_t gap, int64_t capture_step_us, std::string& out) {
  out.clear();
  out.reserve(kKeyFrameBytes);
  out.push_back(static_cast<char>(kCodedDelta));
  append_varint(gap, out);
  append_varint(zigzag(capture_step_us), out);
  BitWriter bits(out);
  for (const Group& g : kGroupTable) {
    uint64_t widest = 0;
    for (size_t i = g.first; i < g.first + g.count; ++i) widest |= zigzag(int64_t{fixed[i]} - reference[i]);
    const int width = std::bit_width(widest);
    if (width > kMaxDeltaBits) return false;
    bits.put(static_cast<uint64_t>(width), 4);
    for (size_t i = g.first; i < g.first + g.count; ++i) bits.put(zigzag(int64_t{fixed[i]} - reference[i]), width);
  }
  bits.finish();
  return true;
}

PoseDecode PoseStreamDecoder::decode(const proto::PoseFrame& frame, core::PoseParams& pose, std::string* why) {
  if (frame.coded().empty()) {
    if (auto refusal = decode_pose(frame, pose)) {
      if (why) *why = refusal->message;
      return PoseDecode::kInvalid;
    }
    has_reference_ = false;  // an f16 frame is never a delta's reference
    sequence_ = frame.sequence();
    capture_time_us_ = frame.capture_time_us();
    return PoseDecode::kDecoded;
  }
  if (!frame.pose().empty()) {
    if (why) *why = "frame: both pose and coded are set";
    return PoseDecode::kInvalid;
  }
  const std::string_view in = frame.coded();
  FixedPose fixed{};
  int64_t capture_time_us = frame.capture_time_us();
  const auto kind = static_cast<uint8_t>(in[0]);
  if (kind == kCodedKey) {
    if (in.size() != kKeyFrameBytes) {
      if (why) *why = fmt::format("frame.coded: a key frame of {} bytes (need {})", in.size(), kKeyFrameBytes);
      return PoseDecode::kInvalid;
    }
    BitReader bits(in.substr(1));
    for (size_t i = 0; i < kPoseSize; ++i) {
      uint64_t v = 0;
      bits.get(key_bits_of(i), v);  // the length was checked
      fixed[i] = static_cast<int32_t>(sign_extend(v, key_bits_of(i)));
    }
    if (!bits.at_clean_end()) {
      if (why) *why = "frame.coded: a key frame's padding bits are not zero";
      return PoseDecode::kInvalid;
    }
  } else if (kind == kCodedDelta) {
    size_t pos = 1;
    uint64_t gap = 0;
    if (!read_varint(in, pos, gap) || gap == 0 || gap > frame.sequence()) {
      if (why) *why = "frame.coded: a delta without a valid reference gap";
      return PoseDecode::kInvalid;
    }
    uint64_t capture_step = 0;
    if (!read_varint(in, pos, capture_step)) {
      if (why) *why = "frame.coded: a delta without its capture time step";
      return PoseDecode::kInvalid;
    }
    BitReader bits(in.substr(pos));
    for (const Group& g : kGroupTable) {
      uint64_t width = 0;
      if (!bits.get(4, width) || width > kMaxDeltaBits) {
        if (why) *why = fmt::format("frame.coded: delta group at parameter {} truncated or wider than {} bits", g.first, kMaxDeltaBits);
        return PoseDecode::kInvalid;
      }
      for (size_t i = g.first; i < g.first + g.count; ++i) {
        uint64_t z = 0;
        if (!bits.get(static_cast<int>(width), z)) {
          if (why) *why = fmt::format("frame.coded: delta truncated at parameter {}", i);
          return PoseDecode::kInvalid;
        }
        // The reference is added below; here only the difference (|d| < 2^14) is kept.
        fixed[i] = static_cast<int32_t>(unzigzag(z));
      }
    }
    if (!bits.at_clean_end()) {
      if (why) *why = "frame.coded: bytes or bits left over after the delta";
      return PoseDecode::kInvalid;
    }
    if (!has_reference_ || sequence_ != frame.sequence() - gap) return PoseDecode::kNeedsKey;
    for (size_t i = 0; i < kPoseSize; ++i) fixed[i] += fixed_[i];
    // Wrapping arithmetic: a hostile step gives a wrong time, never undefined behaviour.
    capture_time_us = static_cast<int64_t>(static_cast<uint64_t>(capture_time_us_) + static_cast<uint64_t>(unzigzag(capture_step)));
  } else {
    if (why) *why = fmt::format("frame.coded: unknown kind {} (1 key, 2 delta)", kind);
    return PoseDecode::kInvalid;
  }
  if (!in_bounds(fixed, why)) return PoseDecode::kInvalid;
  fixed_ = fixed;
  has_reference_ = true;
  sequence_ = frame.sequence();
  capture_time_us_ = capture_time_us;
  from_fixed(fixed_, pose);
  return PoseDecode::kDecoded;
}

SharedCodedFrame PoseStreamEncoder::encode(const SharedMessage& frame, Clock::time_point now) {
  const proto::PoseFrame& f = frame->message.frame();
  core::PoseParams pose{};
  if (decode_pose(f, pose)) return nullptr;
  const FixedPose fixed = to_fixed(pose);
  auto coded = std::make_shared<CodedFrame>();
  coded->sequence = f.sequence();
  auto form = [&](auto&& write) {
    proto::ServerMessage m;
    proto::PoseFrame& g = *m.mutable_frame();
    g.set_stream_id(f.stream_id());
    g.set_sequence(f.sequence());
    g.set_server_delay_us(f.server_delay_us());
    if (!write(g)) return SharedMessage{};
    // A delta's PoseFrame has no capture time of its own: the receive time comes with it.
    return ::splatcast::protocol::encode(std::move(m), frame->counters, frame->received_us);
  };
  coded->key = form([&](proto::PoseFrame& g) {
    g.set_capture_time_us(f.capture_time_us());
    write_key(fixed, *g.mutable_coded());
    return true;
  });
  const bool key_due = !has_previous_ || now - last_key_ >= key_interval_ || f.sequence() <= previous_sequence_;
  if (!key_due) {
    coded->delta = form([&](proto::PoseFrame& g) {
      const auto step = static_cast<int64_t>(static_cast<uint64_t>(f.capture_time_us()) - static_cast<uint64_t>(previous_capture_us_));
      return write_delta(fixed, previous_, f.sequence() - previous_sequence_, step, *g.mutable_coded());
    });
    if (coded->delta) coded->reference = previous_sequence_;
  }
  if (!coded->delta) last_key_ = now;
  has_previous_ = true;
  previous_sequence_ = f.sequence();
  previous_capture_us_ = f.capture_time_us();
  previous_ = fixed;
  return coded;
}

}  // namespace splatcast::protocol
