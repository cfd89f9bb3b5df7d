// SHA-256 (FIPS 180-4), the content id of model files: OpenSSL's implementation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

struct evp_md_ctx_st;

namespace splatcast::core {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void update(std::span<const std::byte> data);
  void update(const void* data, size_t size);
  /// The digest of everything updated so far; the hash then starts over.
  std::array<uint8_t, 32> finish();

  /// Lower-case hex digest of `data`.
  static std::string hex(std::span<const std::byte> data);

 private:
  evp_md_ctx_st* context_;
};

}  // namespace splatcast::core
