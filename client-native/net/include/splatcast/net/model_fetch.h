// A hosted model by content id: from a local cache when its bytes still hash to the id, else
// downloaded (GET /v1/models/<id>, with the access token where the server wants one), verified
// against the id and cached. DESIGN.md §7: never the same model twice, never an unverified one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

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

/// `cache_dir` is created when missing; `token` may be empty (an open server).
core::Result<FetchedModel> fetch_model(const std::string& content_id, const Endpoint& http, const std::string& token,
                                       const std::filesystem::path& cache_dir);

/// The default cache folder: $XDG_CACHE_HOME/splatcast/models, ~/.cache/splatcast/models, or the temp dir.
std::filesystem::path default_model_cache();

}  // namespace splatcast::net
