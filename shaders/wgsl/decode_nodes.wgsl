// Pass 2: node correctives δx_n = Σ_b e_c(n)[b] BS_node[n, b, :].
#include "decode_common.wgsl"

@group(0) @binding(1) var<storage, read> features: array<f32>;
@group(0) @binding(2) var<storage, read_write> node_delta: array<vec4f>;   // [Ns]

@compute @workgroup_size(64)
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
