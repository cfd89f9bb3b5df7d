// Exclusive prefix sum, step 3: add each 1024-element block's offset.
#include "scan_common.wgsl"

@compute @workgroup_size(WG_SCAN_ADD_X)
fn main(@builtin(workgroup_id) wg: vec3u, @builtin(local_invocation_id) lid: vec3u) {
  let n = scan_count();
  let base = wg.x * SCAN_BLOCK + lid.x;
  let offset = sums[wg.x];
  for (var k = 0u; k < 4u; k++) {
    let i = base + 256u * k;
    if (i < n) { scan_write(i, scan_read(i) + offset); }
  }
}
