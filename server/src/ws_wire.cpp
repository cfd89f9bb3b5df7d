// The WebSocket session's socket layer: Beast's bytes copied and sent between data writes, data
// frames gathered and sent inline (ws_wire.h).
#include "splatcast/server/ws_wire.h"

#include <liburing.h>
#include <sys/resource.h>
#include <sys/socket.h>

#include <boost/asio/error.hpp>
#include <boost/beast/websocket/error.hpp>

#include <algorithm>
#include <cerrno>
#include <climits>

namespace splatcast::server {

namespace asio = boost::asio;

Wire::~Wire() {
  if (uring_slot_ >= 0) uring_->release_file(uring_slot_);
}

ssize_t Wire::send_gathered(int fd, const iovec* pieces, size_t count) {
  msghdr message{};
  message.msg_iov = const_cast<iovec*>(pieces);
  message.msg_iovlen = std::min<size_t>(count, IOV_MAX);  // the rest is kept as unsent
  for (;;) {
    const ssize_t n = count == 1 ? ::send(fd, pieces[0].iov_base, pieces[0].iov_len, MSG_NOSIGNAL | MSG_DONTWAIT)
                                 : ::sendmsg(fd, &message, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n >= 0 || errno != EINTR) return n;
  }
}

bool Wire::reserve_control(size_t bytes, error_code& ec) {
  if (failed_) {
    ec = failed_;
    return false;
  }
  if (control_.size() + bytes > kMaxControlBytes) {
    ec = asio::error::no_buffer_space;
    return false;
  }
  return true;
}

void Wire::append_control(const char* data, size_t size) {
  // Beast writes a control frame whole in one call, its first byte the frame's: 0x88 is a close.
  if (size > 0 && static_cast<uint8_t>(data[0]) == 0x88) close_sent_ = true;
  control_.append(data, size);
}

void Wire::flush_control() {
  if (waiting_ || uring_inflight_ || failed_ || control_.empty()) return;
  const iovec piece{control_.data(), control_.size()};
  const ssize_t n = send_gathered(socket_.native_handle(), &piece, 1);
  if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
    fail(error_code(errno, boost::system::system_category()));
    return;
  }
  const size_t sent = n < 0 ? 0 : static_cast<size_t>(n);
  if (sent == control_.size()) {
    control_.clear();
    run_flushed();
    return;
  }
  pending_.assign(control_, sent, std::string::npos);
  pending_offset_ = 0;
  control_.clear();
  wait_writable();
}

Wire::Sent Wire::write(std::span<const iovec> pieces, error_code& ec) {
  if (failed_) {
    ec = failed_;
    return Sent::kFailed;
  }
  if (close_sent_) {
    ec = boost::beast::websocket::error::closed;
    return Sent::kFailed;
  }
  if (waiting_) {  // Beast's bytes are still going out: ours queue behind them
    pending_.append(control_);
    control_.clear();
    keep_rest(pieces, 0);
    data_pending_ = true;
    return Sent::kWaiting;
  }
  // Beast's queued bytes first, then the frames, in one send; the list is a member, grown once.
  // With the ring, Beast's bytes move aside (its new ones go to control_ meanwhile), the pieces stay
  // where they are (the owner holds them until written), and the send waits for the run's end.
  const bool ring = uring_ && uring_->in_run();
  if (ring) {
    uring_control_.swap(control_);
    control_.clear();
  }
  const std::string& lead = ring ? uring_control_ : control_;
  iov_.clear();
  if (!lead.empty()) iov_.push_back(iovec{const_cast<char*>(lead.data()), lead.size()});
  iov_.insert(iov_.end(), pieces.begin(), pieces.end());
  if (ring) {
    uring_message_ = msghdr{};
    uring_message_.msg_iov = iov_.data();
    uring_message_.msg_iovlen = std::min<size_t>(iov_.size(), IOV_MAX);
    uring_inflight_ = true;
    data_pending_ = true;
    uring_keep_ = owner_.wire_keepalive();
    if (!uring_slot_asked_) {
      uring_slot_asked_ = true;
      uring_slot_ = uring_->register_file(socket_.native_handle());
    }
    uring_->queue(this, socket_.native_handle(), uring_slot_, &uring_message_);
    return Sent::kWaiting;
  }
  const iovec* all = iov_.data();
  const size_t count = iov_.size();
  const ssize_t n = send_gathered(socket_.native_handle(), all, count);
  if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
    fail(error_code(errno, boost::system::system_category()));
    ec = failed_;
    return Sent::kFailed;
  }
  size_t sent = n < 0 ? 0 : static_cast<size_t>(n);
  size_t total = 0;
  for (size_t i = 0; i < count; ++i) total += all[i].iov_len;
  if (sent == total) {
    control_.clear();
    run_flushed();
    return Sent::kDone;
  }
  keep_rest(std::span<const iovec>(all, count), sent);
  control_.clear();  // it was the first piece: sent, or kept in pending_
  data_pending_ = true;
  wait_writable();
  return Sent::kWaiting;
}

// Copies what of `pieces` lies past the first `sent` bytes to the end of pending_.
void Wire::keep_rest(std::span<const iovec> pieces, size_t sent) {
  if (pending_offset_ > 0 && pending_offset_ == pending_.size()) {
    pending_.clear();
    pending_offset_ = 0;
  }
  for (const auto& piece : pieces) {
    if (sent >= piece.iov_len) {
      sent -= piece.iov_len;
      continue;
    }
    pending_.append(static_cast<const char*>(piece.iov_base) + sent, piece.iov_len - sent);
    sent = 0;
  }
}

void Wire::wait_writable() {
  if (waiting_) return;
  waiting_ = true;
  socket_.async_wait(socket_type::wait_write,
                     [this, keep = owner_.wire_keepalive()](error_code ec) { on_writable(ec); });
}

void Wire::on_writable(error_code ec) {
  waiting_ = false;
  if (ec) {
    fail(ec);
    return;
  }
  // What Beast queued meanwhile goes after the rest already waiting.
  if (!control_.empty()) {
    pending_.append(control_);
    control_.clear();
  }
  const iovec piece{pending_.data() + pending_offset_, pending_.size() - pending_offset_};
  const ssize_t n = send_gathered(socket_.native_handle(), &piece, 1);
  if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
    fail(error_code(errno, boost::system::system_category()));
    return;
  }
  pending_offset_ += n < 0 ? 0 : static_cast<size_t>(n);
  if (pending_offset_ < pending_.size()) {
    wait_writable();
    return;
  }
  pending_.clear();
  pending_offset_ = 0;
  if (pending_.capacity() > 16 * 1024) pending_.shrink_to_fit();  // a burst's buffer is not kept
  const bool was_data = data_pending_;
  data_pending_ = false;
  run_flushed();
  if (was_data) owner_.on_wire_written({});
}

void Wire::fail(error_code ec) {
  if (!failed_) failed_ = ec;
  control_.clear();
  pending_.clear();
  pending_offset_ = 0;
  const bool was_data = data_pending_;
  data_pending_ = false;
  run_flushed();
  if (was_data) owner_.on_wire_written(failed_);
}

void Wire::on_uring_sent(int result) {
  uring_inflight_ = false;
  const auto keep = std::move(uring_keep_);
  if (result < 0 && result != -EAGAIN) {
    uring_control_.clear();
    fail(error_code(-result, boost::system::system_category()));
    return;
  }
  const size_t sent = result < 0 ? 0 : static_cast<size_t>(result);
  size_t total = 0;
  for (const auto& piece : iov_) total += piece.iov_len;
  if (sent < total) {
    // The rest, then what Beast queued since, when the socket is writable (the epoll path).
    std::string later;
    later.swap(control_);
    keep_rest(iov_, sent);
    pending_.append(later);
    uring_control_.clear();
    wait_writable();
    return;
  }
  uring_control_.clear();
  data_pending_ = false;
  flush_control();
  run_flushed();
  owner_.on_wire_written({});
}

void Wire::when_flushed(std::function<void()> then) {
  flush_control();
  if (failed_ || (!waiting_ && !uring_inflight_ && control_.empty())) {
    then();
    return;
  }
  flushed_.push_back(std::move(then));
}

void Wire::run_flushed() {
  if (flushed_.empty() || waiting_ || uring_inflight_ || !control_.empty()) return;
  auto ready = std::move(flushed_);
  flushed_.clear();
  for (auto& then : ready) then();
}

struct UringSender::Ring {
  io_uring ring{};
};

std::unique_ptr<UringSender> UringSender::create(unsigned entries) {
  std::unique_ptr<UringSender> sender(new UringSender());
  sender->ring_ = std::make_unique<Ring>();
  if (io_uring_queue_init(entries, &sender->ring_->ring, 0) < 0) return nullptr;
  // A sparse table of registered files (kernel 5.19+); without one, sends name their descriptor.
  rlimit limit{};
  unsigned slots = kFileSlots;
  if (getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) slots = std::min<unsigned>(slots, limit.rlim_cur);
  if (slots > 0 && io_uring_register_files_sparse(&sender->ring_->ring, slots) == 0) {
    sender->file_slots_ = slots;
    sender->free_slots_.reserve(slots);
    for (unsigned i = slots; i-- > 0;) sender->free_slots_.push_back(static_cast<int>(i));
  }
  return sender;
}

int UringSender::register_file(int fd) {
  std::lock_guard lock(files_mu_);
  if (free_slots_.empty()) return -1;
  const int slot = free_slots_.back();
  if (io_uring_register_files_update(&ring_->ring, static_cast<unsigned>(slot), &fd, 1) != 1) return -1;
  free_slots_.pop_back();
  return slot;
}

size_t UringSender::registered_files() {
  std::lock_guard lock(files_mu_);
  return file_slots_ - free_slots_.size();
}

void UringSender::release_file(int slot) {
  int none = -1;
  std::lock_guard lock(files_mu_);
  if (io_uring_register_files_update(&ring_->ring, static_cast<unsigned>(slot), &none, 1) == 1) free_slots_.push_back(slot);
}

UringSender::~UringSender() {
  if (ring_) io_uring_queue_exit(&ring_->ring);
}

void UringSender::queue(Wire* wire, int fd, int slot, msghdr* message) {
  io_uring_sqe* sqe = io_uring_get_sqe(&ring_->ring);
  if (!sqe) {  // the ring is full: submit what it holds and take a slot
    io_uring_submit(&ring_->ring);
    sqe = io_uring_get_sqe(&ring_->ring);
  }
  const int target = slot >= 0 ? slot : fd;
  if (message->msg_iovlen == 1) {  // one buffer (a frame as the hub framed it): no message header to copy in
    io_uring_prep_send(sqe, target, message->msg_iov[0].iov_base, message->msg_iov[0].iov_len, MSG_NOSIGNAL | MSG_DONTWAIT);
  } else {
    io_uring_prep_sendmsg(sqe, target, message, MSG_NOSIGNAL | MSG_DONTWAIT);
  }
  if (slot >= 0) sqe->flags |= IOSQE_FIXED_FILE;
  io_uring_sqe_set_data(sqe, wire);
  ++queued_;
}

void UringSender::end_run() {
  in_run_ = false;
  if (!draining_) drain();
}

// Submits what is queued and answers every sendmsg; answers may queue more (the next write of a
// wire whose outbox has more), which the next turn submits.
void UringSender::drain() {
  draining_ = true;
  while (queued_ > 0) {
    const size_t expected = queued_;
    io_uring_submit_and_wait(&ring_->ring, static_cast<unsigned>(expected));
    size_t answered = 0;
    while (answered < expected) {
      // The answers come in batches; each names a wire whose state has long left the cache (a
      // viewer's last write was a frame period ago), so the next few wires are fetched while this
      // one is answered.
      io_uring_cqe* batch[kAnswerBatch];
      unsigned count = io_uring_peek_batch_cqe(&ring_->ring, batch, kAnswerBatch);
      if (count == 0) {
        io_uring_cqe* cqe = nullptr;
        if (io_uring_wait_cqe(&ring_->ring, &cqe) < 0 || !cqe) break;
        batch[0] = cqe;
        count = 1;
      }
      Wire* wires[kAnswerBatch];
      int results[kAnswerBatch];
      for (unsigned i = 0; i < count; ++i) {
        wires[i] = static_cast<Wire*>(io_uring_cqe_get_data(batch[i]));
        results[i] = batch[i]->res;
      }
      io_uring_cq_advance(&ring_->ring, count);  // read out: answering may queue (and submit) more
      // Two steps ahead: the wire, then (once it is in) its owner's state that it points to.
      for (unsigned i = 0; i < count && i < kPrefetchAhead; ++i) wires[i]->prefetch();
      for (unsigned i = 0; i < count && i < kPrefetchAhead / 2; ++i) wires[i]->prefetch_owner();
      for (unsigned i = 0; i < count; ++i) {
        if (i + kPrefetchAhead < count) wires[i + kPrefetchAhead]->prefetch();
        if (i + kPrefetchAhead / 2 < count) wires[i + kPrefetchAhead / 2]->prefetch_owner();
        --queued_;
        ++answered;
        wires[i]->on_uring_sent(results[i]);
      }
    }
  }
  draining_ = false;
}

void teardown(boost::beast::role_type role, Wire& wire, boost::system::error_code& ec) {
  boost::beast::websocket::teardown(role, wire.next_layer(), ec);
}

}  // namespace splatcast::server
