// The decode passes (DESIGN §4): the set's bindings and specialization constants come from the
// contract (decode_bindings.glsl, generated from contract/contract.def): the sizes and the word
// offsets of the model's tensors, set once per loaded model.
#include "decode_bindings.glsl"

#include "common.glsl"
