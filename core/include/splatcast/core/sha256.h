// SHA-256 (FIPS 180-4), used as the content id of model files.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace splatcast::core {

class Sha256 {
 public:
  Sha256();
  void update(std::span<const std::byte> data);
  void update(const void* data, size_t size);
  std::array<uint8_t, 32> finish();

  /// Lower-case hex digest of `data`.
  static std::string hex(std::span<const std::byte> data);

 private:
  void compress(const uint8_t* block);
  std::array<uint32_t, 8> state_;
  std::array<uint8_t, 64> buffer_{};
  uint64_t total_bytes_ = 0;
  size_t buffered_ = 0;
};

}  // namespace splatcast::core
