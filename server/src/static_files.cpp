// Request path → file under the web root, refusing everything else.
#include "splatcast/server/static_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace splatcast::server {

namespace fs = std::filesystem;

StaticFile::StaticFile(StaticFile&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), size_(other.size_), path_(std::move(other.path_)) {}

StaticFile& StaticFile::operator=(StaticFile&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    size_ = other.size_;
    path_ = std::move(other.path_);
  }
  return *this;
}

StaticFile::~StaticFile() {
  if (fd_ >= 0) ::close(fd_);
}

int StaticFile::release() { return std::exchange(fd_, -1); }

bool valid_utf8(std::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<uint8_t>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t length;
    uint32_t value, min;
    if ((c & 0xe0) == 0xc0) {
      length = 2, value = c & 0x1fu, min = 0x80;
    } else if ((c & 0xf0) == 0xe0) {
      length = 3, value = c & 0x0fu, min = 0x800;
    } else if ((c & 0xf8) == 0xf0) {
      length = 4, value = c & 0x07u, min = 0x10000;
    } else {
      return false;  // a continuation byte first, or 0xf8..0xff
    }
    if (i + length > s.size()) return false;
    for (size_t k = 1; k < length; ++k) {
      const auto cc = static_cast<uint8_t>(s[i + k]);
      if ((cc & 0xc0) != 0x80) return false;
      value = (value << 6) | (cc & 0x3fu);
    }
    if (value < min || value > 0x10ffff || (value >= 0xd800 && value <= 0xdfff)) return false;
    i += length;
  }
  return true;
}

core::Result<std::string> decode_path_segment(std::string_view raw) {
  auto hex = [](char h) -> int {
    if (h >= '0' && h <= '9') return h - '0';
    if (h >= 'a' && h <= 'f') return h - 'a' + 10;
    if (h >= 'A' && h <= 'F') return h - 'A' + 10;
    return -1;
  };
  std::string out;
  out.reserve(raw.size());
  for (size_t i = 0; i < raw.size(); ++i) {
    if (raw[i] != '%') {
      out += raw[i];
      continue;
    }
    if (i + 2 >= raw.size()) return core::make_error("malformed percent-escape");
    const int hi = hex(raw[i + 1]), lo = hex(raw[i + 2]);
    if (hi < 0 || lo < 0) return core::make_error("malformed percent-escape");
    out += static_cast<char>(hi * 16 + lo);
    i += 2;
  }
  if (out.empty()) return core::make_error("empty segment");
  if (out.size() > StaticFiles::kMaxSegmentBytes) return core::make_error("segment longer than {} bytes", StaticFiles::kMaxSegmentBytes);
  if (out == "." || out == "..") return core::make_error("dot segment");
  if (out[0] == '.') return core::make_error("hidden file");
  for (size_t k = 0; k < out.size(); ++k) {
    const auto c = static_cast<uint8_t>(out[k]);
    if (c == '/') return core::make_error("encoded slash");
    if (c == '\\') return core::make_error("backslash");
    // A '%' of the name itself ("100%.txt", asked as "100%25.txt") is only a character: names are
    // opened as they are, never decoded again. One that starts another escape is double encoding.
    if (c == '%' && k + 2 < out.size() && hex(out[k + 1]) >= 0 && hex(out[k + 2]) >= 0) {
      return core::make_error("percent-escape after decoding (double encoding)");
    }
    if (c < 0x20 || c == 0x7f) return core::make_error("control character 0x{:02x}", c);
  }
  if (!valid_utf8(out)) return core::make_error("not valid UTF-8");
  return out;
}

core::Result<StaticFiles> StaticFiles::open(const fs::path& root) {
  char* real = ::realpath(root.c_str(), nullptr);
  if (!real) return core::make_error("web root {}: {}", root.string(), std::strerror(errno));
  fs::path canonical(real);
  std::free(real);
  std::error_code ec;
  if (!fs::is_directory(canonical, ec)) return core::make_error("web root {}: not a directory", root.string());
  return StaticFiles(std::move(canonical));
}

bool StaticFiles::contains(const fs::path& path) const {
  auto p = path.begin();
  for (auto r = root_.begin(); r != root_.end(); ++r, ++p) {
    if (p == path.end() || *p != *r) return false;
  }
  return true;
}

std::variant<StaticFile, StaticRefusal> StaticFiles::open_under_root(const fs::path& joined, bool allow_directory) const {
  const StaticRefusal missing{404, "no such file"};
  // Resolve every symlink, then check the canonical result, then open that (refusing a symlink
  // swapped in since), then check what was opened: the descriptor's own path.
  char* real = ::realpath(joined.c_str(), nullptr);
  if (!real) return missing;
  fs::path canonical(real);
  std::free(real);
  if (!contains(canonical)) return StaticRefusal{404, "resolves outside the web root"};
  const int fd = ::open(canonical.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return missing;
  StaticFile file(fd, 0, canonical);
  struct stat st {};
  if (::fstat(fd, &st) != 0) return missing;
  char link[64];
  std::snprintf(link, sizeof(link), "/proc/self/fd/%d", fd);
  std::vector<char> target(PATH_MAX + 1);
  const ssize_t n = ::readlink(link, target.data(), PATH_MAX);
  if (n <= 0 || !contains(fs::path(std::string(target.data(), static_cast<size_t>(n))))) {
    return StaticRefusal{404, "resolves outside the web root"};
  }
  if (S_ISDIR(st.st_mode)) {
    if (!allow_directory) return missing;
    return open_under_root(canonical / "index.html", false);
  }
  if (!S_ISREG(st.st_mode)) return StaticRefusal{404, "not a regular file"};
  // Opened non-blocking so that a FIFO could not hang the open; reads of regular files ignore it.
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  return StaticFile(file.release(), static_cast<uint64_t>(st.st_size), std::move(canonical));
}

std::variant<StaticFile, StaticRefusal> StaticFiles::resolve(std::string_view request_path) const {
  if (request_path.empty() || request_path[0] != '/') return StaticRefusal{400, "the path must start with '/'"};
  if (request_path.size() > kMaxPathBytes) {
    return StaticRefusal{400, fmt::format("the path is {} bytes (at most {})", request_path.size(), kMaxPathBytes)};
  }
  // Split on '/' before decoding, so that an encoded slash stays inside its segment (and is refused).
  std::vector<std::string_view> raw;
  std::string_view rest = request_path.substr(1);
  for (;;) {
    const size_t slash = rest.find('/');
    raw.push_back(rest.substr(0, slash));
    if (slash == std::string_view::npos) break;
    rest.remove_prefix(slash + 1);
  }
  // A trailing '/' (and "/" itself) asks for the directory's index.
  const bool directory = raw.back().empty();
  if (directory) raw.pop_back();
  if (raw.size() > kMaxSegments) return StaticRefusal{400, fmt::format("more than {} path segments", kMaxSegments)};
  fs::path joined = root_;
  for (size_t i = 0; i < raw.size(); ++i) {
    auto segment = decode_path_segment(raw[i]);
    if (!segment) return StaticRefusal{400, fmt::format("path segment {}: {}", i + 1, segment.message())};
    joined /= *segment;
  }
  if (directory) joined /= "index.html";
  return open_under_root(joined, !directory);
}

}  // namespace splatcast::server
