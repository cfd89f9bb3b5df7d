// Loading the hosted avatars.
#include "splatcast/server/avatar_store.h"

#include <algorithm>
#include <system_error>

#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/model_file.h"

namespace splatcast::server {

namespace fs = std::filesystem;

core::Result<AvatarStore> AvatarStore::load(const fs::path& dir, bool make_demo_if_empty,
                                            const std::function<void(const std::string&)>& log) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return core::make_error("avatars directory {}: {}", dir.string(), ec.message());
  auto list_models = [&] {
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (entry.is_regular_file() && entry.path().extension() == ".sca") files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    return files;
  };
  auto files = list_models();
  if (ec) return core::make_error("avatars directory {}: {}", dir.string(), ec.message());
  if (files.empty() && make_demo_if_empty) {
    if (log) log(fmt::format("{} has no .sca files: making the procedural demo avatar", dir.string()));
    auto data = core::make_demo_avatar({}, [&](const std::string& line) {
      if (log) log("demo avatar: " + line);
    });
    if (!data) return data.error();
    auto bytes = core::serialize_model(*data);
    if (!bytes) return bytes.error();
    if (auto s = core::write_file_atomic(dir / "demo.sca", *bytes, "demo avatar"); !s) return s.error();
    files = list_models();
  }
  AvatarStore store;
  for (const auto& file : files) {
    auto model = core::ModelReader::open(file);
    if (!model) return core::make_error("{}: {}", file.string(), model.message());
    store.add(std::make_shared<const core::Model>(std::move(model).value()), file.stem().string());
  }
  return store;
}

AvatarStore AvatarStore::from_models(std::vector<std::shared_ptr<const core::Model>> models) {
  AvatarStore store;
  for (auto& m : models) {
    std::string name = m->name();
    store.add(std::move(m), std::move(name));
  }
  return store;
}

void AvatarStore::add(std::shared_ptr<const core::Model> model, std::string name) {
  if (by_id_.count(model->content_id())) return;  // the same bytes under two names: serve once
  HostedAvatar avatar;
  avatar.info.set_content_id(model->content_id());
  avatar.info.set_size_bytes(model->file_bytes().size());
  avatar.info.set_url("/v1/models/" + model->content_id());
  avatar.info.set_name(std::move(name));
  avatar.info.set_num_gaussians(model->counts().num_gaussians);
  avatar.model = std::move(model);
  by_id_[avatar.info.content_id()] = avatars_.size();
  avatars_.push_back(std::move(avatar));
}

const HostedAvatar* AvatarStore::find(const std::string& content_id) const {
  auto it = by_id_.find(content_id);
  return it == by_id_.end() ? nullptr : &avatars_[it->second];
}

proto::AvatarList AvatarStore::list() const {
  proto::AvatarList list;
  for (const auto& a : avatars_) *list.add_avatars() = a.info;
  return list;
}

}  // namespace splatcast::server
