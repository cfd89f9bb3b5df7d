// Pass 1: component MLPs, e_c = W1 relu(W0 θ_c + b0) + b1. One workgroup per component, one
// invocation per hidden unit.
#include "decode_common.wgsl"

var<workgroup> hidden: array<f32, 256>;

@compute @workgroup_size(H)
fn main(@builtin(workgroup_id) wg: vec3u, @builtin(local_invocation_id) lid: vec3u) {
  let c = wg.x;
  let h = lid.x;
  let expression = u8_at(OFF_USES_EXPRESSION, c) != 0u;
  var acc = 0.0;
  let row = (c * H + h) * 73u;
  for (var i = 0u; i < 73u; i++) {
    let theta = select(0.0, frame.theta[i], i < 63u || expression);
    acc += f16_at(OFF_MLP_W0, row + i) * theta;
  }
  hidden[h] = max(acc + f16_at(OFF_MLP_B0, c * H + h), 0.0);
  workgroupBarrier();
  for (var b = h; b < B; b += H) {
    var e = 0.0;
    for (var j = 0u; j < H; j++) { e += f16_at(OFF_MLP_W1, (c * B + b) * H + j) * hidden[j]; }
    features[c * B + b] = e + f16_at(OFF_MLP_B1, c * B + b);
  }
}
