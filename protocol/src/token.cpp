// HS256 JWT issue and verification: the JWT rules here, HMAC-SHA256 from OpenSSL.
#include "splatcast/protocol/token.h"

#include <nlohmann/json.hpp>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "splatcast/core/file_io.h"

namespace splatcast::protocol {
namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

int decode_char(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '-') return 62;
  if (c == '_') return 63;
  return -1;
}

// The lengths are public (a signature is always 43 characters); the bytes are compared in
// constant time by OpenSSL.
bool constant_time_equal(std::string_view a, std::string_view b) {
  return a.size() == b.size() && CRYPTO_memcmp(a.data(), b.data(), a.size()) == 0;
}

std::string signature_of(std::string_view signing_input, std::string_view secret) {
  const auto mac = hmac_sha256(secret, signing_input);
  return base64url_encode(std::string_view(reinterpret_cast<const char*>(mac.data()), mac.size()));
}

}  // namespace

core::Result<uint32_t> parse_grants(std::string_view list) {
  uint32_t grants = 0;
  while (!list.empty()) {
    const size_t comma = list.find(',');
    const std::string_view item = list.substr(0, comma);
    if (item == "publish") {
      grants |= kGrantPublish;
    } else if (item == "subscribe") {
      grants |= kGrantSubscribe;
    } else if (item == "record") {
      grants |= kGrantRecord;
    } else if (!item.empty()) {
      return core::make_error("unknown grant '{}' (use publish, subscribe, record)", item);
    }
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return grants;
}

std::string grants_string(uint32_t grants) {
  std::string s;
  if (grants & kGrantPublish) s += "publish";
  if (grants & kGrantSubscribe) s += s.empty() ? "subscribe" : ",subscribe";
  if (grants & kGrantRecord) s += s.empty() ? "record" : ",record";
  return s.empty() ? "none" : s;
}

std::array<uint8_t, 32> hmac_sha256(std::string_view key, std::string_view message) {
  std::array<uint8_t, 32> mac{};
  unsigned int length = 0;
  // An empty key or message may come with a null data pointer; OpenSSL wants a valid one.
  static const unsigned char kEmpty = 0;
  const auto* k = key.empty() ? &kEmpty : reinterpret_cast<const unsigned char*>(key.data());
  const auto* m = message.empty() ? &kEmpty : reinterpret_cast<const unsigned char*>(message.data());
  if (!HMAC(EVP_sha256(), k, static_cast<int>(key.size()), m, message.size(), mac.data(), &length) || length != mac.size()) {
    std::fprintf(stderr, "fatal: OpenSSL HMAC-SHA256 failed\n");
    std::abort();
  }
  return mac;
}

std::string base64url_encode(std::string_view bytes) {
  std::string out;
  out.reserve((bytes.size() * 4 + 2) / 3);
  size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const uint32_t v = (static_cast<uint8_t>(bytes[i]) << 16) | (static_cast<uint8_t>(bytes[i + 1]) << 8) |
                       static_cast<uint8_t>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const size_t rest = bytes.size() - i;
  if (rest > 0) {
    uint32_t v = static_cast<uint32_t>(static_cast<uint8_t>(bytes[i])) << 16;
    if (rest == 2) v |= static_cast<uint32_t>(static_cast<uint8_t>(bytes[i + 1])) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    if (rest == 2) out += kAlphabet[(v >> 6) & 63];
  }
  return out;
}

core::Result<std::string> base64url_decode(std::string_view text) {
  if (text.size() % 4 == 1) return core::make_error("base64url: impossible length {}", text.size());
  std::string out;
  out.reserve(text.size() * 3 / 4);
  uint32_t acc = 0;
  int bits = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    const int v = decode_char(text[i]);
    if (v < 0) return core::make_error("base64url: character {} is not in the alphabet", i);
    acc = (acc << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((acc >> bits) & 0xff);
    }
  }
  return out;
}

core::Result<std::optional<std::string>> load_token_secret(const std::string& file) {
  std::string secret;
  if (!file.empty()) {
    auto bytes = core::read_file_bytes(file, 4096, "secret file");
    if (!bytes) return bytes.error();
    secret.assign(reinterpret_cast<const char*>(bytes->data()), bytes->size());
    while (!secret.empty() && (secret.back() == '\n' || secret.back() == '\r' || secret.back() == ' ')) secret.pop_back();
  } else if (const char* env = std::getenv("SPLATCAST_TOKEN_SECRET"); env && *env) {
    secret = env;
  } else {
    return std::optional<std::string>();
  }
  if (secret.size() < 16) {
    return core::make_error("the token secret is {} bytes; use at least 16 (32 random bytes are best)", secret.size());
  }
  return std::optional<std::string>(std::move(secret));
}

std::string issue_token(const TokenClaims& claims, std::string_view secret) {
  nlohmann::json grants = nlohmann::json::array();
  if (claims.grants & kGrantPublish) grants.push_back("publish");
  if (claims.grants & kGrantSubscribe) grants.push_back("subscribe");
  if (claims.grants & kGrantRecord) grants.push_back("record");
  const nlohmann::json payload = {{"sub", claims.identity}, {"room", claims.room}, {"grants", grants},
                                  {"iat", claims.issued_at},  {"nbf", claims.not_before}, {"exp", claims.expires}};
  const std::string input = base64url_encode(R"({"alg":"HS256","typ":"JWT"})") + "." + base64url_encode(payload.dump());
  return input + "." + signature_of(input, secret);
}

core::Result<TokenClaims> verify_token(std::string_view token, std::string_view secret, int64_t now_seconds) {
  if (token.empty()) return core::make_error("token: missing");
  if (token.size() > kMaxTokenBytes) return core::make_error("token: {} bytes (at most {})", token.size(), kMaxTokenBytes);
  const size_t dot1 = token.find('.');
  const size_t dot2 = dot1 == std::string_view::npos ? dot1 : token.find('.', dot1 + 1);
  if (dot2 == std::string_view::npos || token.find('.', dot2 + 1) != std::string_view::npos) {
    return core::make_error("token: not three dot-separated parts");
  }
  auto header_text = base64url_decode(token.substr(0, dot1));
  if (!header_text) return core::make_error("token header: {}", header_text.message());
  const auto header = nlohmann::json::parse(*header_text, nullptr, false);
  if (!header.is_object() || !header.contains("alg") || !header["alg"].is_string()) {
    return core::make_error("token header: not a JSON object with \"alg\"");
  }
  const std::string alg = header["alg"].get<std::string>();
  if (alg != "HS256") return core::make_error("token: algorithm '{}' refused (only HS256)", alg);
  // The signature is checked before anything in the payload is believed.
  const std::string expected = signature_of(token.substr(0, dot2), secret);
  if (!constant_time_equal(expected, token.substr(dot2 + 1))) return core::make_error("token: signature does not match");

  auto payload_text = base64url_decode(token.substr(dot1 + 1, dot2 - dot1 - 1));
  if (!payload_text) return core::make_error("token payload: {}", payload_text.message());
  const auto payload = nlohmann::json::parse(*payload_text, nullptr, false);
  if (!payload.is_object()) return core::make_error("token payload: not a JSON object");
  TokenClaims claims;
  auto get_string = [&](const char* key, std::string& out) -> core::Status {
    if (!payload.contains(key) || !payload[key].is_string()) return core::make_error("token: claim '{}' missing or not a string", key);
    out = payload[key].get<std::string>();
    return core::ok_status();
  };
  auto get_time = [&](const char* key, int64_t& out, bool required) -> core::Status {
    if (!payload.contains(key)) {
      if (required) return core::make_error("token: claim '{}' missing", key);
      return core::ok_status();
    }
    if (!payload[key].is_number_integer()) return core::make_error("token: claim '{}' is not an integer", key);
    out = payload[key].get<int64_t>();
    return core::ok_status();
  };
  if (auto s = get_string("sub", claims.identity); !s) return s.error();
  if (auto s = get_string("room", claims.room); !s) return s.error();
  if (auto s = get_time("exp", claims.expires, true); !s) return s.error();
  if (auto s = get_time("nbf", claims.not_before, false); !s) return s.error();
  if (auto s = get_time("iat", claims.issued_at, false); !s) return s.error();
  if (!payload.contains("grants") || !payload["grants"].is_array()) return core::make_error("token: claim 'grants' missing or not an array");
  for (const auto& g : payload["grants"]) {
    if (!g.is_string()) return core::make_error("token: a grant is not a string");
    auto bits = parse_grants(g.get<std::string>());
    if (!bits) return core::make_error("token: {}", bits.message());
    claims.grants |= *bits;
  }
  if (now_seconds >= claims.expires + kTokenLeewaySeconds) {
    return core::make_error("token: expired {} s ago", now_seconds - claims.expires);
  }
  if (now_seconds + kTokenLeewaySeconds < claims.not_before) {
    return core::make_error("token: not valid for another {} s", claims.not_before - now_seconds);
  }
  return claims;
}

std::string_view bearer_token(std::string_view authorization) {
  constexpr std::string_view kScheme = "bearer";
  if (authorization.size() <= kScheme.size()) return {};
  for (size_t i = 0; i < kScheme.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(authorization[i])) != kScheme[i]) return {};
  }
  std::string_view rest = authorization.substr(kScheme.size());
  if (rest.front() != ' ' && rest.front() != '\t') return {};
  while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
  while (!rest.empty() && (rest.back() == ' ' || rest.back() == '\t')) rest.remove_suffix(1);
  return rest;
}

}  // namespace splatcast::protocol
