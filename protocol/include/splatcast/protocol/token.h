// HS256 JSON Web Tokens (RFC 7519) for room access: identity, room, grants, exp, nbf.
//
// Claims: {"sub": identity, "room": room or "*" (any room), "grants": ["publish", "subscribe", "record"],
// "iat", "nbf", "exp"} (seconds since the epoch). The header must be {"alg": "HS256"}; any other
// algorithm — "none" above all — is refused, as are tokens without exp, with a signature that does
// not match, expired or not yet valid (with a small clock-skew leeway), and tokens over 4 KiB.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "splatcast/core/result.h"

namespace splatcast::protocol {

enum Grant : uint32_t {
  kGrantPublish = 1u << 0,
  kGrantSubscribe = 1u << 1,
  kGrantRecord = 1u << 2,  // start and stop recordings of the room, list and download them
};

inline constexpr size_t kMaxTokenBytes = 4096;
inline constexpr int64_t kTokenLeewaySeconds = 30;

struct TokenClaims {
  std::string identity;
  std::string room;  // "*" for any room
  uint32_t grants = 0;
  int64_t issued_at = 0;
  int64_t not_before = 0;
  int64_t expires = 0;

  bool allows_room(std::string_view r) const { return room == "*" || room == r; }
};

/// Parses "publish,subscribe" into grant bits; the error names an unknown grant.
core::Result<uint32_t> parse_grants(std::string_view list);
std::string grants_string(uint32_t grants);

std::array<uint8_t, 32> hmac_sha256(std::string_view key, std::string_view message);
std::string base64url_encode(std::string_view bytes);
/// Unpadded base64url; the error says what was wrong.
core::Result<std::string> base64url_decode(std::string_view text);

/// The HS256 secret: the contents of `file` (trailing newlines trimmed) when given, else
/// $SPLATCAST_TOKEN_SECRET, else none (the open mode). Under 16 bytes is an error.
core::Result<std::optional<std::string>> load_token_secret(const std::string& file);

std::string issue_token(const TokenClaims& claims, std::string_view secret);
/// Verifies signature, algorithm and times against `now_seconds`; the error says which check failed.
core::Result<TokenClaims> verify_token(std::string_view token, std::string_view secret, int64_t now_seconds);

/// The token of an `Authorization` header value: "Bearer <token>", the scheme in any case (RFC 9110
/// §11.1), spaces or tabs after it; empty when the header names another scheme or no token.
std::string_view bearer_token(std::string_view authorization);

}  // namespace splatcast::protocol
