// The packed model file (docs/model-packing.md): the same avatar as a §6 `.sca`, its tensors
// quantised past f16 (positions in their component's box at 11/11/10 bits, rotations as
// smallest-three at 32 bits, scales, colours, opacities and weights at 8 bits on per-component
// ranges, MLP and blendshape rows at 8 bits with a scale per row) and deflated. A reader expands
// it into the §6 layout, which the usual rules then check, so every decoder (CPU, Vulkan,
// WebGPU) runs on it unchanged; the packed file is what is served, hashed and cached.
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
inline constexpr uint32_t kPackedModelVersion = 1;
inline constexpr size_t kPackedHeaderBytes = 32;

struct PackOptions {
  bool deflate = true;
  int deflate_level = 9;
};

/// Whether `bytes` start like a packed model (its magic).
bool is_packed_model(std::span<const std::byte> bytes);

/// The packed file of `data` (a model that serialize_model accepts).
Result<std::vector<std::byte>> pack_model(const ModelData& data, const PackOptions& options = {});

/// A packed file's model, every packed rule checked (sizes, shapes, ranges, the inflated length
/// within `options.max_file_bytes`); the caller checks the result as a §6 model (ModelReader does).
Result<ModelData> unpack_model(std::span<const std::byte> bytes, const ModelReadOptions& options = {});

}  // namespace splatcast::core
