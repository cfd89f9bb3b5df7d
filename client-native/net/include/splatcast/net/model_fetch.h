// A hosted model by content id: from a local cache when its bytes still hash to the id, else
// downloaded (GET /v1/models/<id>, with the access token where the server wants one), verified
// against the id and cached. DESIGN.md §7: never the same model twice, never an unverified one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "splatcast/core/model.h"
#include "splatcast/core/result.h"
#include "splatcast/net/client.h"

namespace splatcast::net {

struct FetchedModel {
  std::shared_ptr<const core::Model> model;
  bool from_cache = false;
  bool cache_was_damaged = false;  // a cached copy no longer hashed to the id: fetched again
  uint64_t downloaded_bytes = 0;  // 0 from the cache
  double seconds = 0;             // download time
};

/// `cache_dir` is created when missing; `token` may be empty (an open server). The blocking form
/// of a ModelDownload without previews (below): one GET, verified, cached.
core::Result<FetchedModel> fetch_model(const std::string& content_id, const Endpoint& http, const std::string& token,
                                       const std::filesystem::path& cache_dir);

/// A model fetched in the background, progressively: a packed model's parts are asked for one
/// by one (Range requests: the header first, then the head, then each level), and each time
/// another level has arrived whole a preview is offered (ModelReader::preview: the complete
/// model's layout, the Gaussians still to come invisible), until the whole file is verified
/// against its content id, cached and offered as the model. A server that ignores Range sends
/// the whole file at once (no previews); an f16 model has none either.
class ModelDownload {
 public:
  struct Update {
    std::shared_ptr<const core::Model> model;
    bool final = false;              // the verified model (else a preview)
    uint32_t levels = 0, levels_present = 0;
    uint64_t gaussians_present = 0;  // of a preview
    double seconds = 0;              // since the download started
    FetchedModel fetched;            // of the final one
  };
  /// Starts at once; `previews` false: only the verified model is offered.
  ModelDownload(std::string content_id, Endpoint http, std::string token, std::filesystem::path cache_dir, bool previews = true);
  ~ModelDownload();  // waits for the download (so a cache entry is never left half written)
  ModelDownload(const ModelDownload&) = delete;
  ModelDownload& operator=(const ModelDownload&) = delete;

  /// The newest model not yet taken (a preview, or the verified model), if there is one.
  std::optional<Update> take();
  /// Whether it ended, and how (the error of a failed one).
  bool finished() const;
  std::optional<core::Error> failure() const;
  /// Waits until it ended.
  void wait();
  /// How many previews it offered (taken or not).
  uint32_t previews_offered() const;

 private:
  void run();
  core::Status fetch();
  void offer(Update update);

  std::string id_;
  Endpoint http_;
  std::string token_;
  std::filesystem::path cache_;
  bool previews_;
  mutable std::mutex mu_;
  std::optional<Update> pending_;
  bool finished_ = false;
  uint32_t previews_offered_ = 0;
  std::optional<core::Error> failure_;
  std::thread thread_;
};

/// The default cache folder: $XDG_CACHE_HOME/splatcast/models, ~/.cache/splatcast/models, or the temp dir.
std::filesystem::path default_model_cache();

}  // namespace splatcast::net
