// Model download, verification and cache.
#include "splatcast/net/model_fetch.h"

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <system_error>

#include "splatcast/core/file_io.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/model_pack.h"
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
  ModelDownload download(id, http, token, cache_dir, false);
  download.wait();
  if (auto failure = download.failure()) return *failure;
  return std::move(download.take()->fetched);
}

ModelDownload::ModelDownload(std::string content_id, Endpoint http, std::string token, fs::path cache_dir, bool previews)
    : id_(std::move(content_id)), http_(std::move(http)), token_(std::move(token)), cache_(std::move(cache_dir)), previews_(previews) {
  thread_ = std::thread([this] { run(); });
}

ModelDownload::~ModelDownload() { wait(); }

void ModelDownload::wait() {
  if (thread_.joinable()) thread_.join();
}

std::optional<ModelDownload::Update> ModelDownload::take() {
  std::lock_guard lock(mu_);
  std::optional<Update> out = std::move(pending_);
  pending_.reset();
  return out;
}

bool ModelDownload::finished() const {
  std::lock_guard lock(mu_);
  return finished_ && !pending_;
}

std::optional<core::Error> ModelDownload::failure() const {
  std::lock_guard lock(mu_);
  return failure_;
}

uint32_t ModelDownload::previews_offered() const {
  std::lock_guard lock(mu_);
  return previews_offered_;
}

void ModelDownload::offer(Update update) {
  std::lock_guard lock(mu_);
  if (!update.final) ++previews_offered_;
  pending_ = std::move(update);  // a newer one replaces one not yet taken
}

void ModelDownload::run() {
  auto st = fetch();
  std::lock_guard lock(mu_);
  if (!st) failure_ = st.error();
  finished_ = true;
}

core::Status ModelDownload::fetch() {
  const auto t0 = std::chrono::steady_clock::now();
  auto since = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  auto finish = [&](FetchedModel fetched) {
    Update u;
    u.model = fetched.model;
    u.final = true;
    u.seconds = since();
    u.fetched = std::move(fetched);
    offer(std::move(u));
    return core::ok_status();
  };
  if (id_.size() != 64 || id_.find_first_not_of("0123456789abcdef") != std::string::npos) {
    return core::make_error("model id '{}' is not a content id", id_);
  }
  const fs::path file = cache_ / (id_ + ".sca");
  bool damaged = false;
  std::error_code ec;
  if (fs::exists(file, ec)) {
    auto model = core::ModelReader::open(file);
    if (model && model->content_id() == id_) {
      FetchedModel out;
      out.model = std::make_shared<const core::Model>(std::move(model).value());
      out.from_cache = true;
      return finish(std::move(out));
    }
    fs::remove(file, ec);
    damaged = true;
  }
  // Asks for bytes [from, to] (to past the end: the rest), or with `whole` for the file; appends
  // what comes.
  std::vector<std::byte> bytes;
  uint64_t total = 0;
  auto get = [&](uint64_t from, uint64_t to, bool whole = false) -> core::Status {
    std::vector<std::pair<std::string, std::string>> headers;
    if (!token_.empty()) headers.emplace_back("Authorization", "Bearer " + token_);
    if (!whole) headers.emplace_back("Range", fmt::format("bytes={}-{}", from, to));
    auto res = http_request(http_.host, http_.port, "GET", "/v1/models/" + id_, headers, std::chrono::seconds(120), core::kDefaultMaxModelBytes);
    if (!res) return res.error();
    const auto body = std::as_bytes(std::span(res->body.data(), res->body.size()));
    if (res->status == 200) {  // no ranges here: the whole file
      bytes.assign(body.begin(), body.end());
      total = bytes.size();
      return core::ok_status();
    }
    if (res->status != 206) return core::make_error(error_code_of_http(res->status), "GET /v1/models/{}: HTTP {}", id_.substr(0, 12), res->status);
    // Content-Range: bytes FIRST-LAST/TOTAL
    unsigned long long first = 0, last = 0, size = 0;
    if (std::sscanf(res->header("content-range").c_str(), "bytes %llu-%llu/%llu", &first, &last, &size) != 3 || first != from ||
        last + 1 - first != body.size() || size > core::kDefaultMaxModelBytes || (total != 0 && size != total)) {
      return core::make_error("GET /v1/models/{}: a range answer that does not fit (Content-Range '{}', {} bytes, asked from {})", id_.substr(0, 12),
                              res->header("content-range"), body.size(), from);
    }
    total = size;
    bytes.insert(bytes.end(), body.begin(), body.end());
    return core::ok_status();
  };
  // Fills `bytes` up to `end` (a range answer may stop short, at the server's per-answer limit).
  auto fill = [&](uint64_t end) -> core::Status {
    while (bytes.size() < std::min(end, total)) {
      const uint64_t before = bytes.size();
      if (auto s = get(bytes.size(), std::min(end, total) - 1); !s) return s;
      if (bytes.size() == before) return core::make_error("GET /v1/models/{}: no progress at byte {}", id_.substr(0, 12), before);
    }
    return core::ok_status();
  };
  // With previews, the header and part table first (a packed file's parts follow one by one);
  // without, the whole file in one request.
  if (auto s = previews_ ? get(0, core::kPackedMaxPreludeBytes - 1) : get(0, 0, true); !s) return s;
  if (previews_ && bytes.size() < total && core::is_packed_model(bytes)) {
    auto layout = core::packed_layout(bytes);
    if (!layout) return core::make_error("model {}: {}", id_.substr(0, 12), layout.message());
    if (layout->file_bytes != total) return core::make_error("model {}: its parts end at byte {}, the server has {}", id_.substr(0, 12), layout->file_bytes, total);
    for (size_t p = 0; p < layout->parts.size(); ++p) {
      if (auto s = fill(layout->parts[p].end); !s) return s;
      if (p == 0 || p + 1 == layout->parts.size()) continue;  // nothing to show yet; the last is the model
      auto preview = core::ModelReader::preview(bytes);
      if (!preview) return core::make_error("model {} (a preview of {} levels): {}", id_.substr(0, 12), p, preview.message());
      Update u;
      u.model = std::make_shared<const core::Model>(std::move(preview->model));
      u.levels = preview->levels;
      u.levels_present = preview->levels_present;
      u.gaussians_present = preview->gaussians_present;
      u.seconds = since();
      offer(std::move(u));
    }
  }
  if (auto s = fill(total); !s) return s;
  const std::string got = core::Sha256::hex(bytes);
  if (got != id_) return core::make_error("model {} failed verification: its bytes hash to {}", id_.substr(0, 12), got.substr(0, 12));
  fs::create_directories(cache_, ec);
  if (auto s = core::write_file_atomic(file, bytes, "model cache"); !s) return s;
  auto model = core::ModelReader::open(file);
  if (!model) return core::make_error("model {}: {}", id_.substr(0, 12), model.message());
  FetchedModel out;
  out.model = std::make_shared<const core::Model>(std::move(model).value());
  out.downloaded_bytes = bytes.size();
  out.seconds = since();
  out.cache_was_damaged = damaged;
  return finish(std::move(out));
}

}  // namespace splatcast::net
