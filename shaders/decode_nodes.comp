#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 2: node correctives δx_n = Σ_b e_c(n)[b] BS_node[n, b, :].
#include "decode_common.glsl"

WORKGROUP_DECODE_NODES

void main() {
  const uint n = gl_GlobalInvocationID.x;
  if (n >= NS) return;
  const uint c = u16_at(OFF_NODE_COMPONENT, n);
  vec3 d = vec3(0.0);
  for (uint b = 0u; b < B; ++b) {
    const float e = features[c * B + b];
    const uint r = (n * B + b) * 3u;
    d += e * vec3(f16_at(OFF_BS_NODE, r), f16_at(OFF_BS_NODE, r + 1u), f16_at(OFF_BS_NODE, r + 2u));
  }
  node_delta[4u * n] = d.x;
  node_delta[4u * n + 1u] = d.y;
  node_delta[4u * n + 2u] = d.z;
  node_delta[4u * n + 3u] = 0.0;
}
