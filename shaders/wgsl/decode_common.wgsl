// Shared by the decode passes (DESIGN §4), the WGSL twin of decode_common.glsl + common.glsl.
// The model file is one read-only storage buffer of 32-bit words (every tensor is 256-byte
// aligned), read without shader-f16 or 8/16-bit storage. The sizes and the tensors' word offsets
// (pipeline-overridable constants, set once per loaded model) and every binding of a pass come
// from the contract (bindings_<pass>.wgsl, prepended by web-codegen).
fn f16_at(word_offset: u32, i: u32) -> f32 {
  let v = unpack2x16float(model_words[word_offset + (i >> 1u)]);
  return select(v.y, v.x, (i & 1u) == 0u);
}
fn u16_at(word_offset: u32, i: u32) -> u32 { return (model_words[word_offset + (i >> 1u)] >> ((i & 1u) * 16u)) & 0xffffu; }
fn u8_at(word_offset: u32, i: u32) -> u32 { return (model_words[word_offset + (i >> 2u)] >> ((i & 3u) * 8u)) & 0xffu; }
fn u32_at(word_offset: u32, i: u32) -> u32 { return model_words[word_offset + i]; }
fn f16x3_at(word_offset: u32, i: u32) -> vec3f { return vec3f(f16_at(word_offset, i), f16_at(word_offset, i + 1u), f16_at(word_offset, i + 2u)); }
