// The WebSocket session's socket layer (issue 25): Beast runs the handshake, reads, control frames
// and close on top of it, while the session writes its data frames past Beast's per-message framing.
// A server's data frame is never masked, so its header and payload are the same for every viewer:
// the session gathers the shared encoded bytes behind a header of a few bytes and writes them with
// one non-blocking sendmsg, inline — no copy, no allocation, no asynchronous operation when the
// socket takes it all (the common case), the rest copied and sent when the socket is writable
// again. The session's read checks (pings it frames itself) ride as the last piece of such a write.
// What Beast writes (the handshake's reply, pongs, its keep-alive pings, the close frame) is copied here and
// goes out between data writes, never inside one: one writer, so frames cannot interleave.
#pragma once

#include <sys/uio.h>

#include <boost/asio/associated_executor.hpp>
#include <boost/asio/async_result.hpp>
#include <boost/asio/buffer.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core/bind_handler.hpp>
#include <boost/beast/core/role.hpp>
#include <boost/beast/websocket/teardown.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "splatcast/protocol/outbox.h"
#include "splatcast/server/prefetch.h"

namespace splatcast::server {

using protocol::ws_binary_header;  // (outbox.h) the header of a server's binary message

class UringSender;

/// The session a Wire serves.
class WireOwner {
 public:
  virtual ~WireOwner() = default;
  /// A data write that did not finish inline has finished (`ec` empty) or failed.
  virtual void on_wire_written(boost::system::error_code ec) = 0;
  /// Keeps the owner alive while the wire waits for its socket to take more.
  virtual std::shared_ptr<void> wire_keepalive() = 0;
};

/// A Beast AsyncStream over a TCP socket with a second, direct writer for data frames.
class Wire {
 public:
  using socket_type = boost::asio::ip::tcp::socket;
  using executor_type = socket_type::executor_type;
  using next_layer_type = socket_type;
  using error_code = boost::system::error_code;

  /// What Beast may leave queued here at once; a peer that makes it write more than this (pings
  /// it never reads the pongs of) fails Beast's write, which ends the session.
  static constexpr size_t kMaxControlBytes = 64 * 1024;

  Wire(socket_type&& socket, WireOwner& owner) : socket_(std::move(socket)), owner_(owner) {}
  ~Wire();
  Wire(const Wire&) = delete;
  Wire& operator=(const Wire&) = delete;

  executor_type get_executor() noexcept { return socket_.get_executor(); }
  socket_type& next_layer() noexcept { return socket_; }
  const socket_type& next_layer() const noexcept { return socket_; }

  // --- Beast's side ---------------------------------------------------------------------------
  template <class MutableBufferSequence, class ReadHandler>
  auto async_read_some(const MutableBufferSequence& buffers, ReadHandler&& handler) {
    return socket_.async_read_some(buffers, std::forward<ReadHandler>(handler));
  }

  /// Takes all of `buffers` (copied, sent before the next data write) and completes at once —
  /// or fails with what broke the socket, or no_buffer_space past kMaxControlBytes.
  template <class ConstBufferSequence, class WriteHandler>
  auto async_write_some(const ConstBufferSequence& buffers, WriteHandler&& handler) {
    return boost::asio::async_initiate<WriteHandler, void(error_code, size_t)>(
        [this](auto&& done, const ConstBufferSequence& bytes) {
          error_code ec;
          size_t taken = 0;
          if (reserve_control(boost::asio::buffer_size(bytes), ec)) {
            for (auto it = boost::asio::buffer_sequence_begin(bytes); it != boost::asio::buffer_sequence_end(bytes); ++it) {
              const boost::asio::const_buffer b(*it);
              append_control(static_cast<const char*>(b.data()), b.size());
              taken += b.size();
            }
            flush_control();
          }
          auto ex = boost::asio::get_associated_executor(done, socket_.get_executor());
          boost::asio::post(ex, boost::beast::bind_front_handler(std::move(done), ec, taken));
        },
        handler, buffers);
  }

  // --- the session's side ---------------------------------------------------------------------
  enum class Sent {
    kDone,     // all of it is in the socket
    kWaiting,  // the rest goes out when the socket is writable: on_wire_written() reports it
    kFailed,   // `ec` says why (the socket's error, or websocket::error::closed after a close frame)
  };

  /// Writes `pieces` (whole WebSocket frames, gathered) after whatever Beast queued. One write at a
  /// time: not while a previous one is kWaiting. The bytes the pieces point to must stay as they
  /// are until the write is done — at once (kDone), or when on_wire_written() says so — since with
  /// a ring the sendmsg happens at the end of the wake run.
  Sent write(std::span<const iovec> pieces, error_code& ec);

  /// A data write is waiting for the socket.
  bool writing() const { return data_pending_; }

  /// Runs `then` once every byte queued so far has gone to the socket (or the socket failed); at
  /// once when nothing is queued.
  void when_flushed(std::function<void()> then);

  /// Writes go to `sender`'s ring (one per I/O thread), submitted together at the end of a wake
  /// run; null: sendmsg inline. Before the first write.
  void use_uring(UringSender* sender) { uring_ = sender; }
  /// The ring's answer to this wire's sendmsg: bytes taken, or −errno.
  void on_uring_sent(int result);
  /// Asks the CPU for this wire's state ahead of on_uring_sent (prefetch.h).
  void prefetch() const { prefetch_range(HotRange{this, sizeof(Wire)}); }
  /// The same for the owner's state that on_wire_written touches first (set_owner_hot); reads
  /// this wire, so after prefetch() and while it is alive (a wire in the ring is).
  void prefetch_owner() const { prefetch_range(owner_hot_); }
  void set_owner_hot(const HotRange& range) { owner_hot_ = range; }

 private:
  /// Sends a write's bytes with one non-blocking send or sendmsg (MSG_NOSIGNAL): bytes taken, or
  /// -1 with errno set (EAGAIN: none taken).
  static ssize_t send_gathered(int fd, const iovec* pieces, size_t count);

  bool reserve_control(size_t bytes, error_code& ec);
  void append_control(const char* data, size_t size);
  void flush_control();
  void keep_rest(std::span<const iovec> pieces, size_t sent);
  void wait_writable();
  void on_writable(error_code ec);
  void fail(error_code ec);
  void run_flushed();

  socket_type socket_;
  WireOwner& owner_;
  std::string control_;         // Beast's bytes that have not gone to the socket yet
  std::string pending_;         // the unsent rest of a write the socket did not take at once
  size_t pending_offset_ = 0;   // how much of pending_ has gone since
  bool data_pending_ = false;   // pending_ holds the rest of a data write (reported when it is out)
  bool waiting_ = false;        // an async_wait for writability is outstanding
  bool close_sent_ = false;     // Beast queued a close frame: no data frame may follow it
  error_code failed_;           // the socket's write error, once there is one
  std::vector<std::function<void()>> flushed_;  // teardowns waiting for the bytes before them
  std::vector<iovec> iov_;      // one write's pieces, Beast's first
  UringSender* uring_ = nullptr;
  msghdr uring_message_{};      // the sendmsg in the ring: iov_ (stable until its answer)
  std::string uring_control_;   // Beast's bytes that went into it (control_ takes new ones meanwhile)
  bool uring_inflight_ = false;
  std::shared_ptr<void> uring_keep_;  // the owner, alive until the answer
  int uring_slot_ = -1;               // the socket's slot in the ring's file table (-1: none)
  bool uring_slot_asked_ = false;
  HotRange owner_hot_;
};

/// One io_uring per I/O thread: the sendmsgs of a wake run's writes go in one io_uring_enter.
/// Every send is non-blocking (MSG_DONTWAIT: the ring answers at once, EAGAIN included), so the
/// answers are read right after the submission; one that did not finish continues on the epoll
/// path. Writes outside a run go inline.
class UringSender {
 public:
  /// Null when the kernel refuses a ring (the caller stays on sendmsg).
  static std::unique_ptr<UringSender> create(unsigned entries = 4096);
  ~UringSender();
  UringSender(const UringSender&) = delete;
  UringSender& operator=(const UringSender&) = delete;

  /// `slot`: the socket's place in the ring's file table (register_file), or -1 to name `fd`.
  void queue(Wire* wire, int fd, int slot, msghdr* message);
  /// Puts `fd` in the ring's table of registered files, so that its sends skip the kernel's
  /// per-call file lookup; the slot, or -1 (the table is full, or the kernel has none). The table
  /// holds a reference to the socket: the wire gives the slot back (release_file) when it goes,
  /// from any thread. A shutdown reaches the peer at once either way; a close() alone would wait
  /// for the release, which follows it when the session ends.
  int register_file(int fd);
  void release_file(int slot);
  /// Sockets in the table now, and its size (0: the kernel gave none).
  size_t registered_files();
  size_t file_table_size() const { return file_slots_; }
  void begin_run() { in_run_ = true; }
  /// Inside a wake run (or answering one): writes join the ring; outside, they go inline.
  bool in_run() const { return in_run_ || draining_; }
  void end_run();

 private:
  UringSender() = default;
  void drain();
  static constexpr unsigned kFileSlots = 16384;  // registered sockets per ring, at most
  std::mutex files_mu_;                           // the table is given back from any thread
  std::vector<int> free_slots_;                   // guarded by files_mu_; empty: no table
  size_t file_slots_ = 0;                         // the table's size (0: none)
  static constexpr unsigned kAnswerBatch = 64;   // answers read out of the ring at once
  struct Ring;
  std::unique_ptr<Ring> ring_;
  bool in_run_ = false, draining_ = false;
  size_t queued_ = 0;
};

/// Beast's close ends in a teardown of the stream (found by argument-dependent lookup): the bytes
/// queued before it (the close frame, a last data frame) go out first, then the socket's own.
template <class TeardownHandler>
void async_teardown(boost::beast::role_type role, Wire& wire, TeardownHandler&& handler) {
  auto held = std::make_shared<std::decay_t<TeardownHandler>>(std::forward<TeardownHandler>(handler));
  wire.when_flushed([&wire, role, held] { boost::beast::websocket::async_teardown(role, wire.next_layer(), std::move(*held)); });
}

/// The synchronous teardown (Beast's blocking close; the session does not use it).
void teardown(boost::beast::role_type role, Wire& wire, boost::system::error_code& ec);

}  // namespace splatcast::server
