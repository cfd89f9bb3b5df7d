// The avatars a server hosts: every .sca in a directory, validated at start, served by content id.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "splatcast/core/model.h"
#include "splatcast/core/result.h"
#include "splatcast/session.pb.h"

namespace splatcast::server {

struct HostedAvatar {
  std::shared_ptr<const core::Model> model;
  proto::AvatarInfo info;
};

class AvatarStore {
 public:
  /// Loads and validates every *.sca in `dir` (sorted by name). A file that fails validation stops
  /// the start with its error; an empty directory gets the procedural demo avatar written into it
  /// when `make_demo_if_empty` (progress lines go to `log`).
  static core::Result<AvatarStore> load(const std::filesystem::path& dir, bool make_demo_if_empty,
                                        const std::function<void(const std::string&)>& log = {});
  /// A store over models already in memory (tests, tools).
  static AvatarStore from_models(std::vector<std::shared_ptr<const core::Model>> models);

  const HostedAvatar* find(const std::string& content_id) const;
  const std::vector<HostedAvatar>& avatars() const { return avatars_; }
  proto::AvatarList list() const;

 private:
  void add(std::shared_ptr<const core::Model> model, std::string name);
  std::vector<HostedAvatar> avatars_;
  std::map<std::string, size_t> by_id_;
};

}  // namespace splatcast::server
