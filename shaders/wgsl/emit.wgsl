// Pass 5: one key per (tile, Gaussian): tile id and depth bits (depth > 0, so its bits sort as a
// float), value the Gaussian index — or, for quads, one depth key per visible splat. Emitted in
// index order, so a stable sort breaks ties by index.

@compute @workgroup_size(WG_EMIT_X)
fn main(@builtin(global_invocation_id) gid: vec3u) {
  let i = gid.x;
  if (i >= params.num_gaussians) { return; }
  let s = splats[i];
  if (s.tiles == 0u) { return; }
  var o = offsets[i];
  let depth = bitcast<u32>(s.depth);
  if (params.quads != 0u) {
    // One key per splat: the float's bits, or the depth quantised over the visible range
    // (monotonic: the depth order up to ties, which the stable sort keeps by index).
    var key = depth;
    if (params.key_bits < 32u) {
      let lo = bitcast<f32>(counters.depth_min);
      let hi = bitcast<f32>(counters.depth_max);
      let top = f32((1u << params.key_bits) - 1u);
      let scale = select(0.0, top / (hi - lo), hi > lo);
      key = u32(min((s.depth - lo) * scale, top));
    }
    if (o < params.pair_capacity) {
      keys_lo[o] = key;
      values[o] = i;
    }
    return;
  }
  for (var ty = s.v0 / i32(TILE); ty <= s.v1 / i32(TILE); ty++) {
    for (var tx = s.u0 / i32(TILE); tx <= s.u1 / i32(TILE); tx++) {
      if (o < params.pair_capacity) {
        keys_lo[o] = depth;
        keys_hi[o] = u32(ty) * params.tiles_x + u32(tx);
        values[o] = i;
      }
      o++;
    }
  }
}
