#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 6: each tile's [begin, end) in the sorted pairs.
#include "raster_common.glsl"

WORKGROUP_RANGES

void main() {
  const uint i = gl_GlobalInvocationID.x;
  const uint n = pair_count();
  if (i >= n) return;
  const uint tile = keys_hi[i];
  if (i == 0u || keys_hi[i - 1u] != tile) ranges[2u * tile] = i;
  if (i == n - 1u || keys_hi[i + 1u] != tile) ranges[2u * tile + 1u] = i + 1u;
}
