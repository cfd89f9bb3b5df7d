// Latest-wins per stream, reliable control, stall detection.
#include "splatcast/protocol/outbox.h"

#include <algorithm>
#include <utility>

namespace splatcast::protocol {

SharedMessage encode(proto::ServerMessage message, std::shared_ptr<StreamCounters> counters, std::optional<int64_t> received_us) {
  auto encoded = std::make_shared<Encoded>();
  encoded->counters = std::move(counters);
  encoded->message = std::move(message);
  if (received_us) {
    encoded->received_us = *received_us;
  } else if (encoded->message.has_frame()) {
    const auto& f = encoded->message.frame();
    encoded->received_us = f.capture_time_us() + f.server_delay_us();
  }
  encoded->message.SerializeToString(&encoded->bytes);
  add_ws_frame(*encoded);
  return encoded;
}

size_t ws_binary_header(uint64_t payload_bytes, uint8_t out[10]) {
  out[0] = 0x82;  // FIN, opcode 2 (binary); no RSV bits: no extension is negotiated
  if (payload_bytes < 126) {
    out[1] = static_cast<uint8_t>(payload_bytes);
    return 2;
  }
  if (payload_bytes <= 0xffff) {
    out[1] = 126;
    out[2] = static_cast<uint8_t>(payload_bytes >> 8);
    out[3] = static_cast<uint8_t>(payload_bytes);
    return 4;
  }
  out[1] = 127;
  for (int i = 0; i < 8; ++i) out[2 + i] = static_cast<uint8_t>(payload_bytes >> (56 - 8 * i));
  return 10;
}

void add_ws_frame(Encoded& m) {
  uint8_t header[10];
  const size_t n = ws_binary_header(m.bytes.size(), header);
  m.ws_frame.reserve(n + m.bytes.size());
  m.ws_frame.assign(reinterpret_cast<const char*>(header), n);
  m.ws_frame += m.bytes;
}

Outbox::Push Outbox::push_control(SharedMessage message) {
  std::lock_guard lock(mu_);
  if (final_) return Push::kAppended;  // closing: nothing more goes out
  const bool was_empty = control_.empty() && frames_.empty() && !in_flight_;
  control_bytes_ += message->bytes.size();
  control_.push_back(std::move(message));
  if (control_bytes_ > max_control_bytes_) return Push::kOverflow;
  return was_empty ? Push::kQueued : Push::kAppended;
}

void Outbox::push_final(SharedMessage message) {
  std::lock_guard lock(mu_);
  if (final_) return;
  final_ = true;
  control_.clear();
  frames_.clear();
  control_bytes_ = message->bytes.size();
  control_.push_back(std::move(message));
}

Outbox::Push Outbox::push_frame(uint32_t stream_id, SharedMessage message, SharedCodedFrame coded, bool keep_older) {
  std::lock_guard lock(mu_);
  if (final_) return Push::kAppended;
  Slot* newest = nullptr;  // the stream's newest unsent frame
  size_t unsent = 0;
  for (size_t i = 0; i < frames_.size(); ++i) {
    if (frames_[i].stream_id == stream_id) {
      newest = &frames_[i];
      ++unsent;
    }
  }
  if (newest) {
    if (keep_older && unsent == 1 && !in_flight_) {
      frames_.push_back(Slot{stream_id, std::move(message), std::move(coded)});
      return Push::kKeptOlder;
    }
    if (newest->message->counters) newest->message->counters->superseded.fetch_add(1, std::memory_order_relaxed);
    newest->message = std::move(message);
    newest->coded = std::move(coded);
    ++dropped_;
    return Push::kReplaced;
  }
  const bool was_empty = control_.empty() && frames_.empty() && !in_flight_;
  frames_.push_back(Slot{stream_id, std::move(message), std::move(coded)});
  return was_empty ? Push::kQueued : Push::kAppended;
}

size_t Outbox::drop_stream(uint32_t stream_id) {
  std::lock_guard lock(mu_);
  const size_t discarded = frames_.erase_if([&](const Slot& s) { return s.stream_id == stream_id; });
  dropped_ += discarded;
  std::erase_if(sent_, [&](const Sent& s) { return s.stream_id == stream_id; });
  return discarded;
}

SharedMessage Outbox::take_locked(Slot& slot) {
  if (!delta_coding_.load(std::memory_order_relaxed)) return std::move(slot.message);
  auto sent = std::find_if(sent_.begin(), sent_.end(), [&](const Sent& s) { return s.stream_id == slot.stream_id; });
  if (sent == sent_.end()) sent = sent_.insert(sent_.end(), Sent{slot.stream_id, 0});
  if (!slot.coded) {  // an f16 frame: the viewer holds no reference after it
    sent->sequence = 0;
    return std::move(slot.message);
  }
  const CodedFrame& coded = *slot.coded;
  const uint64_t had = std::exchange(sent->sequence, coded.sequence);
  if (coded.delta && had != 0 && had == coded.reference) return coded.delta;
  ++key_frames_sent_;
  return coded.key;
}

SharedMessage Outbox::pop(Clock::time_point now) {
  std::lock_guard lock(mu_);
  SharedMessage next;
  if (!control_.empty()) {
    next = std::move(control_.front());
    control_.pop_front();
    control_bytes_ -= next->bytes.size();
  } else if (!frames_.empty()) {
    next = take_locked(frames_.front());
    frames_.pop_front();
  }
  if (next) {
    in_flight_ = true;
    in_flight_since_ = now;
  }
  return next;
}

void Outbox::pop_batch(Clock::time_point now, size_t max_messages, size_t max_bytes, std::vector<SharedMessage>& out) {
  out.clear();
  std::lock_guard lock(mu_);
  size_t bytes = 0;
  auto room_for = [&](const SharedMessage& m) {
    return out.empty() || (out.size() < max_messages && bytes + m->bytes.size() <= max_bytes);
  };
  while (!control_.empty() && room_for(control_.front())) {
    const bool disconnect = control_.front()->message.has_disconnect();
    if (disconnect && !out.empty()) break;  // alone, next time
    bytes += control_.front()->bytes.size();
    control_bytes_ -= control_.front()->bytes.size();
    out.push_back(std::move(control_.front()));
    control_.pop_front();
    if (disconnect) break;
  }
  const bool ends_with_disconnect = !out.empty() && out.back()->message.has_disconnect();
  while (!ends_with_disconnect && control_.empty() && !frames_.empty() && room_for(frames_.front().message)) {
    // Room is judged by the f16 form, which no coded form outgrows.
    bytes += frames_.front().message->bytes.size();
    out.push_back(take_locked(frames_.front()));
    frames_.pop_front();
  }
  if (!out.empty()) {
    in_flight_ = true;
    in_flight_since_ = now;
  }
}

void Outbox::completed() {
  std::lock_guard lock(mu_);
  in_flight_ = false;
}

bool Outbox::stalled(Clock::time_point now, Clock::duration timeout) const {
  std::lock_guard lock(mu_);
  return in_flight_ && now - in_flight_since_ > timeout;
}

bool Outbox::final_queued() const {
  std::lock_guard lock(mu_);
  return final_;
}

bool Outbox::empty() const {
  std::lock_guard lock(mu_);
  return control_.empty() && frames_.empty();
}

uint64_t Outbox::key_frames_sent() const {
  std::lock_guard lock(mu_);
  return key_frames_sent_;
}

uint64_t Outbox::dropped() const {
  std::lock_guard lock(mu_);
  return dropped_;
}

}  // namespace splatcast::protocol
