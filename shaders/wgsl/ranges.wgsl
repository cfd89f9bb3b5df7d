// Pass 6: each tile's [begin, end) in the sorted pairs.

@compute @workgroup_size(WG_RANGES_X)
fn main(@builtin(global_invocation_id) gid: vec3u) {
  let i = gid.x;
  let n = min(counters.num_pairs, params.pair_capacity);
  if (i >= n) { return; }
  let tile = keys_hi[i];
  if (i == 0u || keys_hi[max(i, 1u) - 1u] != tile) { ranges[2u * tile] = i; }
  if (i == n - 1u || keys_hi[min(i + 1u, n - 1u)] != tile) { ranges[2u * tile + 1u] = i + 1u; }
}
