// Variance pruning of blendshapes (DESIGN.md §8): keep, per attribute, the K Gaussians whose
// corrective varies most over a set of poses.
#pragma once

#include <cstdint>
#include <span>

#include "splatcast/core/model_data.h"
#include "splatcast/core/pose.h"
#include "splatcast/core/result.h"

namespace splatcast::core {

struct PruneCounts {
  uint32_t rotation = 20000;
  uint32_t scale = 20000;
  uint32_t color = 20000;
};

/// Returns `data` with each kept set cut to the K Gaussians of largest corrective variance over
/// `poses` (summed over the attribute's channels), in ascending index order. Features come from
/// the f16-exported MLPs, as every client decodes them. K larger than the set keeps it whole.
Result<ModelData> prune_blendshapes(const ModelData& data, std::span<const PoseParams> poses, const PruneCounts& keep);

}  // namespace splatcast::core
