// Exclusive prefix sum, step 1: each workgroup scans 1024 elements in place (four per invocation:
// a serial prefix, then a shared-memory scan of the 256 partial totals) and records its total.
#include "scan_common.wgsl"

var<workgroup> partial: array<u32, 256>;

@compute @workgroup_size(WG_SCAN_BLOCKS_X)
fn main(@builtin(workgroup_id) wg: vec3u, @builtin(local_invocation_id) lid: vec3u) {
  let t = lid.x;
  let base = wg.x * SCAN_BLOCK + 4u * t;
  let n = scan_count();
  var v: array<u32, 4>;
  var sum = 0u;
  for (var k = 0u; k < 4u; k++) {
    v[k] = select(0u, scan_read(base + k), base + k < n);
    sum += v[k];
  }
  partial[t] = sum;
  workgroupBarrier();
  for (var step = 1u; step < 256u; step <<= 1u) {
    let add = select(0u, partial[max(t, step) - step], t >= step);
    workgroupBarrier();
    partial[t] += add;
    workgroupBarrier();
  }
  var running = partial[t] - sum;
  for (var k = 0u; k < 4u; k++) {
    if (base + k < n) { scan_write(base + k, running); }
    running += v[k];
  }
  if (t == 255u) { sums[wg.x] = partial[255]; }
}
