// URL parsing and helpers shared by the session clients.
#include <nlohmann/json.hpp>

#include <spdlog/spdlog.h>

#include <charconv>
#include <random>
#include <thread>

#include "splatcast/net/client.h"

namespace splatcast::net {

core::Result<Endpoint> parse_url(std::string_view url) {
  Endpoint e;
  const size_t scheme_end = url.find("://");
  if (scheme_end == std::string_view::npos) return core::make_error("url '{}': no scheme (ws://, http:// or grpc://)", url);
  e.scheme = std::string(url.substr(0, scheme_end));
  if (e.scheme != "ws" && e.scheme != "http" && e.scheme != "grpc") {
    return core::make_error("url '{}': scheme '{}' not supported (ws, http, grpc)", url, e.scheme);
  }
  std::string_view rest = url.substr(scheme_end + 3);
  const size_t slash = rest.find('/');
  if (slash != std::string_view::npos) {
    e.target = std::string(rest.substr(slash));
    rest = rest.substr(0, slash);
  }
  const size_t colon = rest.rfind(':');
  if (colon == std::string_view::npos || colon + 1 == rest.size()) return core::make_error("url '{}': needs host:port", url);
  e.host = std::string(rest.substr(0, colon));
  if (e.host.size() > 2 && e.host.front() == '[' && e.host.back() == ']') e.host = e.host.substr(1, e.host.size() - 2);
  const std::string_view port = rest.substr(colon + 1);
  unsigned value = 0;
  const auto [ptr, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (ec != std::errc() || ptr != port.data() + port.size() || value == 0 || value > 65535) {
    return core::make_error("url '{}': bad port '{}'", url, port);
  }
  e.port = static_cast<uint16_t>(value);
  if (e.host.empty()) return core::make_error("url '{}': empty host", url);
  return e;
}

core::Result<std::unique_ptr<SessionClient>> connect_session(std::string_view url, const SessionOptions& options) {
  auto e = parse_url(url);
  if (!e) return e.error();
  if (e->scheme == "grpc") return connect_grpc(e->host, e->port, options);
  return connect_websocket(e->host, e->port, options);
}

core::Result<std::unique_ptr<SessionClient>> connect_with_backoff(const std::vector<std::string>& urls,
                                                                  const SessionOptions& options, size_t& index,
                                                                  std::chrono::steady_clock::time_point give_up_at) {
  if (urls.empty()) return core::make_error("no server to connect to");
  std::minstd_rand jitter(std::random_device{}());
  auto wait = std::chrono::milliseconds(100);
  std::string last_error;
  for (size_t attempt = 0;; ++attempt) {
    const size_t i = (index + attempt) % urls.size();
    auto session = connect_session(urls[i], options);
    if (session) {
      index = i;
      return session;
    }
    last_error = session.message();
    // The handshake refused the request itself (a bad token, a foreign origin): retrying will not help.
    using core::ErrorCode;
    if (const ErrorCode c = session.code(); c == ErrorCode::kUnauthenticated || c == ErrorCode::kPermissionDenied ||
                                            c == ErrorCode::kInvalidArgument || c == ErrorCode::kNotFound) {
      return session.error();
    }
    if (std::chrono::steady_clock::now() + wait > give_up_at) break;
    spdlog::info("{}: {}; trying {} in {} ms", urls[i], last_error, urls[(i + 1) % urls.size()], wait.count());
    std::this_thread::sleep_for(wait + std::chrono::milliseconds(jitter() % 50));
    wait = std::min(wait * 2, std::chrono::milliseconds(2000));
  }
  return core::make_error("no server answered ({})", last_error);
}

std::optional<double> prometheus_value(const std::string& text, const std::string& name) {
  size_t at = 0;
  while ((at = text.find(name, at)) != std::string::npos) {
    if ((at == 0 || text[at - 1] == '\n') && at + name.size() < text.size() && text[at + name.size()] == ' ') {
      return std::strtod(text.c_str() + at + name.size() + 1, nullptr);
    }
    at += name.size();
  }
  return std::nullopt;
}

core::Result<proto::AvatarList> list_avatars_http(const std::string& host, uint16_t port, const std::string& token) {
  std::vector<std::pair<std::string, std::string>> headers;
  if (!token.empty()) headers.emplace_back("Authorization", "Bearer " + token);
  auto res = http_request(host, port, "GET", "/v1/avatars", headers, std::chrono::seconds(10), 1 << 20);
  if (!res) return res.error();
  if (res->status != 200) return core::make_error(error_code_of_http(res->status), "GET /v1/avatars: HTTP {}", res->status);
  const auto json = nlohmann::json::parse(res->body, nullptr, false);
  if (!json.is_object() || !json.contains("avatars") || !json["avatars"].is_array()) {
    return core::make_error("GET /v1/avatars: not the expected JSON");
  }
  proto::AvatarList list;
  for (const auto& a : json["avatars"]) {
    auto& info = *list.add_avatars();
    info.set_content_id(a.value("content_id", ""));
    info.set_size_bytes(a.value("size_bytes", uint64_t{0}));
    info.set_url(a.value("url", ""));
    info.set_name(a.value("name", ""));
    info.set_num_gaussians(a.value("num_gaussians", 0u));
  }
  return list;
}

std::optional<proto::ServerMessage> receive_until(SessionClient& client, proto::ServerMessage::BodyCase kind,
                                                  std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    auto m = client.receive(left);
    if (!m) {
      if (client.closed()) return std::nullopt;
      continue;
    }
    if (m->body_case() == kind) return m;
  }
}

}  // namespace splatcast::net
