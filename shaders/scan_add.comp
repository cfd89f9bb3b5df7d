#version 450
#extension GL_GOOGLE_include_directive : require
// Exclusive prefix sum, step 3: add each block's offset.
#include "raster_common.glsl"

layout(local_size_x = 256) in;

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i < scan_count()) scan_write(i, scan_read(i) + sums[gl_WorkGroupID.x]);
}
