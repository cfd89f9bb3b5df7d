// The packed model file (docs/model-packing.md): the same avatar as a §6 `.sca`, its tensors
// quantised past f16 (positions in their component's box at 11/11/10 bits, rotations as
// smallest-three at 32 bits, scales, colours, opacities and weights at 8 bits on per-component
// ranges, MLP and blendshape rows at 8 bits with a scale per row) and deflated. A reader expands
// it into the §6 layout, which the usual rules then check, so every decoder (CPU, Vulkan,
// WebGPU) runs on it unchanged; the packed file is what is served, hashed and cached.
// It is progressive: a head (everything but the Gaussians' own values) and then levels of
// Gaussians in importance order, each level as many as all before it, each part its own deflate
// stream, so any prefix that holds the head expands to the whole §6 layout with the Gaussians not
// yet arrived as invisible placeholders: a preview that refines in place.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "splatcast/core/model_data.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/result.h"

namespace splatcast::core {

inline constexpr char kPackedModelMagic[8] = {'S', 'P', 'L', 'A', 'T', 'C', 'A', 'P'};
inline constexpr uint32_t kPackedModelVersion = 2;
inline constexpr uint32_t kMaxPackedLevels = 15;
inline constexpr size_t kPackedHeaderBytes = 32;

struct PackOptions {
  bool deflate = true;
  int deflate_level = 9;
  uint32_t levels = 4;            // level l of L holds the Gaussians up to rank ceil(N / 2^(L - l))
  bool importance_order = true;   // false: the model's own order (the baseline of bench_model_pack)
};

/// One part of a packed file: where its stored bytes lie in the file, and what they inflate to.
struct PackedPart {
  uint64_t begin = 0, end = 0;  // file offsets
  uint64_t stored_bytes = 0, data_bytes = 0;
};

/// What a packed file's first bytes (its header and part table) say of it.
struct PackedLayout {
  uint32_t manifest_length = 0;
  uint64_t manifest_offset = 0;
  bool deflated = false;
  uint64_t data_bytes = 0;        // all parts inflated
  uint64_t file_bytes = 0;        // the complete file
  std::vector<PackedPart> parts;  // [0] the head, then the levels
};

/// A packed file's model from a prefix of it: the levels that arrived whole, the rest placeholders.
struct PackedPrefix {
  ModelData data;
  uint32_t levels = 0, levels_present = 0;
  uint64_t gaussians_present = 0;
  bool complete = false;
};

/// How much a Gaussian matters on screen: opacity times the area of its two largest axes.
double pack_importance(float opacity, const float* log_scale);

/// Whether `bytes` start like a packed model (its magic).
bool is_packed_model(std::span<const std::byte> bytes);

/// The packed file of `data` (a model that serialize_model accepts).
Result<std::vector<std::byte>> pack_model(const ModelData& data, const PackOptions& options = {});

/// The header and part table of a packed file; `bytes` may be a prefix that holds at least them
/// (32 + 16 · parts bytes: at most kPackedMaxPreludeBytes).
Result<PackedLayout> packed_layout(std::span<const std::byte> bytes, const ModelReadOptions& options = {});
inline constexpr size_t kPackedMaxPreludeBytes = kPackedHeaderBytes + 16 * (1 + kMaxPackedLevels);

/// The model a prefix of a packed file already gives (it must hold the head): every rule of a
/// whole file checked on what arrived; Gaussians of the levels still missing are placeholders of
/// opacity 0, so the §6 layout (counts, offsets) is the complete model's. Only ever a preview:
/// the content id verifies the whole file, never a prefix.
Result<PackedPrefix> unpack_model_prefix(std::span<const std::byte> bytes, const ModelReadOptions& options = {});

/// A packed file's model, every packed rule checked (sizes, shapes, ranges, the inflated length
/// within `options.max_file_bytes`); the caller checks the result as a §6 model (ModelReader does).
Result<ModelData> unpack_model(std::span<const std::byte> bytes, const ModelReadOptions& options = {});

}  // namespace splatcast::core
