// Shared by the decode passes (DESIGN §4), the WGSL twin of decode_common.glsl + common.glsl.
// The model file is one read-only storage buffer of 32-bit words (every tensor is 256-byte
// aligned), read without shader-f16 or 8/16-bit storage. Sizes and the tensors' word offsets are
// pipeline-overridable constants, set once per loaded model.
override N: u32 = 1u;            // Gaussians
override G: u32 = 1u;            // components
override B: u32 = 16u;           // feature size
override H: u32 = 32u;           // hidden size (the features pass's workgroup size)
override NS: u32 = 1u;           // control nodes
override NODE_INDEX_U32: u32 = 0u;
override OFF_POSITION: u32 = 0u;
override OFF_ROTATION: u32 = 0u;
override OFF_LOG_SCALE: u32 = 0u;
override OFF_COLOR: u32 = 0u;
override OFF_OPACITY: u32 = 0u;
override OFF_COMPONENT: u32 = 0u;
override OFF_SKIN_JOINT: u32 = 0u;
override OFF_SKIN_WEIGHT: u32 = 0u;
override OFF_NODE_INDEX: u32 = 0u;
override OFF_NODE_WEIGHT: u32 = 0u;
override OFF_USES_EXPRESSION: u32 = 0u;
override OFF_MLP_W0: u32 = 0u;
override OFF_MLP_B0: u32 = 0u;
override OFF_MLP_W1: u32 = 0u;
override OFF_MLP_B1: u32 = 0u;
override OFF_BS_ROTATION: u32 = 0u;
override OFF_BS_SCALE: u32 = 0u;
override OFF_BS_COLOR: u32 = 0u;
override OFF_NODE_COMPONENT: u32 = 0u;
override OFF_BS_NODE: u32 = 0u;

const NO_ROW: u32 = 0xffffffffu;

@group(0) @binding(4) var<storage, read> model_words: array<u32>;

fn f16_at(word_offset: u32, i: u32) -> f32 {
  let v = unpack2x16float(model_words[word_offset + (i >> 1u)]);
  return select(v.y, v.x, (i & 1u) == 0u);
}
fn u16_at(word_offset: u32, i: u32) -> u32 { return (model_words[word_offset + (i >> 1u)] >> ((i & 1u) * 16u)) & 0xffffu; }
fn u8_at(word_offset: u32, i: u32) -> u32 { return (model_words[word_offset + (i >> 2u)] >> ((i & 3u) * 8u)) & 0xffu; }
fn u32_at(word_offset: u32, i: u32) -> u32 { return model_words[word_offset + i]; }
fn f16x3_at(word_offset: u32, i: u32) -> vec3f { return vec3f(f16_at(word_offset, i), f16_at(word_offset, i + 1u), f16_at(word_offset, i + 2u)); }
