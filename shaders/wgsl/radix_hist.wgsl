// Radix sort pass, step 1: each workgroup's 256-bin histogram of the current 8-bit digit, stored
// digit-major (hist[digit × groups + group]) so one exclusive scan gives every (digit, group) its
// output base, stable across groups.
#include "raster_common.wgsl"

@group(0) @binding(4) var<storage, read> counters: Counters;
@group(0) @binding(5) var<storage, read> keys_lo: array<u32>;
@group(0) @binding(6) var<storage, read> keys_hi: array<u32>;
@group(0) @binding(8) var<storage, read_write> hist: array<u32>;
@group(1) @binding(0) var<uniform> pc: Push;

var<workgroup> counts: array<atomic<u32>, 256>;

@compute @workgroup_size(256)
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
