// The web root's static files: a request path resolved segment by segment onto a file that lies
// under the root, or refused. Nothing outside the root is ever opened (see docs/decisions.md,
// "Static files").
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "splatcast/core/result.h"

namespace splatcast::server {

/// An open file of the web root: the descriptor (owned), its size and canonical path.
class StaticFile {
 public:
  StaticFile() = default;
  StaticFile(int fd, uint64_t size, std::filesystem::path path) : fd_(fd), size_(size), path_(std::move(path)) {}
  StaticFile(StaticFile&& other) noexcept;
  StaticFile& operator=(StaticFile&& other) noexcept;
  StaticFile(const StaticFile&) = delete;
  StaticFile& operator=(const StaticFile&) = delete;
  ~StaticFile();

  /// Gives up ownership of the descriptor (to a response body that closes it).
  int release();
  int fd() const { return fd_; }
  uint64_t size() const { return size_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  int fd_ = -1;
  uint64_t size_ = 0;
  std::filesystem::path path_;
};

/// Why a request path was not served: 400 (the path itself is malformed or hostile) or 404 (no
/// such file under the root, which is also the answer for anything that resolves outside it).
struct StaticRefusal {
  int status;
  std::string reason;
};

class StaticFiles {
 public:
  static constexpr size_t kMaxPathBytes = 1024;    // the request path, before decoding
  static constexpr size_t kMaxSegments = 16;
  static constexpr size_t kMaxSegmentBytes = 255;  // one decoded segment (NAME_MAX)

  /// `root` must be a directory; it is canonicalised (symlinks resolved) once, here.
  static core::Result<StaticFiles> open(const std::filesystem::path& root);

  /// Resolves the path part of a request target ("/src/app.js", no query) and opens the file.
  /// A directory answers with its index.html. Every refusal names its reason.
  std::variant<StaticFile, StaticRefusal> resolve(std::string_view request_path) const;

  const std::filesystem::path& root() const { return root_; }
  /// Whether the canonical `path` is the root or lies beneath it (component by component).
  bool contains(const std::filesystem::path& path) const;

 private:
  explicit StaticFiles(std::filesystem::path root) : root_(std::move(root)) {}
  std::variant<StaticFile, StaticRefusal> open_under_root(const std::filesystem::path& joined, bool allow_directory) const;
  std::filesystem::path root_;
};

/// Decodes one path segment's %XX escapes (once) and checks the result: refused when an escape
/// is malformed, or the segment is empty, "." or "..", starts with '.', holds '/', '\\', '%', NUL
/// or another control character, or is not valid UTF-8 (overlong forms and surrogates included).
core::Result<std::string> decode_path_segment(std::string_view raw);

/// Whether `bytes` is well-formed UTF-8 (no overlong encodings, surrogates or values past U+10FFFF).
bool valid_utf8(std::string_view bytes);

}  // namespace splatcast::server
