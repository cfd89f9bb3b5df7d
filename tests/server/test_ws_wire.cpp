// The WebSocket session's own data-frame writer (ws_wire.h) against Beast's client: headers of
// every length class, gathered payloads, a write the socket cannot take at once, Beast's control
// frames between data frames, and the close handshake through the wire.
#include <gtest/gtest.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include <atomic>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "splatcast/server/ws_wire.h"

#include "server/counting_new.h"

namespace splatcast::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

std::vector<uint8_t> header(uint64_t n) {
  uint8_t out[10];
  const size_t k = ws_binary_header(n, out);
  return {out, out + k};
}

TEST(WsWire, HeadersFollowRfc6455ForEachLengthClass) {
  EXPECT_EQ(header(0), (std::vector<uint8_t>{0x82, 0x00}));
  EXPECT_EQ(header(125), (std::vector<uint8_t>{0x82, 125}));
  EXPECT_EQ(header(126), (std::vector<uint8_t>{0x82, 126, 0x00, 126}));
  EXPECT_EQ(header(65535), (std::vector<uint8_t>{0x82, 126, 0xff, 0xff}));
  EXPECT_EQ(header(65536), (std::vector<uint8_t>{0x82, 127, 0, 0, 0, 0, 0, 1, 0, 0}));
  EXPECT_EQ(header(0x0102030405ull), (std::vector<uint8_t>{0x82, 127, 0, 0, 0, 0x01, 0x02, 0x03, 0x04, 0x05}));
}

std::string payload(size_t n, char seed) {
  std::string s(n, '\0');
  for (size_t i = 0; i < n; ++i) s[i] = static_cast<char>(seed + 31 * i + (i >> 8));
  return s;
}

// A server session in miniature: Beast accepts on a Wire, the test writes frames through it.
class Session final : public WireOwner, public std::enable_shared_from_this<Session> {
 public:
  explicit Session(tcp::socket&& socket) : ws(std::move(socket), static_cast<WireOwner&>(*this)) {}

  // Writes `message` as one binary frame gathered from `parts` pieces. The header is a member:
  // what the pieces point to must outlive a write that waits (with the ring, every write does).
  Wire::Sent send(const std::string& message, size_t parts) {
    const size_t k = ws_binary_header(message.size(), head);
    std::vector<iovec> pieces{{head, k}};
    const size_t step = (message.size() + parts - 1) / parts;
    for (size_t at = 0; at < message.size(); at += step) {
      pieces.push_back(iovec{const_cast<char*>(message.data() + at), std::min(step, message.size() - at)});
    }
    boost::system::error_code ec;
    const auto sent = ws.next_layer().write(pieces, ec);
    last_error = ec;
    return sent;
  }

  void on_wire_written(boost::system::error_code ec) override {
    ++waited_writes;
    last_error = ec;
    if (then) {
      auto next = std::move(then);
      then = nullptr;
      next();
    }
  }
  std::shared_ptr<void> wire_keepalive() override { return shared_from_this(); }

  websocket::stream<Wire> ws;
  uint8_t head[10] = {};
  int waited_writes = 0;
  boost::system::error_code last_error;
  std::function<void()> then;  // what to do once a waiting write is out
};

void gathered_frames_reach_beasts_client(bool ring) {
  const auto sender = ring ? UringSender::create(64) : nullptr;
  if (ring && !sender) GTEST_SKIP() << "the kernel refuses an io_uring";
  asio::io_context io;
  tcp::acceptor acceptor(io, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  const auto port = acceptor.local_endpoint().port();

  const std::vector<std::string> messages = {payload(5, 'a'), payload(300, 'b'), payload(70000, 'c'),
                                             payload(3 << 20, 'd'), payload(1, 'e')};
  // The client: Beast's own, on its own thread; it reads slowly at first so that the large frame
  // cannot all go into the server's socket at once.
  std::promise<std::vector<std::string>> received;
  std::atomic<int> pongs{0};
  std::thread client([&] {
    std::vector<std::string> got;
    try {
      asio::io_context cio;
      websocket::stream<tcp::socket> c(cio);
      c.next_layer().open(tcp::v4());
      c.next_layer().set_option(asio::socket_base::receive_buffer_size(4096));
      c.next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
      c.handshake("127.0.0.1", "/");
      c.control_callback([&](websocket::frame_type kind, beast::string_view) {
        if (kind == websocket::frame_type::ping) ++pongs;
      });
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      for (size_t i = 0; i < 5; ++i) {
        beast::flat_buffer b;
        c.read(b);
        EXPECT_TRUE(c.got_binary());
        got.push_back(beast::buffers_to_string(b.data()));
      }
      beast::flat_buffer b;
      boost::system::error_code ec;
      c.read(b, ec);  // the server's close: answered by Beast, then the read ends
      EXPECT_EQ(ec, websocket::error::closed) << ec.message();
      EXPECT_EQ(c.reason().code, websocket::close_code::normal);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "client: " << e.what();
    }
    received.set_value(std::move(got));
  });

  std::shared_ptr<Session> session;
  std::vector<Wire::Sent> outcomes;
  bool closed = false;
  std::function<void(size_t)> steps;
  acceptor.async_accept([&](boost::system::error_code ec, tcp::socket socket) {
    ASSERT_FALSE(ec) << ec.message();
    socket.set_option(asio::socket_base::send_buffer_size(4096));
    session = std::make_shared<Session>(std::move(socket));
    session->ws.next_layer().use_uring(sender.get());
    session->ws.binary(true);
    session->ws.async_accept([&](beast::error_code aec) {
      ASSERT_FALSE(aec) << aec.message();
      // Each message once the previous one is out; Beast's ping after the third, while that one
      // (70 KB through a 4 KB buffer) may still be waiting: it must go between frames.
      steps = [&](size_t i) {
        if (i == messages.size()) {
          session->ws.async_close(websocket::close_code::normal, [&](beast::error_code cec) {
            EXPECT_FALSE(cec) << cec.message();
            closed = true;
          });
          return;
        }
        // With the ring, a write waits for the run's end, as in the fan-out's wake runs.
        if (sender) sender->begin_run();
        outcomes.push_back(session->send(messages[i], i + 1));
        if (i == 2) session->ws.async_ping({}, [](beast::error_code) {});
        if (outcomes.back() == Wire::Sent::kWaiting) {
          session->then = [&steps, i] { steps(i + 1); };
          if (sender) sender->end_run();
        } else {
          if (sender) sender->end_run();
          steps(i + 1);
        }
      };
      steps(0);
    });
  });
  io.run_for(std::chrono::seconds(30));
  client.join();
  const auto got = received.get_future().get();

  ASSERT_EQ(got.size(), messages.size());
  for (size_t i = 0; i < messages.size(); ++i) EXPECT_TRUE(got[i] == messages[i]) << "message " << i << " differs";
  EXPECT_EQ(pongs.load(), 1);
  EXPECT_TRUE(closed);
  // A 3 MB frame through a 4 KB send buffer waits for the socket; the small first ones do not.
  ASSERT_EQ(outcomes.size(), 5u);
  EXPECT_EQ(outcomes[0], ring ? Wire::Sent::kWaiting : Wire::Sent::kDone);
  EXPECT_EQ(outcomes[3], Wire::Sent::kWaiting);
  EXPECT_GE(session->waited_writes, 1);
  EXPECT_FALSE(session->last_error) << session->last_error.message();
  // After the close frame no data frame may follow.
  boost::system::error_code ec;
  const iovec none{nullptr, 0};
  EXPECT_EQ(session->ws.next_layer().write(std::span(&none, 1), ec), Wire::Sent::kFailed);
  if (ring) {
    // The ring's sends named the socket by its slot in the ring's file table (kernels before 5.19
    // have none: 0); the session gives the slot back when it goes.
    EXPECT_EQ(sender->registered_files(), sender->file_table_size() > 0 ? 1u : 0u);
    session.reset();
    EXPECT_EQ(sender->registered_files(), 0u);
  }
}

TEST(WsWire, BeastsClientReadsGatheredFramesBetweenBeastsOwnControlFrames) { gathered_frames_reach_beasts_client(false); }
TEST(WsWire, BeastsClientReadsFramesSentThroughTheRing) { gathered_frames_reach_beasts_client(true); }

// The fan-out's write of one shared frame to one viewer: a header on the stack, the frame's bytes
// where the hub encoded them, one sendmsg — no allocation and no copy, with the ring or without.
void writes_allocate_nothing(bool ring) {
  if (!SPLATCAST_COUNTS_ALLOCATIONS) GTEST_SKIP() << "the sanitizer build has its own operator new";
  const auto sender = ring ? UringSender::create(64) : nullptr;
  if (ring && !sender) GTEST_SKIP() << "the kernel refuses an io_uring";
  asio::io_context io;
  tcp::acceptor acceptor(io, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  const auto port = acceptor.local_endpoint().port();
  constexpr int kChunks = 10, kPerChunk = 100;
  std::atomic<int> read{0};
  std::thread client([&] {
    try {
      asio::io_context cio;
      websocket::stream<tcp::socket> c(cio);
      c.next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
      c.handshake("127.0.0.1", "/");
      for (int i = 0; i < kChunks * kPerChunk; ++i) {
        beast::flat_buffer b;
        c.read(b);
        ++read;
      }
    } catch (const std::exception& e) {
      ADD_FAILURE() << "client: " << e.what();
    }
  });
  tcp::socket socket = acceptor.accept();
  auto session = std::make_shared<Session>(std::move(socket));
  session->ws.next_layer().use_uring(sender.get());
  bool accepted = false;
  session->ws.async_accept([&](beast::error_code ec) {
    EXPECT_FALSE(ec) << ec.message();
    accepted = true;
  });
  while (!accepted && io.run_one() > 0) {
  }
  ASSERT_TRUE(accepted);
  const std::string frame = payload(190, 'f');  // a pose frame's size
  int waits = 0;
  uint64_t allocations = 0;
  for (int chunk = 0; chunk < kChunks; ++chunk) {
    t_allocations = 0;
    t_counting = chunk > 0;  // the first chunk warms up what is kept between writes
    if (sender) sender->begin_run();
    for (int i = 0; i < kPerChunk; ++i) {
      uint8_t head[10];
      const size_t k = ws_binary_header(frame.size(), head);
      const iovec pieces[2] = {{head, k}, {const_cast<char*>(frame.data()), frame.size()}};
      boost::system::error_code ec;
      const auto sent = session->ws.next_layer().write(pieces, ec);
      ASSERT_NE(sent, Wire::Sent::kFailed) << ec.message();
      if (sent == Wire::Sent::kWaiting) {
        if (sender) {
          sender->end_run();  // the ring answers: the write is out
          sender->begin_run();
        } else {
          ++waits;
          io.restart();
          while (session->ws.next_layer().writing()) io.run_one();
        }
      }
    }
    if (sender) sender->end_run();
    t_counting = false;
    allocations += t_allocations;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (read.load() < (chunk + 1) * kPerChunk && std::chrono::steady_clock::now() < until) std::this_thread::yield();
  }
  client.join();
  EXPECT_EQ(read.load(), kChunks * kPerChunk);
  EXPECT_EQ(waits, 0) << "the socket took every write at once (no copy path)";
  EXPECT_EQ(allocations, 0u) << "over " << (kChunks - 1) * kPerChunk << " writes";
}

TEST(WsWire, AFrameWrittenInlineAllocatesNothing) { writes_allocate_nothing(false); }
TEST(WsWire, AFrameWrittenThroughTheRingAllocatesNothing) { writes_allocate_nothing(true); }

}  // namespace
}  // namespace splatcast::server
