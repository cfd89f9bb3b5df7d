// Exclusive prefix sums over offsets[num_gaussians] (target 0) or hist[RADIX_BINS × sort_groups] (target 1);
// the bindings and the push uniform come from the contract (bindings_scan_*.wgsl).

fn scan_count() -> u32 { return select(RADIX_BINS * counters.sort_groups, params.num_gaussians, pc.scan_target == 0u); }
fn scan_read(i: u32) -> u32 { if (pc.scan_target == 0u) { return offsets[i]; } return hist[i]; }
fn scan_write(i: u32, v: u32) { if (pc.scan_target == 0u) { offsets[i] = v; } else { hist[i] = v; } }
