#version 450
#extension GL_GOOGLE_include_directive : require
// Exclusive prefix sum, step 2: one workgroup scans the 1024-element blocks' totals in place, 256 at a time.
#include "raster_common.glsl"

WORKGROUP_SCAN_SUMS
shared uint partial[256];

void main() {
  const uint t = gl_LocalInvocationID.x;
  const uint blocks = (scan_count() + SCAN_BLOCK - 1u) / SCAN_BLOCK;
  uint carry = 0u;
  for (uint base = 0u; base < blocks; base += 256u) {
    const uint v = base + t < blocks ? sums[base + t] : 0u;
    partial[t] = v;
    barrier();
    for (uint step = 1u; step < 256u; step <<= 1) {
      const uint add = t >= step ? partial[t - step] : 0u;
      barrier();
      partial[t] += add;
      barrier();
    }
    if (base + t < blocks) sums[base + t] = carry + partial[t] - v;
    carry += partial[255];
    barrier();
  }
}
