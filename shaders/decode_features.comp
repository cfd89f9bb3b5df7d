#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 1: component MLPs, e_c = W1 relu(W0 θ_c + b0) + b1. One workgroup per component, one
// invocation per hidden unit.
#include "decode_common.glsl"

WORKGROUP_DECODE_FEATURES
shared float hidden[256];

void main() {
  const uint c = gl_WorkGroupID.x;
  const uint h = gl_LocalInvocationID.x;
  const bool expression = u8_at(OFF_USES_EXPRESSION, c) != 0u;
  float acc = 0.0;
  const uint row = (c * H + h) * 73u;
  for (uint i = 0u; i < 73u; ++i) {
    const float theta = (i < 63u || expression) ? frame.theta[i] : 0.0;
    acc += f16_at(OFF_MLP_W0, row + i) * theta;
  }
  hidden[h] = max(acc + f16_at(OFF_MLP_B0, c * H + h), 0.0);
  barrier();
  for (uint b = h; b < B; b += H) {
    float e = 0.0;
    for (uint j = 0u; j < H; ++j) e += f16_at(OFF_MLP_W1, (c * B + b) * H + j) * hidden[j];
    features[c * B + b] = e + f16_at(OFF_MLP_B1, c * B + b);
  }
}
