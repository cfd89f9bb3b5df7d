// The raster passes (DESIGN §5): bindings and push constants from the contract
// (raster_bindings.glsl, generated from contract/contract.def), and the scans' shared helpers.
#include "raster_bindings.glsl"

uint pair_count() { return min(counters.num_pairs, params.pair_capacity); }
uint scan_count() { return pc.scan_target == 0u ? params.num_gaussians : RADIX_BINS * counters.sort_groups; }
uint scan_read(uint i) { return pc.scan_target == 0u ? offsets[i] : hist[i]; }
void scan_write(uint i, uint v) {
  if (pc.scan_target == 0u) offsets[i] = v; else hist[i] = v;
}
