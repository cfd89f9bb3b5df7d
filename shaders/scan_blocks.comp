#version 450
#extension GL_GOOGLE_include_directive : require
// Exclusive prefix sum, step 1: each workgroup scans 1024 elements in place (four per invocation:
// a serial prefix, then a shared-memory scan of the 256 partial totals) and records its total.
#include "raster_common.glsl"

WORKGROUP_SCAN_BLOCKS
shared uint partial[256];

void main() {
  const uint t = gl_LocalInvocationID.x;
  const uint base = gl_WorkGroupID.x * SCAN_BLOCK + 4u * t;
  const uint n = scan_count();
  uint v[4];
  uint sum = 0u;
  for (uint k = 0u; k < 4u; ++k) {
    v[k] = base + k < n ? scan_read(base + k) : 0u;
    sum += v[k];
  }
  partial[t] = sum;
  barrier();
  for (uint step = 1u; step < 256u; step <<= 1) {
    const uint add = t >= step ? partial[t - step] : 0u;
    barrier();
    partial[t] += add;
    barrier();
  }
  uint running = partial[t] - sum;
  for (uint k = 0u; k < 4u; ++k) {
    if (base + k < n) scan_write(base + k, running);
    running += v[k];
  }
  if (t == 255u) sums[gl_WorkGroupID.x] = partial[255];
}
