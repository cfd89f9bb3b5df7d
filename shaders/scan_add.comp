#version 450
#extension GL_GOOGLE_include_directive : require
// Exclusive prefix sum, step 3: add each 1024-element block's offset.
#include "raster_common.glsl"

WORKGROUP_SCAN_ADD

void main() {
  const uint n = scan_count();
  const uint base = gl_WorkGroupID.x * SCAN_BLOCK + gl_LocalInvocationID.x;
  const uint offset = sums[gl_WorkGroupID.x];
  for (uint k = 0u; k < 4u; ++k) {
    const uint i = base + 256u * k;
    if (i < n) scan_write(i, scan_read(i) + offset);
  }
}
