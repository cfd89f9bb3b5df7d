#version 450
#extension GL_GOOGLE_include_directive : require
// Exclusive prefix sum, step 1: each workgroup scans 256 elements in place and records its total.
#include "raster_common.glsl"

layout(local_size_x = 256) in;
shared uint partial[256];

void main() {
  const uint t = gl_LocalInvocationID.x, i = gl_GlobalInvocationID.x;
  const uint n = scan_count();
  const uint v = i < n ? scan_read(i) : 0u;
  partial[t] = v;
  barrier();
  for (uint step = 1u; step < 256u; step <<= 1) {
    const uint add = t >= step ? partial[t - step] : 0u;
    barrier();
    partial[t] += add;
    barrier();
  }
  if (i < n) scan_write(i, partial[t] - v);
  if (t == 255u) sums[gl_WorkGroupID.x] = partial[255];
}
