// Pass 7: one workgroup per 16x16 tile, one invocation per pixel; the tile's splats are loaded
// 256 at a time into workgroup memory and blended front to back by the §5 rule. Workgroup memory
// is packed to 11 KiB so it fits WebGPU's guaranteed 16 KiB.

var<workgroup> s_geom: array<vec4f, 256>;    // mean_x, mean_y, opacity, conic a
var<workgroup> s_conic: array<vec4f, 256>;   // conic b, conic c, red, green
var<workgroup> s_blue: array<f32, 256>;
var<workgroup> s_bounds: array<vec2u, 256>;  // u0 | u1 << 16, v0 | v1 << 16
var<workgroup> s_done: atomic<u32>;
var<workgroup> s_range: vec2u;

@compute @workgroup_size(WG_RASTER_X, WG_RASTER_Y)
fn main(@builtin(workgroup_id) wg: vec3u, @builtin(global_invocation_id) gid: vec3u, @builtin(local_invocation_index) t: u32) {
  let tile = wg.y * params.tiles_x + wg.x;
  let u = gid.x;
  let v = gid.y;
  let inside = u < params.width && v < params.height;
  let px = f32(u) + 0.5;
  let py = f32(v) + 0.5;
  if (t == 0u) { s_range = vec2u(ranges[2u * tile], ranges[2u * tile + 1u]); }
  let range = workgroupUniformLoad(&s_range);
  var color = vec3f(0.0);
  var transmittance = 1.0;
  var done = !inside;
  for (var base = range.x; base < range.y; base += 256u) {
    if (t == 0u) { atomicStore(&s_done, 0u); }
    if (base + t < range.y) {
      let s = splats[values[base + t]];
      s_geom[t] = vec4f(s.mean_x, s.mean_y, s.opacity, s.conic[0]);
      s_conic[t] = vec4f(s.conic[1], s.conic[2], s.color[0], s.color[1]);
      s_blue[t] = s.color[2];
      s_bounds[t] = vec2u(u32(s.u0) | (u32(s.u1) << 16u), u32(s.v0) | (u32(s.v1) << 16u));
    }
    workgroupBarrier();
    let count = min(256u, range.y - base);
    for (var g = 0u; g < count && !done; g++) {
      let bd = s_bounds[g];
      if (u < (bd.x & 0xffffu) || u > (bd.x >> 16u) || v < (bd.y & 0xffffu) || v > (bd.y >> 16u)) { continue; }
      let geom = s_geom[g];
      let conic = s_conic[g];
      let dx = px - geom.x;
      let dy = py - geom.y;
      let power = -0.5 * (geom.w * dx * dx + conic.y * dy * dy) - conic.x * dx * dy;
      let alpha = min(MAX_ALPHA, geom.z * exp(power));
      if (alpha < MIN_ALPHA) { continue; }
      let next = transmittance * (1.0 - alpha);
      if (next < MIN_TRANSMITTANCE) {
        done = true;
        break;
      }
      color += transmittance * alpha * vec3f(conic.z, conic.w, s_blue[g]);
      transmittance = next;
    }
    if (done) { atomicAdd(&s_done, 1u); }
    workgroupBarrier();
    if (workgroupUniformLoad(&s_done) == 256u) { break; }
  }
  if (inside) {
    let c = color + transmittance * vec3f(params.background[0], params.background[1], params.background[2]);
    let q = vec3u(floor(255.0 * clamp(c, vec3f(0.0), vec3f(1.0)) + 0.5));
    image[v * params.width + u] = q.x | (q.y << 8u) | (q.z << 16u) | (255u << 24u);
  }
}
