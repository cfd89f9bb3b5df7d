#version 450
#extension GL_GOOGLE_include_directive : require
// Radix sort pass, step 2: a stable scatter. The workgroup sorts its 256 elements by the digit
// with eight 1-bit splits (shared-memory scans, no subgroup operations, so any subgroup size
// works), then each element's rank among equal digits in the group is its position minus the
// digit's first position, added to the scanned histogram base.
#include "raster_common.glsl"

layout(local_size_x = 256) in;
shared uint s_digit[256];
shared uint s_slot[256];   // index of the element within the group
shared uint s_scan[256];
shared uint s_first[256];

void main() {
  const uint t = gl_LocalInvocationID.x, i = gl_GlobalInvocationID.x;
  const uint n = pair_count();
  const bool valid = i < n;
  uint lo = 0u, hi = 0u, value = 0u;
  if (valid) {
    lo = keys_lo[pc.src + i];
    hi = keys_hi[pc.src + i];
    value = values[pc.src + i];
  }
  const uint key = pc.word == 0u ? lo : hi;
  uint digit = valid ? (key >> pc.shift) & 255u : 255u;  // invalid lanes are the group's tail: stay last
  uint slot = t;
  for (uint bit = 0u; bit < 8u; ++bit) {
    const uint zero = ((digit >> bit) & 1u) == 0u ? 1u : 0u;
    s_scan[t] = zero;
    barrier();
    for (uint step = 1u; step < 256u; step <<= 1) {
      const uint add = t >= step ? s_scan[t - step] : 0u;
      barrier();
      s_scan[t] += add;
      barrier();
    }
    const uint zeros_before = s_scan[t] - zero, total_zeros = s_scan[255];
    const uint position = zero == 1u ? zeros_before : total_zeros + (t - zeros_before);
    barrier();
    s_digit[position] = digit;
    s_slot[position] = slot;
    barrier();
    digit = s_digit[t];
    slot = s_slot[t];
    barrier();
  }
  // Now lane t holds the group's t-th element in (digit, original order).
  s_first[t] = 256u;
  barrier();
  if (t == 0u || s_digit[t - 1u] != digit) s_first[digit] = t;
  barrier();
  // Move the key and value of the element in this lane's sorted position.
  const uint src_index = gl_WorkGroupID.x * 256u + slot;
  if (src_index < n) {
    const uint base = hist[digit * counters.sort_groups + gl_WorkGroupID.x];
    const uint out_index = pc.dst + base + (t - s_first[digit]);
    keys_lo[out_index] = keys_lo[pc.src + src_index];
    keys_hi[out_index] = keys_hi[pc.src + src_index];
    values[out_index] = values[pc.src + src_index];
  }
}
