// The number of (tile, Gaussian) pairs and the indirect dispatch of the per-pair passes.
#include "raster_common.wgsl"

@group(0) @binding(2) var<storage, read> splats: array<ProjectedSplat>;
@group(0) @binding(3) var<storage, read> offsets: array<u32>;
@group(0) @binding(4) var<storage, read_write> counters: Counters;

@compute @workgroup_size(1)
fn main() {
  let last = params.num_gaussians - 1u;
  let pairs = offsets[last] + splats[last].tiles;
  counters.num_pairs = pairs;
  counters.overflow = select(0u, 1u, pairs > params.pair_capacity);
  let groups = (min(pairs, params.pair_capacity) + 255u) / 256u;
  counters.sort_groups = groups;
  counters.dispatch = array<u32, 3>(groups, 1u, 1u);
  counters.scan_dispatch = array<u32, 3>((256u * groups + 1023u) / 1024u, 1u, 1u);
}
