// Pass 4: projection, culling, radius and tiles touched — the CPU's project_gaussian, op for op.
// With quads: one key per visible splat, and the visible depth range (reduced in the workgroup,
// then one atomic per workgroup on the counters, viewed as words).

var<workgroup> s_depth_min: atomic<u32>;
var<workgroup> s_depth_max: atomic<u32>;

@compute @workgroup_size(WG_PROJECT_X)
fn main(@builtin(global_invocation_id) gid: vec3u, @builtin(local_invocation_index) t: u32) {
  if (t == 0u) {
    atomicStore(&s_depth_min, 0xffffffffu);
    atomicStore(&s_depth_max, 0u);
  }
  workgroupBarrier();
  project(gid.x);
  workgroupBarrier();
  if (t == 0u && params.quads != 0u && atomicLoad(&s_depth_max) != 0u) {
    atomicMin(&counter_words[Counters_depth_min_word], atomicLoad(&s_depth_min));
    atomicMax(&counter_words[Counters_depth_max_word], atomicLoad(&s_depth_max));
  }
}

fn project(i: u32) {
  if (i >= params.num_gaussians) { return; }
  let g = gaussians[i];
  offsets[i] = 0u;
  splats[i].tiles = 0u;
  let opacity = g.opacity;
  if (!(opacity >= MIN_ALPHA)) { return; }
  let R = params.rotation;
  let x = R[0] * g.mean[0] + R[1] * g.mean[1] + R[2] * g.mean[2] + params.translation[0];
  let y = R[3] * g.mean[0] + R[4] * g.mean[1] + R[5] * g.mean[2] + params.translation[1];
  let z = R[6] * g.mean[0] + R[7] * g.mean[1] + R[8] * g.mean[2] + params.translation[2];
  if (!(z >= NEAR_PLANE)) { return; }
  let fx = params.fx;
  let fy = params.fy;
  let tx = clamp(x / z, -params.lim_x, params.lim_x);
  let ty = clamp(y / z, -params.lim_y, params.lim_y);
  let j00 = fx / z;
  let j02 = -fx * tx / z;
  let j11 = fy / z;
  let j12 = -fy * ty / z;
  var tm: array<f32, 6>;
  for (var c = 0u; c < 3u; c++) {
    tm[c] = j00 * R[c] + j02 * R[6u + c];
    tm[3u + c] = j11 * R[3u + c] + j12 * R[6u + c];
  }
  let sigma = array<f32, 9>(g.cov[0], g.cov[1], g.cov[2], g.cov[1], g.cov[3], g.cov[4], g.cov[2], g.cov[4], g.cov[5]);
  var ts: array<f32, 6>;
  for (var row = 0u; row < 2u; row++) {
    for (var c = 0u; c < 3u; c++) {
      ts[3u * row + c] = tm[3u * row] * sigma[c] + tm[3u * row + 1u] * sigma[3u + c] + tm[3u * row + 2u] * sigma[6u + c];
    }
  }
  let a = ts[0] * tm[0] + ts[1] * tm[1] + ts[2] * tm[2] + COVARIANCE_BLUR;
  let b = ts[0] * tm[3] + ts[1] * tm[4] + ts[2] * tm[5];
  let c = ts[3] * tm[3] + ts[4] * tm[4] + ts[5] * tm[5] + COVARIANCE_BLUR;
  let det = a * c - b * b;
  if (!(det > 0.0)) { return; }
  let mid = 0.5 * (a + c);
  let lambda_max = mid + sqrt(max(mid * mid - det, 0.0));
  let radius = ceil(3.0 * sqrt(lambda_max));
  let mx = fx * x / z + params.cx;
  let my = fy * y / z + params.cy;
  let fu0 = ceil(mx - radius - 0.5);
  let fu1 = floor(mx + radius - 0.5);
  let fv0 = ceil(my - radius - 0.5);
  let fv1 = floor(my + radius - 0.5);
  let w1 = f32(params.width - 1u);
  let h1 = f32(params.height - 1u);
  if (!(fu1 >= 0.0 && fv1 >= 0.0 && fu0 <= w1 && fv0 <= h1)) { return; }
  var s: ProjectedSplat;
  s.mean_x = mx;
  s.mean_y = my;
  s.conic = array<f32, 3>(c / det, -b / det, a / det);
  s.depth = z;
  s.opacity = opacity;
  s.color = g.color;
  s.u0 = i32(max(fu0, 0.0));
  s.u1 = i32(min(fu1, w1));
  s.v0 = i32(max(fv0, 0.0));
  s.v1 = i32(min(fv1, h1));
  s.tiles = u32(s.u1 / i32(TILE) - s.u0 / i32(TILE) + 1) * u32(s.v1 / i32(TILE) - s.v0 / i32(TILE) + 1);
  s.pad0 = 0u;
  splats[i] = s;
  // The keys this splat emits: one per tile touched, or one (quads).
  offsets[i] = select(s.tiles, 1u, params.quads != 0u);
  if (params.quads != 0u) {
    atomicMin(&s_depth_min, bitcast<u32>(z));
    atomicMax(&s_depth_max, bitcast<u32>(z));
  }
}
