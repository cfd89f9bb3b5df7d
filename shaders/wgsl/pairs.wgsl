// The number of keys — (tile, Gaussian) pairs, or visible splats for quads — and the indirect
// dispatch of the per-key passes (and the quads' indirect draw).

@compute @workgroup_size(WG_PAIRS_X)
fn main() {
  let last = params.num_gaussians - 1u;
  let last_keys = select(splats[last].tiles, min(splats[last].tiles, 1u), params.quads != 0u);
  let pairs = offsets[last] + last_keys;
  counters.num_pairs = pairs;
  counters.overflow = select(0u, 1u, pairs > params.pair_capacity);
  let groups = (min(pairs, params.pair_capacity) + 255u) / 256u;
  counters.sort_groups = groups;
  counters.dispatch = array<u32, 3>(groups, 1u, 1u);
  counters.scan_dispatch = array<u32, 3>((RADIX_BINS * groups + SCAN_BLOCK - 1u) / SCAN_BLOCK, 1u, 1u);
  // Quads: two triangles (six vertices) per visible splat, one instance.
  counters.draw = array<u32, 4>(6u * min(pairs, params.pair_capacity), 1u, 0u, 0u);
}
