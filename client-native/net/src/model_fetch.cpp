// Model download, verification and cache.
#include "splatcast/net/model_fetch.h"

#include <chrono>
#include <cstdlib>
#include <system_error>

#include "splatcast/core/file_io.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/sha256.h"

namespace splatcast::net {

namespace fs = std::filesystem;

fs::path default_model_cache() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return fs::path(x) / "splatcast";
  if (const char* h = std::getenv("HOME"); h && *h) return fs::path(h) / ".cache" / "splatcast";
  return fs::temp_directory_path() / "splatcast-cache";
}

core::Result<FetchedModel> fetch_model(const std::string& id, const Endpoint& http, const std::string& token,
                                       const fs::path& cache_dir) {
  if (id.size() != 64 || id.find_first_not_of("0123456789abcdef") != std::string::npos) {
    return core::make_error("model id '{}' is not a content id", id);
  }
  FetchedModel out;
  const fs::path file = cache_dir / (id + ".sca");
  std::error_code ec;
  if (fs::exists(file, ec)) {
    auto model = core::ModelReader::open(file);
    if (model && model->content_id() == id) {
      out.model = std::make_shared<const core::Model>(std::move(model).value());
      out.from_cache = true;
      return out;
    }
    fs::remove(file, ec);  // stale or damaged: fetched again
    out.cache_was_damaged = true;
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::pair<std::string, std::string>> headers;
  if (!token.empty()) headers.emplace_back("Authorization", "Bearer " + token);
  auto res = http_request(http.host, http.port, "GET", "/v1/models/" + id, headers, std::chrono::seconds(120),
                          core::kDefaultMaxModelBytes);
  if (!res) return res.error();
  if (res->status != 200) return core::make_error(error_code_of_http(res->status), "GET /v1/models/{}: HTTP {}", id.substr(0, 12), res->status);
  const auto bytes = std::as_bytes(std::span(res->body.data(), res->body.size()));
  const std::string got = core::Sha256::hex(bytes);
  if (got != id) return core::make_error("model {} failed verification: its bytes hash to {}", id.substr(0, 12), got.substr(0, 12));
  fs::create_directories(cache_dir, ec);
  if (auto s = core::write_file_atomic(file, bytes, "model cache"); !s) return s.error();
  auto model = core::ModelReader::open(file);
  if (!model) return core::make_error("model {}: {}", id.substr(0, 12), model.message());
  out.model = std::make_shared<const core::Model>(std::move(model).value());
  out.downloaded_bytes = bytes.size();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace splatcast::net
