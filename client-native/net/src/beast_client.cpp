// HTTP requests and the WebSocket session client (Boost.Beast), each on its own I/O thread.
#include <boost/asio/connect.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <atomic>
#include <string_view>
#include <deque>
#include <thread>

#include "queue.h"
#include "splatcast/net/client.h"

namespace splatcast::net {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

core::ErrorCode error_code_of_http(int status) {
  switch (status) {
    case 400: return core::ErrorCode::kInvalidArgument;
    case 401: return core::ErrorCode::kUnauthenticated;
    case 403: return core::ErrorCode::kPermissionDenied;
    case 404: return core::ErrorCode::kNotFound;
    case 413:
    case 429: return core::ErrorCode::kLimit;
    case 503: return core::ErrorCode::kUnavailable;
    default: return core::ErrorCode::kNetwork;
  }
}

core::Result<HttpResponse> http_request(const std::string& host, uint16_t port, const std::string& method,
                                        const std::string& target,
                                        const std::vector<std::pair<std::string, std::string>>& headers,
                                        std::chrono::milliseconds timeout, size_t max_body) {
  asio::io_context io;
  beast::tcp_stream stream(io);
  beast::error_code ec;
  tcp::resolver resolver(io);
  const auto results = resolver.resolve(host, std::to_string(port), ec);
  if (ec) return core::make_error("http {}:{}: {}", host, port, ec.message());
  http::request<http::empty_body> req{http::string_to_verb(method), target, 11};
  req.set(http::field::host, host + ":" + std::to_string(port));
  req.set(http::field::user_agent, "splatcast-net");
  for (const auto& [name, value] : headers) req.set(name, value);
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(max_body);
  if (method == "HEAD") parser.skip(true);
  // One deadline for the whole exchange. The operations are asynchronous because a tcp_stream's
  // expiry only ends asynchronous ones: the synchronous connect/write/read this used waited
  // forever on a server that accepted and never answered.
  const char* step = "connect";
  stream.expires_after(timeout);
  stream.async_connect(results, [&](beast::error_code e, const tcp::endpoint&) {
    if ((ec = e)) return;
    step = "write";
    http::async_write(stream, req, [&](beast::error_code e2, size_t) {
      if ((ec = e2)) return;
      step = "read";
      http::async_read(stream, buffer, parser, [&](beast::error_code e3, size_t) { ec = e3; });
    });
  });
  io.run();
  if (ec == beast::error::timeout) {
    return core::make_error("http {} {}: no answer within {} ms ({})", method, target, timeout.count(), step);
  }
  if (ec && std::string_view(step) == "connect") return core::make_error("http {}:{}: connect: {}", host, port, ec.message());
  if (ec) return core::make_error("http {} {}: {}: {}", method, target, step, ec.message());
  auto res = parser.release();
  HttpResponse out;
  out.status = static_cast<int>(res.result_int());
  for (const auto& field : res) {
    std::string name(field.name_string());
    for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    out.headers[name] = std::string(field.value());
  }
  out.body = std::move(res.body());
  stream.socket().shutdown(tcp::socket::shutdown_both, ec);
  return out;
}

namespace {

class WsClient final : public SessionClient {
 public:
  explicit WsClient(const SessionOptions& options) : ws_(asio::make_strand(io_)), queue_(options.max_queued) {}

  ~WsClient() override {
    close();
    if (thread_.joinable()) thread_.join();
  }

  core::Status connect(const std::string& host, uint16_t port, const SessionOptions& options) {
    beast::error_code ec;
    tcp::resolver resolver(io_);
    const auto results = resolver.resolve(host, std::to_string(port), ec);
    if (ec) return core::make_error("websocket {}:{}: {}", host, port, ec.message());
    auto& socket = beast::get_lowest_layer(ws_);
    socket.expires_after(std::chrono::seconds(10));
    socket.connect(results, ec);
    if (ec) return core::make_error("websocket {}:{}: connect: {}", host, port, ec.message());
    if (options.receive_buffer_bytes > 0) {
      socket.socket().set_option(asio::socket_base::receive_buffer_size(options.receive_buffer_bytes), ec);
    }
    socket.socket().set_option(tcp::no_delay(true), ec);
    const std::string origin = options.origin;
    ws_.set_option(websocket::stream_base::decorator([origin](websocket::request_type& req) {
      req.set(http::field::user_agent, "splatcast-net");
      if (!origin.empty()) req.set(http::field::origin, origin);
    }));
    // Room names are [A-Za-z0-9_.-] and tokens base64url with dots: neither needs escaping.
    std::string target = "/v1/session";
    char sep = '?';
    if (!options.room.empty()) target += std::string(1, sep) + "room=" + options.room, sep = '&';
    if (!options.token.empty()) target += std::string(1, sep) + "token=" + options.token;
    websocket::response_type response;
    ws_.handshake(response, host + ":" + std::to_string(port), target, ec);
    if (ec) {
      std::string body = response.body();
      while (!body.empty() && body.back() == '\n') body.pop_back();
      const int status = static_cast<int>(response.result_int());
      return core::make_error(status == 0 ? core::ErrorCode::kNetwork : error_code_of_http(status), "websocket handshake refused: HTTP {} {}",
                              status, body.empty() ? ec.message() : body);
    }
    socket.expires_never();
    ws_.binary(true);
    ws_.read_message_max(64u << 20);
    read();
    thread_ = std::thread([this] { io_.run(); });
    return core::ok_status();
  }

  // This client unpacks batches (below), so its joins say so.
  core::Status send(const proto::ClientMessage& message) override {
    if (message.has_join() && !message.join().accept_batches()) {
      proto::ClientMessage m = message;
      m.mutable_join()->set_accept_batches(true);
      return send_raw(m.SerializeAsString(), false);
    }
    return send_raw(message.SerializeAsString(), false);
  }

  core::Status send_raw(std::string bytes, bool text) override {
    if (queue_.closed()) return core::make_error("websocket: closed ({})", queue_.reason());
    asio::post(ws_.get_executor(), [this, b = std::move(bytes), text]() mutable {
      writes_.push_back({std::move(b), text});
      if (writes_.size() == 1) write_next();
    });
    return core::ok_status();
  }

  std::optional<proto::ServerMessage> receive(std::chrono::milliseconds timeout, int64_t* arrival_us) override {
    return queue_.pop(timeout, arrival_us);
  }

  void set_reading(bool reading) override {
    asio::post(ws_.get_executor(), [this, reading] {
      const bool was = reading_;
      reading_ = reading;
      if (reading && !was && !read_pending_) read();
    });
  }

  bool closed() const override { return queue_.closed(); }
  std::string close_reason() const override { return queue_.reason(); }
  uint64_t bytes_received() const override { return bytes_received_.load(); }

  void close() override {
    if (closing_.exchange(true)) return;
    asio::post(ws_.get_executor(), [this] {
      work_.reset();
      if (queue_.closed()) {
        io_.stop();
        return;
      }
      // A peer that never answers the close: the I/O thread stops anyway.
      close_timer_.expires_after(std::chrono::seconds(2));
      close_timer_.async_wait([this](beast::error_code) { io_.stop(); });
      ws_.async_close(websocket::close_code::normal, [this](beast::error_code) {
        queue_.close("closed by this client");
        io_.stop();
      });
    });
  }

 private:
  void read() {
    if (!reading_) return;
    read_pending_ = true;
    ws_.async_read(buffer_, [this](beast::error_code ec, size_t n) {
      read_pending_ = false;
      if (ec) {
        std::string reason = ec.message();
        if (ec == websocket::error::closed) {
          reason = fmt::format("closed by the server (code {}: {})", static_cast<int>(ws_.reason().code),
                               std::string(ws_.reason().reason.c_str()));
        }
        queue_.close(reason);
        work_.reset();
        return;
      }
      bytes_received_ += n;
      proto::ServerMessage m;
      const auto data = buffer_.cdata();
      if (m.ParseFromArray(data.data(), static_cast<int>(data.size()))) {
        if (m.has_batch()) {
          for (auto& inner : *m.mutable_batch()->mutable_messages()) queue_.push(std::move(inner));
        } else {
          queue_.push(std::move(m));
        }
      }
      buffer_.consume(buffer_.size());
      read();
    });
  }

  void write_next() {
    auto& front = writes_.front();
    ws_.text(front.second);
    ws_.async_write(asio::buffer(front.first), [this](beast::error_code ec, size_t) {
      writes_.pop_front();
      if (ec) {
        queue_.close("write failed: " + ec.message());
        return;
      }
      if (!writes_.empty()) write_next();
    });
  }

  asio::io_context io_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::deque<std::pair<std::string, bool>> writes_;
  MessageQueue queue_;
  std::thread thread_;
  bool reading_ = true, read_pending_ = false;
  std::atomic<bool> closing_{false};
  std::atomic<uint64_t> bytes_received_{0};
  asio::steady_timer close_timer_{io_};
  // Keeps the I/O thread alive while reading is paused and nothing else is pending.
  asio::executor_work_guard<asio::io_context::executor_type> work_{io_.get_executor()};
};

}  // namespace

core::Result<std::unique_ptr<SessionClient>> connect_websocket(const std::string& host, uint16_t port,
                                                               const SessionOptions& options) {
  auto client = std::make_unique<WsClient>(options);
  if (auto s = client->connect(host, port, options); !s) return s.error();
  return std::unique_ptr<SessionClient>(std::move(client));
}

}  // namespace splatcast::net
