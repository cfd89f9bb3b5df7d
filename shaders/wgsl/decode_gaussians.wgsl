// Pass 3: per-Gaussian correctives (kept sets), position from three nodes, LBS and the world
// covariance Σ = L R diag(s)² Rᵀ Lᵀ, in the order of the CPU reference and decode_gaussians.comp.
#include "decode_common.wgsl"

fn skin_row(j: u32, r: u32) -> vec4f {
  let o = 12u * j + 4u * r;
  return vec4f(frame.skin[o], frame.skin[o + 1u], frame.skin[o + 2u], frame.skin[o + 3u]);
}

@compute @workgroup_size(WG_DECODE_GAUSSIANS_X)
fn main(@builtin(global_invocation_id) gid: vec3u) {
  let k = gid.x;
  if (k >= N) { return; }
  let e0 = u16_at(OFF_COMPONENT, k) * B;

  // Position: x' = x̄ + Σ_j w_kj δx_node
  var dx = vec3f(0.0);
  for (var j = 0u; j < 3u; j++) {
    let node = select(u16_at(OFF_NODE_INDEX, 3u * k + j), u32_at(OFF_NODE_INDEX, 3u * k + j), NODE_INDEX_U32 != 0u);
    dx += f16_at(OFF_NODE_WEIGHT, 3u * k + j) * node_delta[node].xyz;
  }
  let x = f16x3_at(OFF_POSITION, 3u * k) + dx;

  // Blendshape correctives for the kept sets.
  var dq = vec4f(0.0);
  var ds = vec3f(0.0);
  var dc = vec3f(0.0);
  let rr = rows[k];
  let rs = rows[N + k];
  let rc = rows[2u * N + k];
  if (rr != NO_ROW) {
    for (var b = 0u; b < B; b++) {
      let o = (rr * B + b) * 4u;
      dq += features[e0 + b] * vec4f(f16_at(OFF_BS_ROTATION, o), f16_at(OFF_BS_ROTATION, o + 1u),
                                     f16_at(OFF_BS_ROTATION, o + 2u), f16_at(OFF_BS_ROTATION, o + 3u));
    }
  }
  if (rs != NO_ROW) {
    for (var b = 0u; b < B; b++) { ds += features[e0 + b] * f16x3_at(OFF_BS_SCALE, (rs * B + b) * 3u); }
  }
  if (rc != NO_ROW) {
    for (var b = 0u; b < B; b++) { dc += features[e0 + b] * f16x3_at(OFF_BS_COLOR, (rc * B + b) * 3u); }
  }
  var q = vec4f(f16_at(OFF_ROTATION, 4u * k), f16_at(OFF_ROTATION, 4u * k + 1u), f16_at(OFF_ROTATION, 4u * k + 2u),
                f16_at(OFF_ROTATION, 4u * k + 3u)) + dq;
  let n2 = dot(q, q);
  q = select(q * (1.0 / sqrt(n2)), vec4f(1.0, 0.0, 0.0, 0.0), n2 < 1e-24);
  let s = exp(f16x3_at(OFF_LOG_SCALE, 3u * k) + ds);
  let color = max(f16x3_at(OFF_COLOR, 3u * k) + dc, vec3f(0.0));

  // Linear blend skinning: A_k = Σ_m w_km A_joint(km), rows [L | t].
  var a0 = vec4f(0.0);
  var a1 = vec4f(0.0);
  var a2 = vec4f(0.0);
  for (var m = 0u; m < 4u; m++) {
    let j = u8_at(OFF_SKIN_JOINT, 4u * k + m);
    let w = f16_at(OFF_SKIN_WEIGHT, 4u * k + m);
    a0 += w * skin_row(j, 0u);
    a1 += w * skin_row(j, 1u);
    a2 += w * skin_row(j, 2u);
  }
  let qw = q.x;
  let qx = q.y;
  let qy = q.z;
  let qz = q.w;
  // R(q) rows, then M = L R diag(s); Σ = M Mᵀ.
  let r0 = vec3f(1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy - qw * qz), 2.0 * (qx * qz + qw * qy));
  let r1 = vec3f(2.0 * (qx * qy + qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz), 2.0 * (qy * qz - qw * qx));
  let r2 = vec3f(2.0 * (qx * qz - qw * qy), 2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy));
  let m0 = (a0.x * r0 + a0.y * r1 + a0.z * r2) * s;
  let m1 = (a1.x * r0 + a1.y * r1 + a1.z * r2) * s;
  let m2 = (a2.x * r0 + a2.y * r1 + a2.z * r2) * s;

  var g: DecodedGaussian;
  g.mean = array<f32, 3>(dot(a0.xyz, x) + a0.w, dot(a1.xyz, x) + a1.w, dot(a2.xyz, x) + a2.w);
  g.opacity = f16_at(OFF_OPACITY, k);
  g.cov = array<f32, 6>(dot(m0, m0), dot(m0, m1), dot(m0, m2), dot(m1, m1), dot(m1, m2), dot(m2, m2));
  g.pad0 = array<f32, 2>(0.0, 0.0);
  g.color = array<f32, 3>(color.x, color.y, color.z);
  g.pad1 = 0.0;
  decoded[k] = g;
}
