// The WebSocket session: Beast's handshake, reads, control frames and close; writes of what the
// hub queued in the connection's outbox, one message or a batch (ServerMessage.batch) at a time,
// framed here and gathered from the shared encoded bytes (ws_wire.h); read checks as pings; the
// slow-consumer close (DESIGN.md §7).
#include "ws_session.h"

#include <spdlog/spdlog.h>

#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include <array>
#include <charconv>
#include <span>

#include "splatcast/server/tcp_probe.h"
#include "splatcast/server/ws_wire.h"

namespace splatcast::server {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {

// A batch (ServerMessage.batch) carries at most this much: what is due at one wake, bounded.
constexpr size_t kMaxBatchMessages = 64;
// A read check unanswered this long holds the session's writes until it is answered (pump): a
// peer reading on a link with a round trip under it never waits.
constexpr auto kHoldAfter = std::chrono::milliseconds(250);
// After a hold the session checks its peer itself, at most this often (the hub's checks come once
// every quarter of the slow timeout), until a whole kSlowModeFor has passed without one.
constexpr auto kSlowModeCheckEvery = std::chrono::milliseconds(125);
constexpr auto kSlowModeFor = std::chrono::seconds(2);
constexpr size_t kMaxBatchBytes = 16 * 1024;


class WsSession final : public Connection, private WireOwner {
 public:
  WsSession(tcp::socket&& socket, Hub& hub, const WsSessionOptions& options, std::shared_ptr<WakeGroup> group,
            std::optional<TokenClaims> claims, std::string peer)
      : Connection("websocket", std::move(peer), std::move(claims), hub.limits()),
        hub_(hub),
        options_(options),
        ws_(std::move(socket), static_cast<WireOwner&>(*this)) {
    set_wake_group(std::move(group));
    const auto own = reinterpret_cast<uintptr_t>(static_cast<Connection*>(this)) + sizeof(Connection);
    const HotRange session{reinterpret_cast<const void*>(own), reinterpret_cast<uintptr_t>(&buffer_) - own};
    set_hot(2, session.begin, session.bytes);
    set_hot(3, &ws_.next_layer(), sizeof(Wire));
    ws_.next_layer().set_owner_hot(session);
  }

  void run(http::request<http::string_body> request) {
    auto& socket = beast::get_lowest_layer(ws_);
    boost::system::error_code ec;
    socket.set_option(tcp::no_delay(true), ec);  // small frames must not wait for Nagle
    if (options_.send_buffer_bytes > 0) {
      socket.set_option(asio::socket_base::send_buffer_size(options_.send_buffer_bytes), ec);
    }
    websocket::stream_base::timeout timeout{};
    timeout.handshake_timeout = std::chrono::seconds(10);
    timeout.idle_timeout = options_.idle_timeout;
    timeout.keep_alive_pings = true;
    ws_.set_option(timeout);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "splatcast-server"); }));
    ws_.read_message_max(options_.max_frame_bytes);
    ws_.auto_fragment(false);
    ws_.binary(true);
    // Beast answers pings by itself; each one is charged to the message rate here, and a flood
    // past it ends the connection (a ping cannot be refused one by one). Runs inside a read,
    // which holds the session alive, so `this` is safe.
    // A pong answering our read check (payload "sc:" + its sequence) confirms the peer read all
    // that was written before that ping.
    ws_.control_callback([this](websocket::frame_type kind, beast::string_view payload) {
      if (kind == websocket::frame_type::ping) {
        hub_.on_control_frame(self());
      } else if (kind == websocket::frame_type::pong && payload.substr(0, 3) == "sc:") {
        uint64_t sequence = 0;
        const auto digits = payload.substr(3);
        if (std::from_chars(digits.data(), digits.data() + digits.size(), sequence).ec == std::errc() &&
            read_probe().answered(sequence)) {
          check_out_ = false;
          if (holding_writes()) {  // caught up: the newest frames go out (from the read's handler, not inside it)
            set_holding_writes(false);
            asio::post(ws_.get_executor(), [self = self()] { self->pump(); });
          }
        }
      }
    });
    ws_.async_accept(request, [self = self()](beast::error_code error) { self->on_accept(error); });
  }

  void use_uring(UringSender* sender) { ws_.next_layer().use_uring(sender); }

  // Control messages and closes; frames come through wake_here().
  void wake() override {
    asio::post(ws_.get_executor(), [self = self()] { self->pump(); });
  }

  // The fan-out's wake, on this session's own thread (its context's wake group): no post.
  void wake_here() override { pump(); }

  void abort() override {
    asio::post(ws_.get_executor(), [self = self()] {
      boost::system::error_code ec;
      beast::get_lowest_layer(self->ws_).shutdown(tcp::socket::shutdown_both, ec);
      beast::get_lowest_layer(self->ws_).close(ec);
    });
  }

  // A read check is a WebSocket ping: browsers and every WebSocket library answer it as they
  // read up to it. The session starts its checks itself as it writes, and the ping goes out in
  // the same write as the frames before it (pump); this is the sweep's check of a session that
  // has written nothing since its last write fell due for confirmation: it goes out alone.
  void send_read_check(uint64_t sequence) override {
    asio::post(ws_.get_executor(), [self = self(), sequence] { self->start_read_check(sequence); });
  }

  bool checks_as_it_writes() const override { return true; }

 private:
  std::shared_ptr<WsSession> self() { return std::static_pointer_cast<WsSession>(shared_from_this()); }

  void start_read_check(uint64_t sequence) {
    if (finished_ || closing_ || !opened_) {
      read_probe().withdraw(sequence);
      return;
    }
    ping_due_ = sequence;
    ping_alone_ = true;  // nothing may be due to carry it
    pump();
  }

  // How often this session checks its peer: the hub's interval, or kSlowModeCheckEvery for
  // kSlowModeFor after a hold — between the hub's checks a held peer would otherwise be written
  // at full rate again and fall behind by that much before the next hold, so its oldest
  // unconfirmed write would age towards the slow-consumer bound while it is in fact reading.
  Clock::duration check_every(Clock::time_point now) const {
    const bool slow_mode = last_hold_ != Clock::time_point{} && now - last_hold_ <= kSlowModeFor;
    return slow_mode ? Clock::duration(kSlowModeCheckEvery) : hub_.read_check_interval();
  }

  // Appends the due read check to pieces_: a ping frame (server frames are unmasked: FIN|ping,
  // the payload's length, "sc:" and the sequence), behind the frames of the same write.
  void add_ping(Clock::time_point now) {
    char* payload = ping_frame_.data() + 2;
    const size_t size = static_cast<size_t>(fmt::format_to(payload, "sc:{}", *ping_due_) - payload);  // ≤ 23 bytes
    ping_frame_[0] = static_cast<char>(0x89);
    ping_frame_[1] = static_cast<char>(size);
    pieces_.push_back(iovec{ping_frame_.data(), 2 + size});
    ping_due_.reset();
    ping_alone_ = false;
    hub_.metrics().read_checks.fetch_add(1, std::memory_order_relaxed);
    check_out_ = true;
    check_sent_ = now;
  }

  void on_accept(beast::error_code ec) {
    if (ec) {
      spdlog::info("websocket {}: handshake failed: {}", peer(), ec.message());
      return;
    }
    opened_ = true;
    read_probe().enable();
    hub_.metrics().ws_connections.fetch_add(1);
    hub_.on_open(self());
    spdlog::debug("websocket {}: connected", peer());
    read();
    pump();
  }

  void read() {
    ws_.async_read(buffer_, [self = self()](beast::error_code ec, size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec) {
      if (ec == beast::error::timeout && opened_) hub_.on_idle_timeout(self());
      finish(ec == websocket::error::closed ? "closed by the client" : ec.message());
      return;
    }
    if (closing_) {  // the Disconnect is out: nothing more is taken from this peer
      buffer_.consume(buffer_.size());
      read();
      return;
    }
    if (!ws_.got_binary()) {
      hub_.metrics().messages_refused.fetch_add(1);
      proto::ServerMessage m;
      m.mutable_error()->set_code(proto::ERROR_BAD_MESSAGE);
      m.mutable_error()->set_message("text frames are not accepted: send each ClientMessage as one binary frame");
      if (outbox().push_control(encode(std::move(m))) == Outbox::Push::kQueued) pump();
    } else {
      const auto data = buffer_.cdata();
      hub_.on_bytes(self(), std::span(static_cast<const std::byte*>(data.data()), data.size()));
    }
    buffer_.consume(buffer_.size());
    read();
  }

  // Writes what is due, as long as the socket takes it inline; returns when the outbox is empty,
  // a write waits for the socket (on_wire_written resumes), or the session ends.
  void pump() {
    while (true) {
      if (writing_ || closing_ || finished_ || !opened_) return;
      if (check_out_ && !outbox().final_queued() && Clock::now() - check_sent_ > kHoldAfter) {
        // The peer has not read up to the read check for kHoldAfter: what it has not read yet is
        // at least that old. Writing more would only lengthen the queue in the kernels' buffers,
        // where latest-wins cannot reach it (a peer reading slower than its frames come would
        // fall further behind until the slow-consumer rule cut it). So nothing is written until it
        // answers: its frames wait in the outbox, where each stream keeps only its newest, and it
        // then reads those. A peer that stopped reading is still cut by the sweep (its Disconnect
        // does not wait).
        if (!holding_writes()) hub_.metrics().slow_reader_holds.fetch_add(1, std::memory_order_relaxed);
        set_holding_writes(true);
        last_hold_ = Clock::now();
        return;
      }
      if (coalescing_) {
        // A Disconnect does not wait for the window: ending the wait pumps now.
        if (outbox().final_queued()) coalesce_timer_.cancel();
        return;
      }
      if (options_.coalesce.count() > 0 && accepts_batches() && !outbox().empty() && !outbox().final_queued()) {
        // Inside the window since the last write began: wait for its end, then send all that is due.
        const auto now = Clock::now(), ready = last_write_ + options_.coalesce;
        if (now < ready) {
          coalescing_ = true;
          coalesce_timer_.expires_at(ready);
          coalesce_timer_.async_wait([self = self()](beast::error_code) {
            self->coalescing_ = false;
            self->pump();
          });
          return;
        }
      }
      const auto now = Clock::now();
      if (accepts_batches()) {
        outbox().pop_batch(now, kMaxBatchMessages, kMaxBatchBytes, batch_);
      } else {
        batch_.clear();
        if (auto m = outbox().pop(now)) batch_.push_back(std::move(m));
      }
      if (!batch_.empty()) {
        last_write_ = now;
        read_probe().on_write(now);
        // A check due now goes in this write, behind its frames: its answer confirms them too.
        if (!ping_due_ && !check_out_) ping_due_ = read_probe().start(now, check_every(now));
        frame_pieces();
        if (ping_due_ && !batch_.back()->message.has_disconnect()) add_ping(now);
      } else if (ping_due_ && ping_alone_) {
        pieces_.clear();
        add_ping(now);
        hub_.metrics().read_checks_alone.fetch_add(1, std::memory_order_relaxed);
      } else {
        return;
      }
      boost::system::error_code ec;
      switch (ws_.next_layer().write(pieces_, ec)) {
        case Wire::Sent::kDone:
          if (!written_ok({})) return;
          break;
        case Wire::Sent::kWaiting:
          writing_ = true;
          return;
        case Wire::Sent::kFailed:
          written_ok(ec);
          return;
      }
    }
  }

  // The WebSocket frame of batch_: one message as its encoded bytes, or several as one
  // ServerMessage{batch (9): ServerBatch{messages (1): each}} — every message's encoded bytes as
  // they are, behind its tag and length: no re-encoding, no copy, one WebSocket message. The
  // headers go to prefix_ (room for a full batch: 10 + 11 + 64 × 11 bytes); the pieces point into
  // it and into the shared messages, which batch_ holds until the write is done.
  void frame_pieces() {
    pieces_.clear();
    size_t used = 0;
    auto piece = [&](const void* data, size_t size) { pieces_.push_back(iovec{const_cast<void*>(data), size}); };
    if (batch_.size() == 1 && !batch_.front()->ws_frame.empty()) {  // framed once by the hub for every viewer
      const std::string& frame = batch_.front()->ws_frame;
      piece(frame.data(), frame.size());
      return;
    }
    if (batch_.size() == 1) {
      const std::string& bytes = batch_.front()->bytes;
      used = ws_binary_header(bytes.size(), prefix_.data());
      piece(prefix_.data(), used);
      piece(bytes.data(), bytes.size());
      return;
    }
    size_t inner = 0;
    for (const auto& m : batch_) inner += 1 + varint_size(m->bytes.size()) + m->bytes.size();
    uint8_t envelope[11];
    size_t envelope_size = 0;
    envelope[envelope_size++] = 0x4a;
    envelope_size += put_varint(inner, envelope + envelope_size);
    used = ws_binary_header(envelope_size + inner, prefix_.data());
    std::copy(envelope, envelope + envelope_size, prefix_.data() + used);
    used += envelope_size;
    size_t start = 0;  // where the current run of prefix bytes began
    for (const auto& m : batch_) {
      prefix_[used++] = 0x0a;
      used += put_varint(m->bytes.size(), prefix_.data() + used);
      piece(prefix_.data() + start, used - start);
      piece(m->bytes.data(), m->bytes.size());
      start = used;
    }
    hub_.metrics().batched_writes.fetch_add(1, std::memory_order_relaxed);
    hub_.metrics().batched_messages.fetch_add(batch_.size(), std::memory_order_relaxed);
  }

  // A write that waited for the socket is done.
  void on_wire_written(boost::system::error_code ec) override {
    writing_ = false;
    if (written_ok(ec)) pump();
  }

  std::shared_ptr<void> wire_keepalive() override { return shared_from_this(); }

  // Accounts for the write of batch_; false when the session writes no more (an error, or the
  // Disconnect went out).
  bool written_ok(boost::system::error_code ec) {
    if (ec) {
      outbox().completed();
      batch_.clear();
      if (ec == websocket::error::closed) {
        // Beast sent a close frame (a protocol error by the peer, or its close answered): nothing
        // may follow it, and the read loop, which Beast ends, says why the session ended.
        closing_ = true;
        return false;
      }
      finish(ec.message());
      return false;
    }
    if (batch_.empty()) return true;  // a read check alone
    for (const auto& m : batch_) written(*m, hub_.metrics());
    probe_unread();
    const SharedMessage last = batch_.back();
    batch_.clear();
    if (last->message.has_disconnect()) {
      const auto& d = last->message.disconnect();
      closing_ = true;
      if (d.reason() == proto::DISCONNECT_SLOW_CONSUMER) {
        // No close handshake with a peer that does not read: the Disconnect is in the socket's
        // buffer, and a shutdown sends it before the FIN. What the peer still sends is read and
        // dropped for a moment (closing with unread input would reset the connection and lose
        // the Disconnect), then the socket closes.
        boost::system::error_code ignored;
        beast::get_lowest_layer(ws_).shutdown(tcp::socket::shutdown_send, ignored);
        linger_.expires_after(std::chrono::seconds(2));
        linger_.async_wait([self = self()](beast::error_code) {
          boost::system::error_code e;
          beast::get_lowest_layer(self->ws_).close(e);
        });
        return false;
      }
      const auto code = d.reason() == proto::DISCONNECT_SHUTTING_DOWN ? websocket::close_code::going_away
                                                                       : websocket::close_code::try_again_later;
      close_reason_ = websocket::close_reason(code, d.message().substr(0, 120));
      start_close();
      return false;
    }
    return true;
  }

  // The close handshake, given a second: a peer that does not read never answers it.
  void start_close() {
    ws_.async_close(close_reason_, [self = self()](beast::error_code) { /* the read loop ends the session */ });
    linger_.expires_after(std::chrono::seconds(1));
    linger_.async_wait([self = self()](beast::error_code ec) {
      if (ec || self->finished_) return;
      boost::system::error_code e;
      beast::get_lowest_layer(self->ws_).close(e);
    });
  }

  // How much the peer leaves unread: what its shrunken receive window holds, plus what our
  // kernel has not sent or had acknowledged. Sampled after a write, at most every 250 ms.
  void probe_unread() {
    const auto now = Clock::now();
    if (now - last_probe_ < std::chrono::milliseconds(250)) return;
    last_probe_ = now;
    const auto tcp = tcp_send_state(beast::get_lowest_layer(ws_).native_handle());
    if (!tcp) return;
    max_window_ = std::max(max_window_, tcp->peer_window);
    const uint64_t unread = (max_window_ - tcp->peer_window) + tcp->not_sent + tcp->unacked;
    hub_.on_unread_bytes(self(), static_cast<size_t>(unread), now);
  }

  void finish(const std::string& why) {
    if (finished_) return;
    finished_ = true;
    if (opened_) {
      hub_.metrics().ws_connections.fetch_sub(1);
      hub_.on_close(self(), why);
      spdlog::debug("websocket {}: disconnected ({})", peer(), why);
    }
  }

  // What a wake and its write touch first (from here to buffer_: Connection::hot() range 2).
  Hub& hub_;
  const WsSessionOptions options_;
  websocket::stream<Wire> ws_;
  std::vector<SharedMessage> batch_;  // the write in flight: one message, or a batch of them
  std::vector<iovec> pieces_;         // its frame: headers and the shared messages' bytes
  bool opened_ = false, writing_ = false, closing_ = false, finished_ = false;
  std::optional<uint64_t> ping_due_;                    // a read check to send in the next write
  bool ping_alone_ = false;                             // ... even with nothing else to write (the sweep's)
  bool check_out_ = false;                              // a read check waits for its answer, since check_sent_
  bool coalescing_ = false;                             // waiting for the window's end
  Clock::time_point check_sent_{};
  Clock::time_point last_hold_{};                       // when the last hold began
  Clock::time_point last_write_{};                      // when the last write began
  Clock::time_point last_probe_{};
  uint64_t max_window_ = 0;  // the largest receive window the peer advertised
  // The rest.
  beast::flat_buffer buffer_;
  std::array<uint8_t, 10 + 11 + kMaxBatchMessages * 11> prefix_{};  // the headers
  std::array<char, 2 + 32> ping_frame_{};                           // a read check's frame, written with the write's pieces
  websocket::close_reason close_reason_;
  asio::steady_timer linger_{ws_.get_executor()};
  asio::steady_timer coalesce_timer_{ws_.get_executor()};  // the coalescing window's end
};

}  // namespace

namespace {

class ContextWakeGroup final : public WakeGroup {
 public:
  ContextWakeGroup(asio::io_context& context, bool send_ring, std::chrono::microseconds window)
      : context_(context), window_(window), timer_(context) {
    if (send_ring) sender_ = UringSender::create();
  }
  UringSender* sender() const { return sender_.get(); }
  bool windowed() const override { return window_.count() > 0; }

 protected:
  // Called once per run (the first wake since the last): the window's timer is armed on the
  // group's thread, so only that thread touches it.
  void schedule() override {
    asio::post(context_, [self = std::static_pointer_cast<ContextWakeGroup>(shared_from_this())] {
      if (self->window_.count() == 0) {
        self->run_writes();
        return;
      }
      self->timer_.expires_after(self->window_);
      self->timer_.async_wait([self](boost::system::error_code) { self->run_writes(); });
    });
  }

 private:
  void run_writes() {
    if (sender_) sender_->begin_run();
    run();
    if (sender_) sender_->end_run();
  }

  asio::io_context& context_;
  const std::chrono::microseconds window_;
  asio::steady_timer timer_;
  std::unique_ptr<UringSender> sender_;
};

}  // namespace

std::shared_ptr<WakeGroup> make_wake_group(asio::io_context& context, bool send_ring, std::chrono::microseconds window) {
  return std::make_shared<ContextWakeGroup>(context, send_ring, window);
}

bool has_send_ring(const WakeGroup& group) {
  const auto* g = dynamic_cast<const ContextWakeGroup*>(&group);
  return g && g->sender();
}

void start_ws_session(tcp::socket&& socket, Hub& hub, const WsSessionOptions& options, std::shared_ptr<WakeGroup> group,
                      std::optional<TokenClaims> claims, std::string peer, http::request<http::string_body> request) {
  UringSender* sender = nullptr;
  if (auto* g = dynamic_cast<ContextWakeGroup*>(group.get())) sender = g->sender();
  auto session = std::make_shared<WsSession>(std::move(socket), hub, options, std::move(group), std::move(claims), std::move(peer));
  session->use_uring(sender);
  session->run(std::move(request));
}

}  // namespace splatcast::server
