// binary16 conversion tables and the round-to-nearest-even encoder.
#include "splatcast/core/half.h"

#include <bit>
#include <cmath>
#include <memory>

#if defined(__x86_64__)
#include <cpuid.h>
#include <immintrin.h>
#endif

namespace splatcast::core {
namespace detail {

static float decode_half_slow(uint16_t h) {
  const uint32_t sign = (h >> 15) & 1u;
  const uint32_t exponent = (h >> 10) & 0x1fu;
  const uint32_t mantissa = h & 0x3ffu;
  float magnitude;
  if (exponent == 0) {
    magnitude = std::ldexp(static_cast<float>(mantissa), -24);
  } else if (exponent == 31) {
    magnitude = mantissa == 0 ? INFINITY : NAN;
  } else {
    magnitude = std::ldexp(static_cast<float>(mantissa | 0x400u), static_cast<int>(exponent) - 25);
  }
  return sign ? -magnitude : magnitude;
}

const float* half_table() {
  static const std::unique_ptr<float[]> table = [] {
    auto t = std::make_unique<float[]>(65536);
    for (uint32_t i = 0; i < 65536; ++i) t[i] = decode_half_slow(static_cast<uint16_t>(i));
    return t;
  }();
  return table.get();
}

}  // namespace detail

#if defined(__x86_64__)
// F16C converts eight halves in one instruction; used when the CPU has it (checked once).
__attribute__((target("avx,f16c"))) static size_t halves_to_floats_f16c(const uint16_t* in, float* out, size_t n) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    _mm256_storeu_ps(out + i, _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i))));
  }
  return i;
}

// CPUID leaf 1: ECX bit 29 F16C, bit 28 AVX, bit 27 OSXSAVE; XCR0 must enable the XMM and YMM state.
static bool cpu_has_f16c() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return false;
  const bool f16c = (c >> 29) & 1u, avx = (c >> 28) & 1u, osxsave = (c >> 27) & 1u;
  if (!(f16c && avx && osxsave)) return false;
  unsigned lo = 0, hi = 0;
  __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
  return (lo & 6u) == 6u;
}

static const bool kHasF16c = cpu_has_f16c();
#endif

void halves_to_floats(const uint16_t* in, float* out, size_t n) {
  size_t i = 0;
#if defined(__x86_64__)
  if (kHasF16c) {
    i = halves_to_floats_f16c(in, out, n);
    for (; i < n; ++i) out[i] = half_to_float(in[i]);
    return;
  }
#endif
#if defined(__SSE2__)
  // Normal numbers re-bias the exponent (+112 << 23), inf/NaN re-bias twice to reach 0xff, and
  // subnormals are em · 2^-24 exactly (integer to float, then scale).
  const __m128i mask_em = _mm_set1_epi32(0x7fff), mask_sign = _mm_set1_epi32(0x8000);
  const __m128i rebias = _mm_set1_epi32((127 - 15) << 23), inf_edge = _mm_set1_epi32(0x7bff);
  const __m128i normal_edge = _mm_set1_epi32(0x0400);
  const __m128 sub_scale = _mm_set1_ps(5.9604644775390625e-8f);
  const __m128i zero = _mm_setzero_si128();
  auto four = [&](__m128i h) {
    const __m128i em = _mm_and_si128(h, mask_em);
    const __m128i sign = _mm_slli_epi32(_mm_and_si128(h, mask_sign), 16);
    __m128i normal = _mm_add_epi32(_mm_slli_epi32(em, 13), rebias);
    normal = _mm_add_epi32(normal, _mm_and_si128(_mm_cmpgt_epi32(em, inf_edge), rebias));
    const __m128i sub = _mm_castps_si128(_mm_mul_ps(_mm_cvtepi32_ps(em), sub_scale));
    const __m128i is_sub = _mm_cmplt_epi32(em, normal_edge);
    const __m128i bits = _mm_or_si128(_mm_and_si128(is_sub, sub), _mm_andnot_si128(is_sub, normal));
    return _mm_castsi128_ps(_mm_or_si128(bits, sign));
  };
  for (; i + 8 <= n; i += 8) {
    const __m128i h = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i));
    _mm_storeu_ps(out + i, four(_mm_unpacklo_epi16(h, zero)));
    _mm_storeu_ps(out + i + 4, four(_mm_unpackhi_epi16(h, zero)));
  }
#endif
  for (; i < n; ++i) out[i] = half_to_float(in[i]);
}

uint16_t float_to_half(float value) {
  const uint32_t bits = std::bit_cast<uint32_t>(value);
  const uint32_t sign = (bits >> 16) & 0x8000u;
  const uint32_t abs = bits & 0x7fffffffu;
  if (abs >= 0x7f800000u) {  // inf or NaN
    return static_cast<uint16_t>(sign | 0x7c00u | (abs > 0x7f800000u ? 0x200u : 0u));
  }
  if (abs >= 0x477ff000u) return static_cast<uint16_t>(sign | 0x7c00u);  // rounds to >= 65520: inf
  if (abs < 0x38800000u) {  // below the smallest normal half: subnormal or zero
    if (abs < 0x33000000u) return static_cast<uint16_t>(sign);  // < 2^-25 rounds to zero
    const uint32_t exponent = abs >> 23;
    const uint32_t mantissa = (abs & 0x7fffffu) | 0x800000u;
    const uint32_t shift = 126u - exponent;  // 14..24
    uint32_t half_mantissa = mantissa >> shift;
    const uint32_t remainder = mantissa & ((1u << shift) - 1u);
    const uint32_t halfway = 1u << (shift - 1u);
    if (remainder > halfway || (remainder == halfway && (half_mantissa & 1u))) ++half_mantissa;
    return static_cast<uint16_t>(sign | half_mantissa);
  }
  uint32_t half_bits = ((abs >> 13) - (112u << 10));
  const uint32_t remainder = abs & 0x1fffu;
  if (remainder > 0x1000u || (remainder == 0x1000u && (half_bits & 1u))) ++half_bits;
  return static_cast<uint16_t>(sign | half_bits);
}

std::vector<uint16_t> floats_to_halves(std::span<const float> values) {
  std::vector<uint16_t> out(values.size());
  for (size_t i = 0; i < values.size(); ++i) out[i] = float_to_half(values[i]);
  return out;
}

std::vector<float> halves_to_floats(std::span<const uint16_t> values) {
  std::vector<float> out(values.size());
  halves_to_floats(values.data(), out.data(), values.size());
  return out;
}

}  // namespace splatcast::core
