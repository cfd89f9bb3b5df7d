// Exclusive prefix sums over offsets[num_gaussians] (target 0) or hist[256 × sort_groups] (target 1).
#include "raster_common.wgsl"

@group(0) @binding(3) var<storage, read_write> offsets: array<u32>;
@group(0) @binding(4) var<storage, read> counters: Counters;
@group(0) @binding(8) var<storage, read_write> hist: array<u32>;
@group(0) @binding(9) var<storage, read_write> sums: array<u32>;
@group(1) @binding(0) var<uniform> pc: Push;

fn scan_count() -> u32 { return select(256u * counters.sort_groups, params.num_gaussians, pc.target_ == 0u); }
fn scan_read(i: u32) -> u32 { if (pc.target_ == 0u) { return offsets[i]; } return hist[i]; }
fn scan_write(i: u32, v: u32) { if (pc.target_ == 0u) { offsets[i] = v; } else { hist[i] = v; } }
