#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 5: one key per (tile, Gaussian): tile id and depth bits (depth > 0, so its bits sort as a
// float), value the Gaussian index — or, for quads, one depth key per visible splat. Emitted in
// index order, so a stable sort breaks ties by index.
#include "raster_common.glsl"

WORKGROUP_EMIT

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= params.num_gaussians) return;
  const ProjectedSplat s = splats[i];
  if (s.tiles == 0u) return;
  uint o = offsets[i];
  const uint depth = floatBitsToUint(s.depth);
  if (params.quads != 0u) {
    // One key per splat: its depth, the float's own bits or quantised over the visible range
    // (monotonic, so the order is the depth order up to ties, which a stable sort keeps by index).
    uint key = depth;
    if (params.key_bits < 32u) {
      const float lo = uintBitsToFloat(counters.depth_min), hi = uintBitsToFloat(counters.depth_max);
      const float top = float((1u << params.key_bits) - 1u);
      const float scale = hi > lo ? top / (hi - lo) : 0.0;
      key = uint(min((s.depth - lo) * scale, top));
    }
    if (o < params.pair_capacity) {
      keys_lo[o] = key;
      values[o] = i;
    }
    return;
  }
  for (int ty = s.v0 / int(TILE); ty <= s.v1 / int(TILE); ++ty) {
    for (int tx = s.u0 / int(TILE); tx <= s.u1 / int(TILE); ++tx) {
      if (o < params.pair_capacity) {
        keys_lo[o] = depth;
        keys_hi[o] = uint(ty) * params.tiles_x + uint(tx);
        values[o] = i;
      }
      ++o;
    }
  }
}
