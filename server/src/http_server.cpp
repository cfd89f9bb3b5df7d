// The Beast side of the server: accept loop and HTTP request handling (static files, models,
// recordings, metrics); WebSocket upgrades go to ws_session.cpp.
#include "splatcast/server/http_server.h"

#include <spdlog/spdlog.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket/rfc6455.hpp>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <list>

#include "splatcast/server/static_files.h"
#include "ws_session.h"

namespace splatcast::server {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {

constexpr size_t kMaxRequestHeaderBytes = 8 * 1024;
constexpr size_t kMaxRequestBodyBytes = 1024;
constexpr auto kHttpTimeout = std::chrono::seconds(30);

std::string_view mime_type(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".wgsl") return "text/plain; charset=utf-8";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".wasm") return "application/wasm";
  if (ext == ".ply" || ext == ".sca" || ext == ".bvh") return "application/octet-stream";
  return "application/octet-stream";
}

// The headers of a byte download (a model, a recording): ETag, ranges, readable cross-origin.
template <class Response>
void set_download_headers(Response& res, const std::string& etag, const char* cache_control, bool keep_alive) {
  res.set(http::field::server, "splatcast-server");
  res.set(http::field::content_type, "application/octet-stream");
  res.set(http::field::etag, etag);
  res.set(http::field::cache_control, cache_control);
  res.set(http::field::accept_ranges, "bytes");
  res.set(http::field::access_control_allow_origin, "*");
  res.set(http::field::access_control_expose_headers, "ETag, Content-Length, Content-Range");
  res.keep_alive(keep_alive);
}

// The value of `key` in a URL query string (no percent-decoding: tokens and room names need none).
std::string query_param(std::string_view target, std::string_view key) {
  const size_t q = target.find('?');
  if (q == std::string_view::npos) return {};
  std::string_view query = target.substr(q + 1);
  while (!query.empty()) {
    const size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const size_t eq = pair.find('=');
    if (pair.substr(0, eq) == key) return eq == std::string_view::npos ? std::string() : std::string(pair.substr(eq + 1));
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return {};
}

std::string_view path_of(std::string_view target) { return target.substr(0, target.find('?')); }

// Parses "bytes=a-b", "bytes=a-" and "bytes=-n" against a resource of `size` bytes. nullopt: not a
// single range we serve (the whole body is sent); {size, 0}: unsatisfiable.
std::optional<std::pair<uint64_t, uint64_t>> parse_range(std::string_view header, uint64_t size) {
  if (header.substr(0, 6) != "bytes=") return std::nullopt;
  std::string_view spec = header.substr(6);
  if (spec.find(',') != std::string_view::npos) return std::nullopt;
  const size_t dash = spec.find('-');
  if (dash == std::string_view::npos) return std::nullopt;
  auto number = [](std::string_view s, uint64_t& out) {
    if (s.empty() || s.size() > 19) return false;
    out = 0;
    for (char c : s) {
      if (c < '0' || c > '9') return false;
      out = out * 10 + static_cast<uint64_t>(c - '0');
    }
    return true;
  };
  uint64_t first = 0, last = 0;
  if (dash == 0) {  // suffix: the last n bytes
    uint64_t n = 0;
    if (!number(spec.substr(1), n)) return std::nullopt;
    if (n == 0 || size == 0) return std::make_pair(size, uint64_t{0});
    n = std::min(n, size);
    return std::make_pair(size - n, size - 1);
  }
  if (!number(spec.substr(0, dash), first)) return std::nullopt;
  if (dash + 1 == spec.size()) {
    last = size == 0 ? 0 : size - 1;
  } else if (!number(spec.substr(dash + 1), last) || last < first) {
    return std::nullopt;
  }
  if (first >= size) return std::make_pair(size, uint64_t{0});
  return std::make_pair(first, std::min(last, size - 1));
}

bool is_loopback_host(std::string_view host) {
  // host is "name" or "name:port", or "[v6]:port"
  if (!host.empty() && host[0] == '[') return host.substr(0, 5) == "[::1]";
  host = host.substr(0, host.find(':'));
  return host == "localhost" || host == "127.0.0.1";
}

}  // namespace

bool origin_allowed(std::string_view origin, std::string_view host, const std::vector<std::string>& allowed, bool open_mode) {
  if (origin.empty()) return true;  // not a browser
  for (const auto& a : allowed) {
    if (a == "*" || a == origin) return true;
  }
  const std::string same_http = "http://" + std::string(host), same_https = "https://" + std::string(host);
  if (origin == same_http || origin == same_https) return true;
  if (open_mode) {
    const size_t scheme = origin.find("://");
    if (scheme != std::string_view::npos && is_loopback_host(origin.substr(scheme + 3))) return true;
  }
  return false;
}

namespace {
class HttpSession;
}  // namespace

// The HTTP connections waiting for a request (no request in progress, not upgraded): what a peer
// can hold open without a token, so what is shed first when descriptors run short. Oldest first.
class IdleConnections {
 public:
  struct Entry {
    std::weak_ptr<HttpSession> session;
    Clock::time_point since;
    std::string peer;  // the peer's address, without the port
    bool shedding = false;  // picked by take_oldest(): no longer counted, not picked again
  };
  using Handle = std::list<Entry>::iterator;

  Handle add(std::weak_ptr<HttpSession> session, std::string peer) {
    std::lock_guard lock(mu_);
    ++per_peer_[peer];
    return list_.insert(list_.end(), Entry{std::move(session), Clock::now(), std::move(peer)});
  }
  void remove(Handle h) {
    std::lock_guard lock(mu_);
    if (h->shedding) {
      --shedding_;
    } else {
      uncount(h->peer);
    }
    list_.erase(h);
  }
  size_t size() const {
    std::lock_guard lock(mu_);
    return list_.size() - shedding_;
  }
  size_t of_peer(const std::string& peer) const {
    std::lock_guard lock(mu_);
    auto it = per_peer_.find(peer);
    return it == per_peer_.end() ? 0 : it->second;
  }
  /// Up to `n` of the oldest, idle at least `min_idle` (of `peer` only, when given), to be shed:
  /// from now on they are not counted nor picked again.
  std::vector<std::shared_ptr<HttpSession>> take_oldest(size_t n, std::chrono::milliseconds min_idle, const std::string* peer = nullptr) {
    std::vector<std::shared_ptr<HttpSession>> out;
    const auto before = Clock::now() - min_idle;
    std::lock_guard lock(mu_);
    for (auto& e : list_) {
      if (out.size() >= n || e.since > before) break;
      if (e.shedding || (peer && e.peer != *peer)) continue;
      if (auto s = e.session.lock()) {
        e.shedding = true;
        ++shedding_;
        uncount(e.peer);
        out.push_back(std::move(s));
      }
    }
    return out;
  }

 private:
  void uncount(const std::string& peer) {
    if (auto it = per_peer_.find(peer); it != per_peer_.end() && --it->second == 0) per_peer_.erase(it);
  }
  mutable std::mutex mu_;
  std::list<Entry> list_;
  std::map<std::string, size_t> per_peer_;
  size_t shedding_ = 0;
};

struct HttpServer::Impl {
  asio::io_context& io;
  Hub& hub;
  ServerState& state;
  HttpOptions options;
  std::optional<StaticFiles> static_files;  // the web root, canonical; none: static files answer 404
  tcp::acceptor acceptor;
  uint16_t port = 0;
  // Shared with the sessions, which may outlive this (their handlers die with the io_context).
  std::shared_ptr<IdleConnections> idle = std::make_shared<IdleConnections>();
  // Accept failures (out of descriptors): retried after a backoff, reported once a second.
  asio::steady_timer accept_retry;
  std::chrono::milliseconds accept_backoff{0};
  Clock::time_point last_accept_report{};
  uint64_t accept_errors_unreported = 0;
  uint64_t descriptor_limit = 0;  // RLIMIT_NOFILE's soft limit at start; 0: unlimited or unknown
  // Descriptors held in reserve (on /dev/null) and let go when accept runs out: the process keeps
  // a few for everything else it does meanwhile (its own pipes and eventfds, a sanitizer's checks)
  // while idle connections are shed; taken back before accept is tried again. Acceptor strand only.
  static constexpr size_t kSpareDescriptors = 8;
  std::vector<int> spare_descriptors;
  void hold_spare_descriptors() {
    while (spare_descriptors.size() < kSpareDescriptors) {
      const int fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
      if (fd < 0) break;
      spare_descriptors.push_back(fd);
    }
  }
  void release_spare_descriptors() {
    for (int fd : spare_descriptors) ::close(fd);
    spare_descriptors.clear();
  }
  ~Impl() { release_spare_descriptors(); }

  // Where connections go, round robin: one-thread I/O contexts and each one's wake group.
  std::vector<asio::io_context*> contexts;
  std::vector<std::shared_ptr<WakeGroup>> groups;
  size_t next_context = 0;  // acceptor strand only

  Impl(asio::io_context& context, Hub& h, ServerState& s, HttpOptions o)
      : io(context), hub(h), state(s), options(std::move(o)), acceptor(asio::make_strand(context)),
        accept_retry(acceptor.get_executor()) {
    contexts = options.session_contexts;
    if (contexts.empty()) contexts.push_back(&io);
    for (auto* c : contexts) groups.push_back(make_wake_group(*c, options.ws_send_ring, options.ws_fanout_window));
    const bool rings = std::all_of(groups.begin(), groups.end(), [](const auto& g) { return has_send_ring(*g); });
    if (options.ws_send_ring && !rings) {
      spdlog::warn("io_uring is not available here: WebSocket frames go out with one sendmsg each");
    } else {
      spdlog::info("WebSocket frames go out {}", rings ? "in one io_uring submission per I/O thread and wake" : "with one sendmsg each");
    }
  }
  void accept();
  void on_accepted(tcp::socket socket, const std::shared_ptr<WakeGroup>& group);
  void on_accept_error(const beast::error_code& ec);
  /// Closes up to `n` of the oldest idle HTTP connections (idle at least `min_idle`; of `peer` only
  /// when given); how many were asked to close.
  size_t shed_idle(size_t n, std::chrono::milliseconds min_idle, const std::string* peer, const char* why);
};

namespace {

// ---------------------------------------------------------------------------------------------
// HTTP session: keep-alive request loop; hands WebSocket upgrades to a WebSocket session (ws_session.cpp).

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, HttpServer::Impl& server, std::shared_ptr<WakeGroup> group)
      : server_(server), idle_(server.idle), group_(std::move(group)), stream_(std::move(socket)) {
    boost::system::error_code ec;
    const auto ep = stream_.socket().remote_endpoint(ec);
    peer_ = ec ? "?" : fmt::format("{}:{}", ep.address().to_string(), ep.port());
    peer_address_ = ec ? "?" : ep.address().to_string();
    loopback_peer_ = !ec && ep.address().is_loopback();
  }

  ~HttpSession() { set_busy(); }

  // Counted idle at once, on the acceptor's thread: the next connection's idle-cap check (which
  // runs there) sees this one even before its own thread has started reading.
  void run() {
    set_idle();
    asio::dispatch(stream_.get_executor(), [self = shared_from_this()] { self->read(); });
  }

  /// Closes the connection if it is still waiting for a request (descriptors are short, or its
  /// peer holds too many idle ones). Thread-safe.
  void shed() {
    asio::post(stream_.get_executor(), [self = shared_from_this()] {
      if (!self->waiting_) return;  // a request arrived meanwhile: it is served
      self->shed_ = true;
      beast::error_code ec;
      self->stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
      self->stream_.socket().close(ec);
    });
  }

  const std::string& peer_address() const { return peer_address_; }

 private:
  void set_idle() {
    if (waiting_) return;
    idle_handle_ = idle_->add(weak_from_this(), peer_address_);
    waiting_ = true;
  }
  void set_busy() {
    if (!waiting_) return;
    idle_->remove(*idle_handle_);
    waiting_ = false;
  }

  void read() {
    set_idle();
    parser_.emplace();
    parser_->header_limit(kMaxRequestHeaderBytes);
    parser_->body_limit(kMaxRequestBodyBytes);
    stream_.expires_after(kHttpTimeout);
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    set_busy();
    if (shed_) {
      server_.hub.metrics().idle_connections_shed.fetch_add(1, std::memory_order_relaxed);
      return;  // closed by shed(): nothing more to say
    }
    if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == asio::error::connection_reset) {
      close();
      return;
    }
    if (ec) {
      // Over-long headers or body, or not HTTP: answer once and close.
      const bool too_big = ec == http::error::header_limit || ec == http::error::body_limit;
      send_text(too_big ? http::status::payload_too_large : http::status::bad_request, 11, false,
                fmt::format("bad request: {}\n", ec.message()));
      return;
    }
    server_.hub.metrics().http_requests.fetch_add(1, std::memory_order_relaxed);
    auto request = parser_->release();
    if (websocket::is_upgrade(request)) {
      upgrade(std::move(request));
      return;
    }
    handle(request);
  }

  void upgrade(http::request<http::string_body> request) {
    const unsigned version = request.version();
    const std::string target(request.target());
    if (path_of(target) != "/v1/session") {
      send_text(http::status::not_found, version, false, "WebSocket sessions are at /v1/session\n");
      return;
    }
    const std::string origin(request[http::field::origin]);
    const std::string host(request[http::field::host]);
    if (!origin_allowed(origin, host, server_.options.allowed_origins, !server_.options.secret)) {
      server_.hub.metrics().auth_refusals.fetch_add(1);
      spdlog::warn("websocket {}: origin '{}' refused", peer_, origin);
      send_text(http::status::forbidden, version, false, fmt::format("origin '{}' is not allowed\n", origin));
      return;
    }
    if (server_.state.draining) {
      send_text(http::status::service_unavailable, version, false, "the server is shutting down\n");
      return;
    }
    auto verified = check_token(request);
    if (!verified) {
      send_text(http::status::unauthorized, version, false, verified.message() + "\n");
      return;
    }
    // `?room=` is a routing hint for load balancers (docs/capacity.md), not checked here: the
    // room is checked at Join, whose refusal names the problem to every client (a browser cannot
    // read why a handshake failed).
    std::optional<TokenClaims> claims = std::move(verified).value();
    WsSessionOptions ws;
    ws.max_frame_bytes = server_.options.ws_max_frame_bytes;
    ws.send_buffer_bytes = server_.options.ws_send_buffer_bytes;
    ws.idle_timeout = server_.options.idle_timeout;
    ws.coalesce = server_.options.ws_coalesce;
    start_ws_session(stream_.release_socket(), server_.hub, ws, group_, std::move(claims), peer_, std::move(request));
  }

  void handle(const http::request<http::string_body>& req) {
    const unsigned version = req.version();
    const bool keep_alive = req.keep_alive();
    const bool head = req.method() == http::verb::head;
    const std::string path(path_of(req.target()));
    if (path.rfind("/v1/rooms/", 0) == 0) {
      room_recording(req, path);
      return;
    }
    if (req.method() != http::verb::get && !head && req.method() != http::verb::options) {
      send_text(http::status::method_not_allowed, version, keep_alive, "only GET, HEAD and OPTIONS\n");
      return;
    }
    if (req.method() == http::verb::options) {
      preflight(req, path);
      return;
    }
    if (path == "/healthz") {
      send_text(http::status::ok, version, keep_alive, "ok\n", head);
    } else if (path == "/readyz") {
      const bool ready = server_.state.ready && !server_.state.draining;
      send_text(ready ? http::status::ok : http::status::service_unavailable, version, keep_alive,
                ready ? "ready\n" : (server_.state.draining ? "draining\n" : "starting\n"), head);
    } else if (path == "/metrics") {
      if (server_.options.secret && !server_.options.public_metrics && !loopback_peer_) {
        server_.hub.metrics().auth_refusals.fetch_add(1);
        send_text(http::status::forbidden, version, keep_alive,
                  "/metrics answers loopback peers only on a server with tokens (see --public-metrics)\n");
        return;
      }
      send_text(http::status::ok, version, keep_alive,
                server_.hub.metrics().render(server_.hub.room_count(), server_.hub.participant_count()), head,
                "text/plain; version=0.0.4");
    } else if (path == "/v1/avatars") {
      if (!authorised(req)) return;
      nlohmann::json list = nlohmann::json::array();
      for (const auto& a : server_.hub.avatars().avatars()) {
        list.push_back({{"content_id", a->info.content_id()}, {"size_bytes", a->info.size_bytes()}, {"url", a->info.url()},
                        {"name", a->info.name()}, {"num_gaussians", a->info.num_gaussians()}});
      }
      nlohmann::json refused = nlohmann::json::array();
      for (const auto& r : server_.hub.avatars().refused()) refused.push_back({{"file", r.file}, {"reason", r.reason}});
      nlohmann::json duplicates = nlohmann::json::array();
      for (const auto& d : server_.hub.avatars().duplicates()) duplicates.push_back({{"file", d.file}, {"same_as", d.same_as}});
      send_text(http::status::ok, version, keep_alive,
                nlohmann::json{{"avatars", list}, {"refused", refused}, {"duplicates", duplicates}}.dump(2) + "\n",
                head, "application/json");
    } else if (path.rfind("/v1/models/", 0) == 0) {
      if (!authorised(req)) return;
      serve_model(req, path.substr(11));
    } else if (path == "/v1/recordings") {
      auto claims = require_grant(req, kGrantRecord, "");
      if (!claims) return;
      nlohmann::json list = nlohmann::json::array();
      for (const auto& r : server_.hub.list_recordings()) {
        if (*claims && !(*claims)->allows_room(r.room())) continue;
        list.push_back(recording_json(r));
      }
      send_text(http::status::ok, version, keep_alive, nlohmann::json{{"recordings", list}}.dump(2) + "\n", head, "application/json");
    } else if (path.rfind("/v1/recordings/", 0) == 0) {
      serve_recording(req, path.substr(15));
    } else {
      serve_file(req, path);
    }
  }

  // The request's token (?token= or "Authorization: Bearer"), checked; answers 401 itself when
  // it fails. Always true on an open (tokenless) server.
  core::Result<std::optional<TokenClaims>> check_token(const http::request<http::string_body>& req) {
    if (!server_.options.secret) return std::optional<TokenClaims>();
    std::string token = query_param(req.target(), "token");
    const std::string_view auth = req[http::field::authorization];
    if (token.empty()) token = std::string(bearer_token(auth));
    const auto now = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch());
    auto verified = verify_token(token, *server_.options.secret, now.count());
    if (!verified) {
      server_.hub.metrics().auth_refusals.fetch_add(1);
      spdlog::warn("http {}: {} refused: {}", peer_, path_of(req.target()), verified.message());
      return verified.error();
    }
    return std::optional<TokenClaims>(std::move(verified).value());
  }

  // The claims of a request that needs `grant` (for `room` when known: else the caller checks
  // the room); answers 401 or 403 itself and returns nullopt when refused. An open server's
  // requests have no claims and may do anything.
  std::optional<std::optional<TokenClaims>> require_grant(const http::request<http::string_body>& req, uint32_t grant,
                                                          const std::string& room) {
    auto claims = check_token(req);
    if (!claims) {
      authorised(req);  // answers the 401
      return std::nullopt;
    }
    if (*claims && (!((*claims)->grants & grant) || (!room.empty() && !(*claims)->allows_room(room)))) {
      server_.hub.metrics().auth_refusals.fetch_add(1);
      send_text(http::status::forbidden, req.version(), req.keep_alive(),
                !((*claims)->grants & grant) ? fmt::format("the token has no {} grant\n", grants_string(grant))
                                             : fmt::format("the token is for room '{}', not '{}'\n", (*claims)->room, room));
      return std::nullopt;
    }
    return std::move(claims).value();
  }

  static nlohmann::json recording_json(const proto::RecordingInfo& r) {
    return {{"id", r.id()},
            {"room", r.room()},
            {"url", r.url()},
            {"start_time_us", r.start_time_us()},
            {"end_time_us", r.end_time_us()},
            {"size_bytes", r.size_bytes()},
            {"frames", r.frames()},
            {"streams", r.streams()},
            {"frames_dropped", r.frames_dropped()},
            {"active", r.active()},
            {"complete", r.complete()},
            {"node_id", r.node_id()},
            {"stopped", r.stopped()}};
  }

  // POST /v1/rooms/<room>/recording starts recording the room, DELETE ends it (the record grant).
  void room_recording(const http::request<http::string_body>& req, const std::string& path) {
    const unsigned version = req.version();
    const bool keep_alive = req.keep_alive();
    const std::string_view rest = std::string_view(path).substr(10);
    const size_t slash = rest.find('/');
    if (slash == std::string_view::npos || rest.substr(slash) != "/recording") {
      send_text(http::status::not_found, version, keep_alive, "rooms answer only /v1/rooms/<room>/recording\n");
      return;
    }
    const std::string room(rest.substr(0, slash));
    if (req.method() == http::verb::options) {
      http::response<http::empty_body> res{http::status::no_content, version};
      res.set(http::field::server, "splatcast-server");
      res.set(http::field::access_control_allow_origin, "*");
      res.set(http::field::access_control_allow_methods, "POST, DELETE, OPTIONS");
      res.set(http::field::access_control_allow_headers, "Authorization");
      res.set(http::field::access_control_max_age, "600");
      res.keep_alive(keep_alive);
      send(std::move(res));
      return;
    }
    if (req.method() != http::verb::post && req.method() != http::verb::delete_) {
      send_text(http::status::method_not_allowed, version, keep_alive, "POST starts a recording, DELETE stops it\n");
      return;
    }
    auto claims = require_grant(req, kGrantRecord, room);
    if (!claims) return;
    const std::string by = *claims ? (*claims)->identity : "http " + peer_;
    auto result = req.method() == http::verb::post ? server_.hub.start_recording(room, by) : server_.hub.stop_recording(room, by);
    if (!result) {
      const bool missing = req.method() == http::verb::delete_;
      send_text(missing ? http::status::not_found : http::status::bad_request, version, keep_alive, result.message() + "\n");
      return;
    }
    send_text(req.method() == http::verb::post ? http::status::created : http::status::ok, version, keep_alive,
              recording_json(*result).dump(2) + "\n", false, "application/json");
  }

  // GET /v1/recordings/<id>: the file, with ETag (its size and time: an active one changes as it
  // grows) and single byte ranges (at most kMaxRangeBytes a response; Content-Range says what came).
  void serve_recording(const http::request<http::string_body>& req, const std::string& id) {
    const unsigned version = req.version();
    const bool keep_alive = req.keep_alive();
    auto claims = require_grant(req, kGrantRecord, "");
    if (!claims) return;
    const auto path = server_.hub.recording_path(id);
    if (!path) {
      send_text(http::status::not_found, version, keep_alive, fmt::format("no recording '{}' here (see /v1/recordings)\n", id.substr(0, 128)));
      return;
    }
    beast::error_code ec;
    beast::file posix;
    posix.open(path->c_str(), beast::file_mode::scan, ec);
    if (ec) {
      send_text(http::status::not_found, version, keep_alive, "the recording cannot be read\n");
      return;
    }
    if (*claims) {
      // The room is in the file's start record; a token for another room is refused.
      auto reader = RecordingReader::open(*path);
      if (!reader || !(*claims)->allows_room((*reader)->start().room())) {
        send_text(http::status::forbidden, version, keep_alive, "the token is not for this recording's room\n");
        return;
      }
    }
    const uint64_t size = posix.size(ec);
    std::error_code fec;
    const auto mtime = std::filesystem::last_write_time(*path, fec).time_since_epoch().count();
    const std::string etag = fmt::format("\"{}-{}-{:x}\"", id, size, mtime);
    auto set_common = [&](auto& res) {
      set_download_headers(res, etag, "no-cache", keep_alive);  // a recording grows while it is made
      res.set(http::field::content_disposition, fmt::format("attachment; filename=\"{}{}\"", id, kRecordingExtension));
    };
    const auto span = conditional_span(req, etag, size, set_common);
    if (!span) return;  // answered: 304 or 416
    if (span->partial) {
      constexpr uint64_t kMaxRangeBytes = 16u << 20;
      const uint64_t first = span->first, last = std::min(span->last, first + kMaxRangeBytes - 1);
      http::response<http::string_body> res{http::status::partial_content, version};
      set_common(res);
      res.set(http::field::content_range, fmt::format("bytes {}-{}/{}", first, last, size));
      if (req.method() == http::verb::head) {
        res.content_length(last - first + 1);
        send(std::move(res));
        return;
      }
      std::string body(last - first + 1, '\0');
      posix.seek(first, ec);
      size_t got = 0;
      while (!ec && got < body.size()) {
        const size_t n = posix.read(body.data() + got, body.size() - got, ec);
        if (n == 0) break;
        got += n;
      }
      if (ec || got != body.size()) {
        send_text(http::status::internal_server_error, version, keep_alive, "the recording cannot be read\n");
        return;
      }
      res.body() = std::move(body);
      res.prepare_payload();
      send(std::move(res));
      return;
    }
    if (req.method() == http::verb::head) {
      http::response<http::empty_body> res{http::status::ok, version};
      set_common(res);
      res.content_length(size);
      send(std::move(res));
      return;
    }
    http::file_body::value_type body;
    body.reset(std::move(posix), ec);
    if (ec) {
      send_text(http::status::internal_server_error, version, keep_alive, "the recording cannot be read\n");
      return;
    }
    http::response<http::file_body> res{std::piecewise_construct, std::make_tuple(std::move(body)),
                                        std::make_tuple(http::status::ok, version)};
    set_common(res);
    res.prepare_payload();
    send(std::move(res));
  }

  bool authorised(const http::request<http::string_body>& req) {
    auto claims = check_token(req);
    if (claims) return true;
    http::response<http::string_body> res{http::status::unauthorized, req.version()};
    res.set(http::field::server, "splatcast-server");
    res.set(http::field::content_type, "text/plain; charset=utf-8");
    res.set(http::field::www_authenticate, "Bearer");
    res.set(http::field::access_control_allow_origin, "*");
    res.keep_alive(req.keep_alive());
    res.body() = claims.message() + "\n";
    res.prepare_payload();
    send(std::move(res));
    return false;
  }

  // CORS preflight: a page on another origin may send the Authorization, Range and
  // If-None-Match headers to the model and avatar endpoints (the token still decides).
  void preflight(const http::request<http::string_body>& req, const std::string& path) {
    const bool api = path == "/v1/avatars" || path.rfind("/v1/models/", 0) == 0 || path.rfind("/v1/recordings", 0) == 0;
    http::response<http::empty_body> res{api ? http::status::no_content : http::status::method_not_allowed, req.version()};
    res.set(http::field::server, "splatcast-server");
    if (api) {
      res.set(http::field::access_control_allow_origin, "*");
      res.set(http::field::access_control_allow_methods, "GET, HEAD, OPTIONS");
      res.set(http::field::access_control_allow_headers, "Authorization, Range, If-None-Match, If-Range");
      res.set(http::field::access_control_max_age, "600");
    }
    res.keep_alive(req.keep_alive());
    send(std::move(res));
  }

  void serve_model(const http::request<http::string_body>& req, const std::string& id) {
    const unsigned version = req.version();
    const bool keep_alive = req.keep_alive();
    const AvatarRef avatar = server_.hub.avatars().find(id);
    if (!avatar) {
      send_text(http::status::not_found, version, keep_alive, fmt::format("no model {} here (see /v1/avatars)\n", id));
      return;
    }
    const std::string etag = "\"" + id + "\"";
    const auto bytes = avatar->model->file_bytes();
    const uint64_t size = bytes.size();
    auto set_common = [&](auto& res) { set_download_headers(res, etag, "public, max-age=31536000, immutable", keep_alive); };
    const auto span = conditional_span(req, etag, size, set_common);
    if (!span) return;  // answered: 304 or 416
    const uint64_t first = span->first, last = span->last;
    const http::status status = span->partial ? http::status::partial_content : http::status::ok;
    const uint64_t length = size == 0 ? 0 : last - first + 1;
    if (req.method() == http::verb::head) {
      http::response<http::empty_body> res{status, version};
      set_common(res);
      res.content_length(length);
      if (status == http::status::partial_content) res.set(http::field::content_range, fmt::format("bytes {}-{}/{}", first, last, size));
      send(std::move(res));
      return;
    }
    http::response<http::span_body<const char>> res{status, version};
    set_common(res);
    if (status == http::status::partial_content) res.set(http::field::content_range, fmt::format("bytes {}-{}/{}", first, last, size));
    res.body() = http::span_body<const char>::value_type(reinterpret_cast<const char*>(bytes.data()) + first, length);
    res.prepare_payload();
    server_.hub.metrics().model_bytes_served.fetch_add(length, std::memory_order_relaxed);
    // The response holds the avatar, so a reload that drops it cannot unmap bytes being sent.
    send(std::move(res), avatar);
  }

  void serve_file(const http::request<http::string_body>& req, const std::string& path) {
    const unsigned version = req.version();
    const bool keep_alive = req.keep_alive();
    if (!server_.static_files) {
      send_text(http::status::not_found, version, keep_alive, "no web root configured (--web-root)\n");
      return;
    }
    auto resolved = server_.static_files->resolve(path);
    if (auto* refusal = std::get_if<StaticRefusal>(&resolved)) {
      server_.hub.metrics().static_refusals.fetch_add(1, std::memory_order_relaxed);
      spdlog::debug("http {}: static path refused ({}): {}", peer_, refusal->status, refusal->reason);
      // The reason is logged, not echoed: a 404 says nothing of what lies outside the root.
      if (refusal->status == 400) {
        send_text(http::status::bad_request, version, keep_alive, "bad path: " + refusal->reason + "\n");
      } else {
        send_text(http::status::not_found, version, keep_alive, "not found\n");
      }
      return;
    }
    StaticFile& file = std::get<StaticFile>(resolved);
    const std::string_view type = mime_type(file.path());
    // HEAD answers with GET's headers.
    auto set_headers = [&](auto& res, uint64_t size) {
      res.set(http::field::server, "splatcast-server");
      res.set(http::field::content_type, type);
      res.set(http::field::cache_control, "no-cache");
      res.set("X-Content-Type-Options", "nosniff");
      res.content_length(size);
      res.keep_alive(keep_alive);
    };
    if (req.method() == http::verb::head) {
      http::response<http::empty_body> res{http::status::ok, version};
      set_headers(res, file.size());
      send(std::move(res));
      return;
    }
    beast::error_code ec;
    beast::file posix;
    posix.native_handle(file.release());
    http::file_body::value_type body;
    body.reset(std::move(posix), ec);
    if (ec) {
      send_text(http::status::internal_server_error, version, keep_alive, "cannot read the file\n");
      return;
    }
    const uint64_t size = body.size();
    http::response<http::file_body> res{std::piecewise_construct, std::make_tuple(std::move(body)),
                                        std::make_tuple(http::status::ok, version)};
    set_headers(res, size);
    send(std::move(res));
  }

  void send_text(http::status status, unsigned version, bool keep_alive, std::string text, bool head = false,
                 std::string_view type = "text/plain; charset=utf-8") {
    http::response<http::string_body> res{status, version};
    res.set(http::field::server, "splatcast-server");
    res.set(http::field::content_type, type);
    res.keep_alive(keep_alive);
    const size_t size = text.size();
    if (!head) res.body() = std::move(text);
    res.prepare_payload();
    if (head) res.content_length(size);
    send(std::move(res));
  }

  // The bytes a download sends, as an inclusive range: all of them, or the Range asked for
  // (honoured unless If-Range names another version).
  struct ByteSpan {
    uint64_t first, last;
    bool partial;
  };
  // The conditional part shared by the byte downloads (models, recordings): answers 304 for a
  // matching If-None-Match and 416 for a range past the end itself (nullopt), else the span.
  template <class SetHeaders>
  std::optional<ByteSpan> conditional_span(const http::request<http::string_body>& req, const std::string& etag, uint64_t size,
                                           const SetHeaders& set_common) {
    const std::string_view if_none = req[http::field::if_none_match];
    if (!if_none.empty() && (if_none == etag || if_none == "*" || if_none.find(etag) != std::string_view::npos)) {
      http::response<http::empty_body> res{http::status::not_modified, req.version()};
      set_common(res);
      send(std::move(res));
      return std::nullopt;
    }
    const std::string_view range = req[http::field::range];
    const std::string_view if_range = req[http::field::if_range];
    if (!range.empty() && (if_range.empty() || if_range == etag)) {
      if (auto r = parse_range(range, size)) {
        if (r->first >= size) {
          http::response<http::empty_body> res{http::status::range_not_satisfiable, req.version()};
          set_common(res);
          res.set(http::field::content_range, fmt::format("bytes */{}", size));
          res.content_length(0);
          send(std::move(res));
          return std::nullopt;
        }
        return ByteSpan{r->first, r->second, true};
      }
    }
    return ByteSpan{0, size == 0 ? 0 : size - 1, false};
  }

  template <class Body>
  void send(http::response<Body>&& response, std::shared_ptr<const void> pin = nullptr) {
    auto res = std::make_shared<http::response<Body>>(std::move(response));
    const bool keep_alive = res->keep_alive();
    http::async_write(stream_, *res, [self = shared_from_this(), res, pin, keep_alive](beast::error_code ec, size_t) {
      if (ec || !keep_alive) {
        self->close();
        return;
      }
      self->read();
    });
  }

  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
  }

  HttpServer::Impl& server_;
  std::shared_ptr<IdleConnections> idle_;
  std::shared_ptr<WakeGroup> group_;  // of the I/O context this connection is on
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::string peer_;
  std::string peer_address_;
  bool loopback_peer_ = false;
  bool waiting_ = false, shed_ = false;  // waiting for a request (in idle_); closed by shed()
  std::optional<IdleConnections::Handle> idle_handle_;
};

}  // namespace

void HttpServer::Impl::accept() {
  const size_t k = next_context;
  acceptor.async_accept(*contexts[k], [this, k](beast::error_code ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted || !acceptor.is_open()) return;
    if (ec) {
      on_accept_error(ec);
      return;
    }
    next_context = (k + 1) % contexts.size();
    on_accepted(std::move(socket), groups[k]);
    accept();
  });
}

void HttpServer::Impl::on_accepted(tcp::socket socket, const std::shared_ptr<WakeGroup>& group) {
  accept_backoff = std::chrono::milliseconds(0);
  // Linux gives the lowest free descriptor, so a new socket's number is about how many are open:
  // past 90% of the limit, the oldest idle connections make room before accept starts failing.
  const auto fd = static_cast<uint64_t>(socket.native_handle());
  if (descriptor_limit > 0 && fd * 10 >= descriptor_limit * 9) {
    shed_idle(4, std::chrono::milliseconds(0), nullptr, "descriptors near the limit");
  }
  auto session = std::make_shared<HttpSession>(std::move(socket), *this, group);
  // A peer past its idle cap loses its oldest idle connection (one that has waited a second:
  // a burst of honest connects is not an idle hoard).
  if (options.max_idle_per_peer > 0 && idle->of_peer(session->peer_address()) >= options.max_idle_per_peer) {
    shed_idle(1, std::chrono::milliseconds(1000), &session->peer_address(), "idle connections per peer");
  }
  session->run();
}

void HttpServer::Impl::on_accept_error(const beast::error_code& ec) {
  hub.metrics().accept_errors.fetch_add(1, std::memory_order_relaxed);
  ++accept_errors_unreported;
  const bool out_of_descriptors = ec == asio::error::no_descriptors || ec.value() == ENFILE || ec == asio::error::no_buffer_space ||
                                  ec == asio::error::no_memory;
  // The pending connection stays in the backlog, so retrying at once fails at once: back off
  // (10 ms doubling to 1 s) and make room by closing idle connections meanwhile.
  accept_backoff = std::clamp(accept_backoff * 2, std::chrono::milliseconds(10), std::chrono::milliseconds(1000));
  size_t shed = 0;
  if (out_of_descriptors) {
    release_spare_descriptors();
    shed = shed_idle(16, std::chrono::milliseconds(0), nullptr, "out of descriptors");
  }
  const auto now = Clock::now();
  if (now - last_accept_report >= std::chrono::seconds(1)) {
    spdlog::warn("http: accept failed: {} ({} times since the last report); {} idle connections closed, retrying in {} ms",
                 ec.message(), accept_errors_unreported, shed, accept_backoff.count());
    last_accept_report = now;
    accept_errors_unreported = 0;
  }
  accept_retry.expires_after(accept_backoff);
  accept_retry.async_wait([this](beast::error_code wait_ec) {
    if (wait_ec || !acceptor.is_open()) return;
    hold_spare_descriptors();
    accept();
  });
}

size_t HttpServer::Impl::shed_idle(size_t n, std::chrono::milliseconds min_idle, const std::string* peer, const char* why) {
  auto victims = idle->take_oldest(n, min_idle, peer);
  for (auto& v : victims) v->shed();
  if (!victims.empty()) spdlog::debug("http: closing {} idle connections ({})", victims.size(), why);
  return victims.size();
}

core::Result<std::unique_ptr<HttpServer>> HttpServer::start(asio::io_context& io, Hub& hub, ServerState& state,
                                                            HttpOptions options) {
  auto impl = std::make_unique<Impl>(io, hub, state, std::move(options));
  if (!impl->options.web_root.empty()) {
    auto files = StaticFiles::open(impl->options.web_root);
    if (!files) return files.error();
    impl->static_files = std::move(files).value();
  }
  beast::error_code ec;
  const auto address = asio::ip::make_address(impl->options.bind, ec);
  if (ec) return core::make_error("--bind {}: {}", impl->options.bind, ec.message());
  const tcp::endpoint endpoint(address, impl->options.port);
  impl->acceptor.open(endpoint.protocol(), ec);
  if (!ec) impl->acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) impl->acceptor.bind(endpoint, ec);
  if (!ec) impl->acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) return core::make_error("http: cannot listen on {}:{}: {}", impl->options.bind, impl->options.port, ec.message());
  impl->port = impl->acceptor.local_endpoint().port();
  if (rlimit limit{}; ::getrlimit(RLIMIT_NOFILE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
    impl->descriptor_limit = static_cast<uint64_t>(limit.rlim_cur);
  }
  impl->hold_spare_descriptors();
  impl->hub.metrics().idle_connections_gauge = [idle = std::weak_ptr<IdleConnections>(impl->idle)] {
    auto i = idle.lock();
    return i ? static_cast<int64_t>(i->size()) : int64_t{0};
  };
  impl->accept();
  return std::unique_ptr<HttpServer>(new HttpServer(std::move(impl)));
}

HttpServer::HttpServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HttpServer::~HttpServer() = default;
uint16_t HttpServer::port() const { return impl_->port; }

void HttpServer::stop_accepting() {
  asio::post(impl_->acceptor.get_executor(), [impl = impl_.get()] {
    beast::error_code ec;
    impl->acceptor.close(ec);
    impl->accept_retry.cancel();
  });
}

}  // namespace splatcast::server
