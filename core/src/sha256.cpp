// SHA-256 through OpenSSL's EVP interface (hardware-accelerated where the CPU has SHA-NI or AVX2).
#include "splatcast/core/sha256.h"

#include <openssl/evp.h>

#include <cstdio>
#include <cstdlib>

namespace splatcast::core {

Sha256::Sha256() : context_(EVP_MD_CTX_new()) {
  if (!context_ || EVP_DigestInit_ex(context_, EVP_sha256(), nullptr) != 1) {
    std::fprintf(stderr, "fatal: OpenSSL cannot start a SHA-256 digest\n");
    std::abort();
  }
}

Sha256::~Sha256() { EVP_MD_CTX_free(context_); }

void Sha256::update(const void* data, size_t size) {
  if (size == 0) return;  // data may be null for an empty span
  EVP_DigestUpdate(context_, data, size);
}

void Sha256::update(std::span<const std::byte> data) { update(data.data(), data.size()); }

std::array<uint8_t, 32> Sha256::finish() {
  std::array<uint8_t, 32> digest{};
  unsigned int length = 0;
  EVP_DigestFinal_ex(context_, digest.data(), &length);
  EVP_DigestInit_ex(context_, EVP_sha256(), nullptr);  // ready for another message
  return digest;
}

std::string Sha256::hex(std::span<const std::byte> data) {
  Sha256 h;
  h.update(data);
  const auto digest = h.finish();
  static const char* digits = "0123456789abcdef";
  std::string out;
  out.reserve(64);
  for (uint8_t b : digest) {
    out.push_back(digits[b >> 4]);
    out.push_back(digits[b & 15]);
  }
  return out;
}

}  // namespace splatcast::core
