#version 450
#extension GL_GOOGLE_include_directive : require
// Radix sort pass, step 2: a stable scatter. Each element's rank among the equal digits before it
// in its workgroup comes from invocation d walking the group's 256 digits in order and numbering
// those equal to d — no subgroup operations (so any subgroup size works) and only two barriers.
// The output index is the scanned histogram base of (digit, group) plus that rank.
#include "raster_common.glsl"

layout(local_size_x = 256) in;
shared uint s_digit[256];
shared uint s_rank[256];

void main() {
  const uint t = gl_LocalInvocationID.x, i = gl_GlobalInvocationID.x;
  const bool valid = i < pair_count();
  uint lo = 0u, hi = 0u, value = 0u;
  if (valid) {
    lo = keys_lo[pc.src + i];
    hi = keys_hi[pc.src + i];
    value = values[pc.src + i];
  }
  const uint digit = valid ? ((pc.word == 0u ? lo : hi) >> pc.shift) & 255u : 256u;  // 256: no slot
  s_digit[t] = digit;
  barrier();
  uint count = 0u;
  for (uint j = 0u; j < 256u; ++j) {
    if (s_digit[j] == t) {
      s_rank[j] = count;
      ++count;
    }
  }
  barrier();
  if (valid) {
    const uint out_index = pc.dst + hist[digit * counters.sort_groups + gl_WorkGroupID.x] + s_rank[t];
    keys_lo[out_index] = lo;
    keys_hi[out_index] = hi;
    values[out_index] = value;
  }
}
