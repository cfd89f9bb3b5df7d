// IEEE 754 binary16 ("f16") conversion: table-driven decode, round-to-nearest-even encode.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace splatcast::core {

namespace detail {
/// 65536-entry table of every f16 bit pattern as f32, decoded the slow obvious way (built once,
/// 256 KiB); tests check half_to_float against it.
const float* half_table();
}  // namespace detail

/// Converts f16 bits to float exactly. Arithmetic rather than a table lookup: a 256 KiB table
/// misses L1 on the decoder's hot path (DESIGN decisions: docs/decisions.md, "f16 decode").
inline float half_to_float(uint16_t bits) {
  const uint32_t sign = static_cast<uint32_t>(bits & 0x8000u) << 16;
  const uint32_t em = bits & 0x7fffu;
  if (em >= 0x7c00u) return std::bit_cast<float>(sign | 0x7f800000u | ((em & 0x3ffu) << 13));  // inf, NaN
  if (em >= 0x0400u) return std::bit_cast<float>(sign | ((em << 13) + ((127u - 15u) << 23)));  // normal
  const float magnitude = static_cast<float>(em) * 5.9604644775390625e-8f;  // subnormal: em · 2^-24, exact
  return sign ? -magnitude : magnitude;
}

/// Converts n f16 values to float (the same results as half_to_float for every bit pattern); SSE2
/// eight at a time on x86-64, where the decoder's hot loop spends its time.
void halves_to_floats(const uint16_t* in, float* out, size_t n);

/// Converts a float to the nearest f16 (ties to even; overflow gives infinity, NaN stays NaN).
uint16_t float_to_half(float value);

/// True when the f16 bit pattern is neither infinite nor NaN.
inline bool half_is_finite(uint16_t bits) { return (bits & 0x7c00u) != 0x7c00u; }

std::vector<uint16_t> floats_to_halves(std::span<const float> values);
std::vector<float> halves_to_floats(std::span<const uint16_t> values);

/// Rounds a float through f16 and back (what a value looks like after f16 export).
inline float round_to_half(float value) { return half_to_float(float_to_half(value)); }

}  // namespace splatcast::core
