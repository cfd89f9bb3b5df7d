// Whole-file reads with a size limit, and atomic writes (temporary file + rename).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "splatcast/core/result.h"

namespace splatcast::core {

/// Reads `path` whole; refuses files above `max_bytes` before reading. `what` prefixes errors.
Result<std::vector<std::byte>> read_file_bytes(const std::filesystem::path& path, uint64_t max_bytes, const char* what);

/// Writes `bytes` to `path` through `path`.tmp and a rename, so readers never see a partial file.
Status write_file_atomic(const std::filesystem::path& path, std::span<const std::byte> bytes, const char* what);

}  // namespace splatcast::core
