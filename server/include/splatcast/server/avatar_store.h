// The avatars a server hosts: every .sca in a directory, each validated on its own, served by
// content id. A bad file is refused (and listed with its reason) without stopping the others;
// reload() rescans the directory while sessions go on (SIGHUP in splatcast-server).
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "splatcast/core/model.h"
#include "splatcast/core/result.h"
#include "splatcast/session.pb.h"

namespace splatcast::server {

struct HostedAvatar {
  std::shared_ptr<const core::Model> model;
  proto::AvatarInfo info;
  std::filesystem::path file;  // empty for models given in memory
};
using AvatarRef = std::shared_ptr<const HostedAvatar>;

/// A file of the avatars directory that is not served, and why.
struct RefusedAvatar {
  std::string file;    // name inside the directory
  std::string reason;  // the validator's error, naming the field
};

/// A file whose bytes equal an earlier file's (by name): served once, under the earlier one.
struct DuplicateAvatar {
  std::string file;     // name inside the directory
  std::string same_as;  // the file that is served
};

/// What a (re)load changed, for the log, the metrics and the announcement to sessions.
struct AvatarReload {
  std::vector<AvatarRef> added;
  std::vector<AvatarRef> removed;  // no longer listed; still served to rooms that use them
  std::vector<RefusedAvatar> refused;  // refused by this (re)load: new or changed files
  std::vector<DuplicateAvatar> duplicates;  // every file now served as another's (same bytes)
  size_t files = 0;                    // .sca files in the directory now
  size_t served = 0;                   // distinct avatars listed after the reload
  size_t refused_total = 0;            // every refused file in the directory now
  bool changed() const { return !added.empty() || !removed.empty(); }
};

class AvatarStore {
 public:
  using Log = std::function<void(const std::string&)>;

  /// Loads and validates every *.sca in `dir` (sorted by name). Files that fail are refused and
  /// listed; the rest are served. An empty directory gets the procedural demo avatar written into
  /// it when `make_demo_if_empty`. Fails only when the directory cannot be read or made.
  static core::Result<std::unique_ptr<AvatarStore>> open(const std::filesystem::path& dir, bool make_demo_if_empty,
                                                         const Log& log = {}, AvatarReload* report = nullptr);
  /// A store over models already in memory (tests, tools, fuzzers); reload() changes nothing.
  static std::unique_ptr<AvatarStore> from_models(std::vector<std::shared_ptr<const core::Model>> models);

  /// Rescans the directory: new and changed files are validated and served, files gone are no
  /// longer listed (but stay downloadable while a room still uses them). Thread-safe; loading runs
  /// on the caller's thread, outside the store's lock.
  core::Result<AvatarReload> reload();

  /// An avatar a client may join with: a listed one.
  AvatarRef find_listed(const std::string& content_id) const;
  /// A model a client may download: listed, or removed but still used by a participant.
  AvatarRef find(const std::string& content_id) const;
  /// Listed avatars, sorted by file name.
  std::vector<AvatarRef> avatars() const;
  std::vector<RefusedAvatar> refused() const;
  /// Files whose content equals an earlier file's, served once under that one.
  std::vector<DuplicateAvatar> duplicates() const;
  proto::AvatarList list() const;

 private:
  AvatarStore() = default;
  // One file of the directory as last seen: what identifies its version (size, mtime, inode and
  // status-change time, which an edit in place cannot set back), and the avatar or the refusal.
  struct Entry {
    uintmax_t size = 0;
    int64_t mtime_ns = 0, ctime_ns = 0;
    uint64_t inode = 0, device = 0;
    AvatarRef avatar;    // null when refused
    std::string reason;  // why it was refused
  };
  using Scan = std::map<std::string, Entry>;  // by file name
  // Validates the directory's files, reusing `previous` for those whose version is unchanged.
  core::Result<Scan> scan(const Scan& previous, std::vector<RefusedAvatar>& newly_refused) const;
  void install(Scan scan, AvatarReload& report);

  std::filesystem::path dir_;
  Log log_;
  std::mutex reload_mu_;  // one reload at a time; scan() runs under it, outside mu_
  mutable std::mutex mu_;
  Scan files_;
  std::map<std::string, AvatarRef> by_id_;                            // listed, by content id
  std::map<std::string, std::weak_ptr<const HostedAvatar>> retired_;  // removed, by content id
  std::vector<DuplicateAvatar> duplicates_;
};

}  // namespace splatcast::server
