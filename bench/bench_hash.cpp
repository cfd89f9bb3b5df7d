// Content ids and token signatures: OpenSSL's SHA-256 and HMAC (what the product uses) against
// the portable SHA-256 the project wrote by hand before (the baseline), same bytes, same run.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <random>
#include <vector>

#include "bench_common.h"
#include "portable_sha256.h"
#include "splatcast/core/sha256.h"
#include "splatcast/protocol/token.h"

namespace {

using Clock = std::chrono::steady_clock;

template <class F>
double median_ms(int runs, F&& f) {
  std::vector<double> ms;
  for (int i = 0; i < runs; ++i) {
    const auto t0 = Clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

std::string hex(const std::array<uint8_t, 32>& d) {
  std::string s;
  for (uint8_t b : d) s += fmt::format("{:02x}", b);
  return s;
}

}  // namespace

int main() {
  using namespace splatcast;
  // A 20 MB model (the paper's size) of random bytes: hashing does not care what they mean.
  std::vector<std::byte> model(20u << 20);
  std::mt19937_64 rng(7);
  for (size_t i = 0; i + 8 <= model.size(); i += 8) {
    const uint64_t v = rng();
    std::memcpy(model.data() + i, &v, 8);
  }
  std::string openssl_id, portable_id;
  const double openssl_ms = median_ms(9, [&] { openssl_id = core::Sha256::hex(model); });
  const double portable_ms = median_ms(9, [&] {
    bench::PortableSha256 h;
    h.update(model.data(), model.size());
    portable_id = hex(h.finish());
  });
  if (openssl_id != portable_id) {
    fmt::print(stderr, "the two SHA-256 disagree: {} vs {}\n", openssl_id, portable_id);
    return 1;
  }
  // A token verification: one HMAC over the header and payload (about 200 bytes), plus JSON.
  protocol::TokenClaims claims;
  claims.identity = "studio-1";
  claims.room = "demo";
  claims.grants = protocol::kGrantPublish | protocol::kGrantSubscribe;
  claims.issued_at = 1'800'000'000;
  claims.not_before = claims.issued_at;
  claims.expires = claims.issued_at + 3600;
  const std::string secret = "bench-secret-0123456789abcdef0123";
  const std::string token = protocol::issue_token(claims, secret);
  constexpr int kTokens = 20000;
  const double verify_ms = median_ms(5, [&] {
    for (int i = 0; i < kTokens; ++i) {
      if (!protocol::verify_token(token, secret, claims.issued_at + 10)) std::abort();
    }
  });
  const double hmac_ms = median_ms(5, [&] {
    for (int i = 0; i < kTokens; ++i) (void)protocol::hmac_sha256(secret, token);
  });

  fmt::print("bench_hash: median of 9 runs (20 MB) and of 5 runs of {} tokens\n\n", kTokens);
  fmt::print("| what | implementation | ms | MB/s | speed-up |\n|---|---|---:|---:|---:|\n");
  const double mb = static_cast<double>(model.size()) / 1e6;
  fmt::print("| content id of a 20 MB model | portable C++ (before; baseline) | {:.1f} | {:.0f} | 1.00 |\n", portable_ms,
             mb / (portable_ms / 1e3));
  fmt::print("| content id of a 20 MB model | OpenSSL 3 EVP SHA-256 | {:.1f} | {:.0f} | {:.2f} |\n", openssl_ms,
             mb / (openssl_ms / 1e3), portable_ms / openssl_ms);
  fmt::print("\n| what | per call µs |\n|---|---:|\n");
  fmt::print("| HMAC-SHA256 of a token's signing input (OpenSSL) | {:.2f} |\n", 1e3 * hmac_ms / kTokens);
  fmt::print("| verify_token (HS256, JSON claims) | {:.2f} |\n", 1e3 * verify_ms / kTokens);
  return 0;
}
