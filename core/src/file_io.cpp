// File helpers shared by every format's reader and writer.
#include "splatcast/core/file_io.h"

#include <fstream>

namespace splatcast::core {

Result<std::vector<std::byte>> read_file_bytes(const std::filesystem::path& path, uint64_t max_bytes, const char* what) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return make_error("{}: cannot stat {}: {}", what, path.string(), ec.message());
  if (size > max_bytes) return make_error("{}: {} is {} bytes, above the {}-byte limit", what, path.string(), size, max_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error("{}: cannot open {}", what, path.string());
  std::vector<std::byte> bytes(size);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  if (in.gcount() != static_cast<std::streamsize>(size)) return make_error("{}: short read from {}", what, path.string());
  return bytes;
}

Status write_file_atomic(const std::filesystem::path& path, std::span<const std::byte> bytes, const char* what) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return make_error("{}: cannot create {}", what, tmp.string());
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) return make_error("{}: write to {} failed", what, tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return make_error("{}: cannot rename {} to {}: {}", what, tmp.string(), path.string(), ec.message());
  return ok_status();
}

}  // namespace splatcast::core
