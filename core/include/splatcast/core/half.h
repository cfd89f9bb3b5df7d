// IEEE 754 binary16 ("f16") conversion: table-driven decode, round-to-nearest-even encode.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace splatcast::core {

namespace detail {
/// 65536-entry table of every f16 bit pattern as f32 (built once, 256 KiB).
const float* half_table();
}  // namespace detail

/// Converts f16 bits to float exactly.
inline float half_to_float(uint16_t bits) { return detail::half_table()[bits]; }

/// Converts a float to the nearest f16 (ties to even; overflow gives infinity, NaN stays NaN).
uint16_t float_to_half(float value);

/// True when the f16 bit pattern is neither infinite nor NaN.
inline bool half_is_finite(uint16_t bits) { return (bits & 0x7c00u) != 0x7c00u; }

std::vector<uint16_t> floats_to_halves(std::span<const float> values);
std::vector<float> halves_to_floats(std::span<const uint16_t> values);

/// Rounds a float through f16 and back (what a value looks like after f16 export).
inline float round_to_half(float value) { return half_to_float(float_to_half(value)); }

}  // namespace splatcast::core
