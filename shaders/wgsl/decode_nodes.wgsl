// Pass 2: node correctives δx_n = Σ_b e_c(n)[b] BS_node[n, b, :].
#include "decode_common.wgsl"

@compute @workgroup_size(WG_DECODE_NODES_X)
fn main(@builtin(global_invocation_id) gid: vec3u) {
  let n = gid.x;
  if (n >= NS) { return; }
  let c = u16_at(OFF_NODE_COMPONENT, n);
  var d = vec3f(0.0);
  for (var b = 0u; b < B; b++) {
    d += features[c * B + b] * f16x3_at(OFF_BS_NODE, (n * B + b) * 3u);
  }
  node_delta[n] = vec4f(d, 0.0);
}
