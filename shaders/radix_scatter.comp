#version 450
#extension GL_GOOGLE_include_directive : require
// Radix sort pass, step 2: a stable scatter. An element's rank among equal digits is the number
// of earlier elements of its workgroup with the same digit: each invocation counts them in the
// group's digits packed four to a word (a zero-byte count of word ^ digit·0x01010101), so there are
// no subgroup operations (any subgroup size works), no atomics and two barriers. The output index
// is the scanned histogram base of (digit, group) plus that rank.
#include "raster_common.glsl"

WORKGROUP_RADIX_SCATTER
shared uint s_digit[256];
shared uint s_packed[64];

// Number of zero bytes in x (exact: no carries cross bytes).
uint zero_bytes(uint x) {
  const uint y = ((x & 0x7f7f7f7fu) + 0x7f7f7f7fu) | x;
  return bitCount(~(y | 0x7f7f7f7fu));
}

void main() {
  const uint t = gl_LocalInvocationID.x, i = gl_GlobalInvocationID.x;
  const bool valid = i < pair_count();  // invalid lanes are the tail of the last group: never counted
  uint lo = 0u, hi = 0u, value = 0u;
  if (valid) {
    lo = keys_lo[pc.src + i];
    hi = keys_hi[pc.src + i];
    value = values[pc.src + i];
  }
  const uint digit = ((pc.word == 0u ? lo : hi) >> pc.shift) & 255u;
  s_digit[t] = digit;
  barrier();
  if (t < 64u) {
    s_packed[t] = s_digit[4u * t] | (s_digit[4u * t + 1u] << 8) | (s_digit[4u * t + 2u] << 16) | (s_digit[4u * t + 3u] << 24);
  }
  barrier();
  if (!valid) return;
  const uint pattern = digit * 0x01010101u;
  const uint full = t >> 2;
  uint rank = 0u;
  for (uint w = 0u; w < full; ++w) rank += zero_bytes(s_packed[w] ^ pattern);
  for (uint r = 4u * full; r < t; ++r) rank += s_digit[r] == digit ? 1u : 0u;
  const uint out_index = pc.dst + hist[digit * counters.sort_groups + gl_WorkGroupID.x] + rank;
  keys_lo[out_index] = lo;
  keys_hi[out_index] = hi;
  values[out_index] = value;
}
