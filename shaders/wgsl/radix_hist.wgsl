// Radix sort pass, step 1: each workgroup's 256-bin histogram of the current 8-bit digit, stored
// digit-major (hist[digit × groups + group]) so one exclusive scan gives every (digit, group) its
// output base, stable across groups.

var<workgroup> counts: array<atomic<u32>, 256>;

@compute @workgroup_size(WG_RADIX_HIST_X)
fn main(@builtin(workgroup_id) wg: vec3u, @builtin(local_invocation_id) lid: vec3u, @builtin(global_invocation_id) gid: vec3u) {
  let t = lid.x;
  let i = gid.x;
  atomicStore(&counts[t], 0u);
  workgroupBarrier();
  if (i < min(counters.num_pairs, params.pair_capacity)) {
    let key = select(keys_hi[pc.src + i], keys_lo[pc.src + i], pc.word == 0u);
    atomicAdd(&counts[(key >> pc.shift) & 255u], 1u);
  }
  workgroupBarrier();
  hist[t * counters.sort_groups + wg.x] = atomicLoad(&counts[t]);
}
