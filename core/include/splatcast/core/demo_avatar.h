// The procedural demo avatar: a clothed humanoid as a full §6 model with pose-dependent effects.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "splatcast/core/model_data.h"
#include "splatcast/core/result.h"

namespace splatcast::core {

struct DemoAvatarOptions {
  uint32_t num_gaussians = 200000;
  uint32_t num_components = 256;
  uint32_t num_nodes = 10000;
  uint32_t kept_per_attribute = 20000;  // variance pruning target; >= N keeps every Gaussian
  uint64_t seed = 7;
};

/// Builds the demo avatar: skin, hair, shirt, trousers and shoes on the neutral SMPL-X skeleton,
/// Poisson-disk components, control nodes with 3-NN weights, top-4 skinning, and hand-set MLPs and
/// blendshapes that darken folds at elbows, knees, hips and armpits, bulge cloth near bending
/// joints and open the mouth with expression 0. Deterministic for a given seed. `progress` gets
/// one line per stage.
Result<ModelData> make_demo_avatar(const DemoAvatarOptions& options,
                                   const std::function<void(const std::string&)>& progress = {});

}  // namespace splatcast::core
