// Exclusive prefix sum, step 2: one workgroup scans the 1024-element blocks' totals in place, 256 at a time.
#include "scan_common.wgsl"

var<workgroup> partial: array<u32, 256>;

@compute @workgroup_size(WG_SCAN_SUMS_X)
fn main(@builtin(local_invocation_id) lid: vec3u) {
  let t = lid.x;
  let blocks = (scan_count() + SCAN_BLOCK - 1u) / SCAN_BLOCK;
  var carry = 0u;
  for (var base = 0u; base < blocks; base += 256u) {
    let v = select(0u, sums[base + t], base + t < blocks);
    partial[t] = v;
    workgroupBarrier();
    for (var step = 1u; step < 256u; step <<= 1u) {
      let add = select(0u, partial[max(t, step) - step], t >= step);
      workgroupBarrier();
      partial[t] += add;
      workgroupBarrier();
    }
    if (base + t < blocks) { sums[base + t] = carry + partial[t] - v; }
    carry += partial[255];
    workgroupBarrier();
  }
}
