// Specialization constants and bindings of the decode passes (DESIGN §4). Sizes and the word
// offsets of the model's tensors are specialization constants: set once per loaded model.
#include "gpu_layouts.glsl"

layout(constant_id = 0) const uint N = 1;    // Gaussians
layout(constant_id = 1) const uint G = 1;    // components
layout(constant_id = 2) const uint B = 16;   // feature size
layout(constant_id = 3) const uint H = 32;   // hidden size (also the features pass's workgroup size)
layout(constant_id = 4) const uint NS = 1;   // control nodes
layout(constant_id = 5) const uint NODE_INDEX_U32 = 0;
layout(constant_id = 10) const uint OFF_POSITION = 0;
layout(constant_id = 11) const uint OFF_ROTATION = 0;
layout(constant_id = 12) const uint OFF_LOG_SCALE = 0;
layout(constant_id = 13) const uint OFF_COLOR = 0;
layout(constant_id = 14) const uint OFF_OPACITY = 0;
layout(constant_id = 15) const uint OFF_COMPONENT = 0;
layout(constant_id = 16) const uint OFF_SKIN_JOINT = 0;
layout(constant_id = 17) const uint OFF_SKIN_WEIGHT = 0;
layout(constant_id = 18) const uint OFF_NODE_INDEX = 0;
layout(constant_id = 19) const uint OFF_NODE_WEIGHT = 0;
layout(constant_id = 20) const uint OFF_USES_EXPRESSION = 0;
layout(constant_id = 21) const uint OFF_MLP_W0 = 0;
layout(constant_id = 22) const uint OFF_MLP_B0 = 0;
layout(constant_id = 23) const uint OFF_MLP_W1 = 0;
layout(constant_id = 24) const uint OFF_MLP_B1 = 0;
layout(constant_id = 25) const uint OFF_BS_ROTATION = 0;
layout(constant_id = 26) const uint OFF_BS_SCALE = 0;
layout(constant_id = 27) const uint OFF_BS_COLOR = 0;
layout(constant_id = 28) const uint OFF_NODE_COMPONENT = 0;
layout(constant_id = 29) const uint OFF_BS_NODE = 0;

const uint NO_ROW = 0xffffffffu;

layout(std430, binding = 0) readonly buffer Frame { FrameInputs frame; };
layout(std430, binding = 1) buffer Features { float features[]; };       // [G, B]
layout(std430, binding = 2) buffer NodeDelta { float node_delta[]; };    // [Ns, 4]
layout(std430, binding = 3) writeonly buffer Decoded { DecodedGaussian decoded[]; };
layout(std430, binding = 4) readonly buffer Model { uint model_words[]; };
layout(std430, binding = 5) readonly buffer Rows { uint rows[]; };       // [3, N] kept row or NO_ROW

#include "common.glsl"
