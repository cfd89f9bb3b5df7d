// libFuzzer target: the static-file resolver. The oracle: whatever the request path, a file it
// opens lies under the canonical web root — never the secret beside it, never through a symlink
// that points out, never /etc.
#include <fcntl.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string_view>

#include "splatcast/server/static_files.h"

namespace fs = std::filesystem;
using splatcast::server::StaticFile;
using splatcast::server::StaticFiles;

namespace {

// www/{index.html, app.js, src/{index.html, mod.js}, empty/, leak -> ../secret, etc -> /etc,
// alias.js -> app.js} beside secret.txt, made once per process.
const StaticFiles& web_root() {
  static const StaticFiles files = [] {
    const fs::path base = fs::temp_directory_path() / ("splatcast-fuzz-static-" + std::to_string(::getpid()));
    const fs::path root = base / "www";
    fs::create_directories(root / "src");
    fs::create_directories(root / "empty");
    std::ofstream(root / "index.html") << "index";
    std::ofstream(root / "app.js") << "app";
    std::ofstream(root / "src" / "index.html") << "src";
    std::ofstream(root / "src" / "mod.js") << "mod";
    std::ofstream(base / "secret.txt") << "SECRET";
    std::error_code ec;
    fs::create_symlink(base / "secret.txt", root / "leak", ec);
    fs::create_symlink("/etc", root / "etc", ec);
    fs::create_symlink(root / "app.js", root / "alias.js", ec);
    auto opened = StaticFiles::open(root);
    if (!opened) std::abort();
    return std::move(opened).value();
  }();
  return files;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const StaticFiles& files = web_root();
  auto result = files.resolve(std::string_view(reinterpret_cast<const char*>(data), size));
  if (auto* file = std::get_if<StaticFile>(&result)) {
    char link[64];
    std::snprintf(link, sizeof(link), "/proc/self/fd/%d", file->fd());
    const fs::path opened = fs::read_symlink(link);
    if (!files.contains(opened)) {
      std::fprintf(stderr, "opened %s, outside the web root %s\n", opened.c_str(), files.root().c_str());
      std::abort();
    }
    char head[6] = {};
    if (::pread(file->fd(), head, sizeof(head), 0) == 6 && std::string_view(head, 6) == "SECRET") std::abort();
  }
  return 0;
}
