// Helpers shared by the decode shaders: typed reads from the model file (bound whole as 32-bit
// words; every tensor starts 256-byte aligned) without requiring shaderFloat16 or 8/16-bit storage.
// The including shader declares `model_words`.

float f16_at(uint word_offset, uint i) {
  const vec2 v = unpackHalf2x16(model_words[word_offset + (i >> 1)]);
  return (i & 1u) == 0u ? v.x : v.y;
}
uint u16_at(uint word_offset, uint i) { return (model_words[word_offset + (i >> 1)] >> ((i & 1u) * 16u)) & 0xffffu; }
uint u8_at(uint word_offset, uint i) { return (model_words[word_offset + (i >> 2)] >> ((i & 3u) * 8u)) & 0xffu; }
uint u32_at(uint word_offset, uint i) { return model_words[word_offset + i]; }
