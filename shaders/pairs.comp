#version 450
#extension GL_GOOGLE_include_directive : require
// The number of keys — (tile, Gaussian) pairs, or visible splats for quads — and the indirect
// dispatch of the per-key passes (and the quads' indirect draw).
#include "raster_common.glsl"

WORKGROUP_PAIRS

void main() {
  const uint last = params.num_gaussians - 1u;
  const uint last_keys = params.quads != 0u ? min(splats[last].tiles, 1u) : splats[last].tiles;
  const uint pairs = offsets[last] + last_keys;
  counters.num_pairs = pairs;
  counters.overflow = pairs > params.pair_capacity ? 1u : 0u;
  const uint groups = (min(pairs, params.pair_capacity) + 255u) / 256u;
  counters.sort_groups = groups;
  counters.dispatch[0] = groups;
  counters.dispatch[1] = 1u;
  counters.dispatch[2] = 1u;
  counters.scan_dispatch[0] = (RADIX_BINS * groups + SCAN_BLOCK - 1u) / SCAN_BLOCK;
  counters.scan_dispatch[1] = 1u;
  counters.scan_dispatch[2] = 1u;
  // Quads: two triangles (six vertices) per visible splat, one instance.
  counters.draw[0] = 6u * min(pairs, params.pair_capacity);
  counters.draw[1] = 1u;
  counters.draw[2] = 0u;
  counters.draw[3] = 0u;
}
