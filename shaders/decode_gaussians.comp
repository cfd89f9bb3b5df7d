#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 3: per-Gaussian correctives (kept sets), position from three nodes, LBS and the world
// covariance Σ = L R diag(s)² Rᵀ Lᵀ, exactly as the CPU reference orders the arithmetic.
#include "decode_common.glsl"

WORKGROUP_DECODE_GAUSSIANS

float skin_at(uint j, uint c) { return frame.skin[12u * j + c]; }

void main() {
  const uint k = gl_GlobalInvocationID.x;
  if (k >= N) return;
  const uint e0 = u16_at(OFF_COMPONENT, k) * B;

  // Position: x' = x̄ + Σ_j w_kj δx_node
  vec3 dx = vec3(0.0);
  for (uint j = 0u; j < 3u; ++j) {
    const uint node = NODE_INDEX_U32 != 0u ? u32_at(OFF_NODE_INDEX, 3u * k + j) : u16_at(OFF_NODE_INDEX, 3u * k + j);
    const float w = f16_at(OFF_NODE_WEIGHT, 3u * k + j);
    dx += w * vec3(node_delta[4u * node], node_delta[4u * node + 1u], node_delta[4u * node + 2u]);
  }
  const vec3 x = vec3(f16_at(OFF_POSITION, 3u * k), f16_at(OFF_POSITION, 3u * k + 1u), f16_at(OFF_POSITION, 3u * k + 2u)) + dx;

  // Blendshape correctives for the kept sets.
  vec4 dq = vec4(0.0);
  vec3 ds = vec3(0.0), dc = vec3(0.0);
  const uint rr = rows[k], rs = rows[N + k], rc = rows[2u * N + k];
  if (rr != NO_ROW) {
    for (uint b = 0u; b < B; ++b) {
      const uint o = (rr * B + b) * 4u;
      dq += features[e0 + b] * vec4(f16_at(OFF_BS_ROTATION, o), f16_at(OFF_BS_ROTATION, o + 1u),
                                    f16_at(OFF_BS_ROTATION, o + 2u), f16_at(OFF_BS_ROTATION, o + 3u));
    }
  }
  if (rs != NO_ROW) {
    for (uint b = 0u; b < B; ++b) {
      const uint o = (rs * B + b) * 3u;
      ds += features[e0 + b] * vec3(f16_at(OFF_BS_SCALE, o), f16_at(OFF_BS_SCALE, o + 1u), f16_at(OFF_BS_SCALE, o + 2u));
    }
  }
  if (rc != NO_ROW) {
    for (uint b = 0u; b < B; ++b) {
      const uint o = (rc * B + b) * 3u;
      dc += features[e0 + b] * vec3(f16_at(OFF_BS_COLOR, o), f16_at(OFF_BS_COLOR, o + 1u), f16_at(OFF_BS_COLOR, o + 2u));
    }
  }
  vec4 q = vec4(f16_at(OFF_ROTATION, 4u * k), f16_at(OFF_ROTATION, 4u * k + 1u), f16_at(OFF_ROTATION, 4u * k + 2u),
                f16_at(OFF_ROTATION, 4u * k + 3u)) + dq;
  const float n2 = dot(q, q);
  q = n2 < 1e-24 ? vec4(1.0, 0.0, 0.0, 0.0) : q * (1.0 / sqrt(n2));
  const vec3 s = exp(vec3(f16_at(OFF_LOG_SCALE, 3u * k), f16_at(OFF_LOG_SCALE, 3u * k + 1u), f16_at(OFF_LOG_SCALE, 3u * k + 2u)) + ds);
  const vec3 color = max(vec3(f16_at(OFF_COLOR, 3u * k), f16_at(OFF_COLOR, 3u * k + 1u), f16_at(OFF_COLOR, 3u * k + 2u)) + dc, vec3(0.0));

  // Linear blend skinning: A_k = Σ_m w_km A_joint(km), rows [L | t].
  vec4 a0 = vec4(0.0), a1 = vec4(0.0), a2 = vec4(0.0);
  for (uint m = 0u; m < 4u; ++m) {
    const uint j = u8_at(OFF_SKIN_JOINT, 4u * k + m);
    const float w = f16_at(OFF_SKIN_WEIGHT, 4u * k + m);
    a0 += w * vec4(skin_at(j, 0u), skin_at(j, 1u), skin_at(j, 2u), skin_at(j, 3u));
    a1 += w * vec4(skin_at(j, 4u), skin_at(j, 5u), skin_at(j, 6u), skin_at(j, 7u));
    a2 += w * vec4(skin_at(j, 8u), skin_at(j, 9u), skin_at(j, 10u), skin_at(j, 11u));
  }
  const float qw = q.x, qx = q.y, qy = q.z, qz = q.w;
  // R(q) rows, then M = L R diag(s); Σ = M Mᵀ.
  const vec3 r0 = vec3(1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy - qw * qz), 2.0 * (qx * qz + qw * qy));
  const vec3 r1 = vec3(2.0 * (qx * qy + qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz), 2.0 * (qy * qz - qw * qx));
  const vec3 r2 = vec3(2.0 * (qx * qz - qw * qy), 2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy));
  const vec3 m0 = (a0.x * r0 + a0.y * r1 + a0.z * r2) * s;
  const vec3 m1 = (a1.x * r0 + a1.y * r1 + a1.z * r2) * s;
  const vec3 m2 = (a2.x * r0 + a2.y * r1 + a2.z * r2) * s;

  DecodedGaussian g;
  g.mean[0] = dot(a0.xyz, x) + a0.w;
  g.mean[1] = dot(a1.xyz, x) + a1.w;
  g.mean[2] = dot(a2.xyz, x) + a2.w;
  g.opacity = f16_at(OFF_OPACITY, k);
  g.cov[0] = dot(m0, m0);
  g.cov[1] = dot(m0, m1);
  g.cov[2] = dot(m0, m2);
  g.cov[3] = dot(m1, m1);
  g.cov[4] = dot(m1, m2);
  g.cov[5] = dot(m2, m2);
  g.pad0[0] = 0.0;
  g.pad0[1] = 0.0;
  g.color[0] = color.x;
  g.color[1] = color.y;
  g.color[2] = color.z;
  g.pad1 = 0.0;
  decoded[k] = g;
}
