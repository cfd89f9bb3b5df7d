#version 450
#extension GL_GOOGLE_include_directive : require
// The number of (tile, Gaussian) pairs and the indirect dispatch of the per-pair passes.
#include "raster_common.glsl"

layout(local_size_x = 1) in;

void main() {
  const uint last = params.num_gaussians - 1u;
  const uint pairs = offsets[last] + splats[last].tiles;
  counters.num_pairs = pairs;
  counters.overflow = pairs > params.pair_capacity ? 1u : 0u;
  const uint groups = (min(pairs, params.pair_capacity) + 255u) / 256u;
  counters.sort_groups = groups;
  counters.dispatch[0] = groups;
  counters.dispatch[1] = 1u;
  counters.dispatch[2] = 1u;
  counters.scan_dispatch[0] = (256u * groups + 1023u) / 1024u;
  counters.scan_dispatch[1] = 1u;
  counters.scan_dispatch[2] = 1u;
}
