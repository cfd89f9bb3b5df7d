// Loading, validating and reloading the hosted avatars.
#include "splatcast/server/avatar_store.h"

#include <sys/stat.h>

#include <algorithm>
#include <cstring>
#include <set>
#include <system_error>

#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/model_file.h"

namespace splatcast::server {

namespace fs = std::filesystem;

namespace {

AvatarRef make_hosted(std::shared_ptr<const core::Model> model, std::string name, fs::path file) {
  auto avatar = std::make_shared<HostedAvatar>();
  avatar->info.set_content_id(model->content_id());
  avatar->info.set_size_bytes(model->file_bytes().size());
  avatar->info.set_url("/v1/models/" + model->content_id());
  avatar->info.set_name(std::move(name));
  avatar->info.set_num_gaussians(model->counts().num_gaussians);
  avatar->model = std::move(model);
  avatar->file = std::move(file);
  return avatar;
}

}  // namespace

core::Result<std::unique_ptr<AvatarStore>> AvatarStore::open(const fs::path& dir, bool make_demo_if_empty, const Log& log,
                                                             AvatarReload* report) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return core::make_error("avatars directory {}: {}", dir.string(), ec.message());
  auto store = std::unique_ptr<AvatarStore>(new AvatarStore());
  store->dir_ = dir;
  store->log_ = log;
  bool any = false;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".sca") any = true;
  }
  if (ec) return core::make_error("avatars directory {}: {}", dir.string(), ec.message());
  if (!any && make_demo_if_empty) {
    if (log) log(fmt::format("{} has no .sca files: making the procedural demo avatar", dir.string()));
    auto data = core::make_demo_avatar({}, [&](const std::string& line) {
      if (log) log("demo avatar: " + line);
    });
    if (!data) return data.error();
    auto bytes = core::serialize_model(*data);
    if (!bytes) return bytes.error();
    if (auto s = core::write_file_atomic(dir / "demo.sca", *bytes, "demo avatar"); !s) return s.error();
  }
  auto loaded = store->reload();
  if (!loaded) return loaded.error();
  if (report) *report = std::move(loaded).value();
  return store;
}

std::unique_ptr<AvatarStore> AvatarStore::from_models(std::vector<std::shared_ptr<const core::Model>> models) {
  auto store = std::unique_ptr<AvatarStore>(new AvatarStore());
  Scan scan;
  for (size_t i = 0; i < models.size(); ++i) {
    std::string name = models[i]->name();
    Entry e;
    e.avatar = make_hosted(std::move(models[i]), std::move(name), {});
    scan[fmt::format("{:06d}", i)] = std::move(e);  // keeps the given order
  }
  AvatarReload ignored;
  store->install(std::move(scan), ignored);
  return store;
}

core::Result<AvatarStore::Scan> AvatarStore::scan(const Scan& previous, std::vector<RefusedAvatar>& newly_refused) const {
  std::error_code ec;
  std::vector<fs::path> paths;
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    if (entry.path().extension() == ".sca") paths.push_back(entry.path());
  }
  if (ec) return core::make_error("avatars directory {}: {}", dir_.string(), ec.message());
  std::sort(paths.begin(), paths.end());
  Scan next;
  for (const auto& path : paths) {
    const std::string file = path.filename().string();
    Entry e;
    struct stat st {};
    const bool stat_ok = ::stat(path.c_str(), &st) == 0;
    if (stat_ok) {
      e.size = static_cast<uintmax_t>(st.st_size);
      e.mtime_ns = static_cast<int64_t>(st.st_mtim.tv_sec) * 1'000'000'000 + st.st_mtim.tv_nsec;
      e.ctime_ns = static_cast<int64_t>(st.st_ctim.tv_sec) * 1'000'000'000 + st.st_ctim.tv_nsec;
      e.inode = static_cast<uint64_t>(st.st_ino);
      e.device = static_cast<uint64_t>(st.st_dev);
    }
    auto same_version = [&](const Entry& p) {
      return p.size == e.size && p.mtime_ns == e.mtime_ns && p.ctime_ns == e.ctime_ns && p.inode == e.inode && p.device == e.device;
    };
    if (!stat_ok || !S_ISREG(st.st_mode)) {
      e.reason = !stat_ok ? std::string(std::strerror(errno)) : "not a regular file";
    } else if (auto it = previous.find(file); it != previous.end() && same_version(it->second)) {
      next[file] = it->second;  // unchanged: neither validated nor logged again
      continue;
    } else if (auto model = core::ModelReader::load(path)) {
      // A private copy, not a mapping: an operator rewriting the file in place (cp over it, an
      // editor) cannot change the bytes served under this content id, nor truncate them (SIGBUS).
      e.avatar = make_hosted(std::make_shared<const core::Model>(std::move(model).value()), path.stem().string(), path);
    } else {
      // The reader prefixes its errors with the path; the listing names the file once.
      std::string reason = model.message();
      if (const std::string prefix = path.string() + ": "; reason.rfind(prefix, 0) == 0) reason.erase(0, prefix.size());
      e.reason = std::move(reason);
    }
    if (!e.avatar) newly_refused.push_back(RefusedAvatar{file, e.reason});
    next[file] = std::move(e);
  }
  return next;
}

void AvatarStore::install(Scan scan, AvatarReload& report) {
  std::lock_guard lock(mu_);
  std::map<std::string, AvatarRef> by_id;
  std::map<std::string, std::string> first_file;  // by content id
  duplicates_.clear();
  for (const auto& [file, e] : scan) {
    if (!e.avatar) continue;
    // The same bytes twice: served once, under the first file by name; the others are listed.
    auto [it, inserted] = first_file.emplace(e.avatar->info.content_id(), file);
    if (inserted) {
      by_id.emplace(e.avatar->info.content_id(), e.avatar);
    } else {
      duplicates_.push_back(DuplicateAvatar{file, it->second});
    }
  }
  report.duplicates = duplicates_;
  for (const auto& [id, avatar] : by_id) {
    if (!by_id_.count(id)) report.added.push_back(avatar);
    retired_.erase(id);
  }
  for (const auto& [id, avatar] : by_id_) {
    if (!by_id.count(id)) {
      report.removed.push_back(avatar);
      retired_[id] = avatar;
    }
  }
  std::erase_if(retired_, [](const auto& kv) { return kv.second.expired(); });
  by_id_ = std::move(by_id);
  files_ = std::move(scan);
  report.served = by_id_.size();
  report.files = files_.size();
  report.refused_total = static_cast<size_t>(std::count_if(files_.begin(), files_.end(), [](const auto& kv) { return !kv.second.avatar; }));
}

core::Result<AvatarReload> AvatarStore::reload() {
  if (dir_.empty()) return AvatarReload{};
  std::lock_guard reload_lock(reload_mu_);
  Scan previous;
  {
    std::lock_guard lock(mu_);
    previous = files_;
  }
  AvatarReload report;
  const std::vector<DuplicateAvatar> duplicates_before = duplicates();
  auto next = scan(previous, report.refused);
  if (!next) return next.error();
  install(std::move(next).value(), report);
  if (log_) {
    for (const auto& r : report.refused) log_(fmt::format("avatar {} refused: {}", (dir_ / r.file).string(), r.reason));
    for (const auto& a : report.added) {
      log_(fmt::format("avatar {} ({} Gaussians, {:.2f} MB) served as {}", a->file.string(), a->info.num_gaussians(),
                       static_cast<double>(a->info.size_bytes()) / 1e6, a->info.content_id()));
    }
    for (const auto& d : report.duplicates) {
      const bool known = std::any_of(duplicates_before.begin(), duplicates_before.end(),
                                     [&](const DuplicateAvatar& b) { return b.file == d.file && b.same_as == d.same_as; });
      if (known) continue;  // said at an earlier load
      log_(fmt::format("avatar {} has the same content as {}: served once, as {}", (dir_ / d.file).string(), d.same_as, d.same_as));
    }
    for (const auto& a : report.removed) {
      log_(fmt::format("avatar {} ({}) is no longer listed; rooms that use it keep it", a->info.name(), a->info.content_id()));
    }
  }
  return report;
}

AvatarRef AvatarStore::find_listed(const std::string& content_id) const {
  std::lock_guard lock(mu_);
  auto it = by_id_.find(content_id);
  return it == by_id_.end() ? nullptr : it->second;
}

AvatarRef AvatarStore::find(const std::string& content_id) const {
  std::lock_guard lock(mu_);
  if (auto it = by_id_.find(content_id); it != by_id_.end()) return it->second;
  if (auto it = retired_.find(content_id); it != retired_.end()) return it->second.lock();
  return nullptr;
}

std::vector<AvatarRef> AvatarStore::avatars() const {
  std::lock_guard lock(mu_);
  std::vector<AvatarRef> out;
  std::set<std::string> seen;
  for (const auto& [file, e] : files_) {
    if (e.avatar && seen.insert(e.avatar->info.content_id()).second) out.push_back(e.avatar);
  }
  return out;
}

std::vector<RefusedAvatar> AvatarStore::refused() const {
  std::lock_guard lock(mu_);
  std::vector<RefusedAvatar> out;
  for (const auto& [file, e] : files_) {
    if (!e.avatar) out.push_back(RefusedAvatar{file, e.reason});
  }
  return out;
}

std::vector<DuplicateAvatar> AvatarStore::duplicates() const {
  std::lock_guard lock(mu_);
  return duplicates_;
}

proto::AvatarList AvatarStore::list() const {
  proto::AvatarList list;
  for (const auto& a : avatars()) *list.add_avatars() = a->info;
  return list;
}

}  // namespace splatcast::server
