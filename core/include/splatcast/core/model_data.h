// ModelData: an avatar model held as plain f32/integer arrays, the form generators and the trainer
// build before f16 export (and what a Model dequantizes to).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "splatcast/core/camera.h"
#include "splatcast/core/model.h"

namespace splatcast::core {

struct ModelData {
  std::string name = "avatar";
  uint32_t num_components = 0;  // G
  uint32_t feature_size = 16;   // B
  uint32_t hidden_size = 32;    // H
  uint32_t num_nodes = 0;       // Ns

  std::vector<int32_t> parents;    // [J]

  // One array per tensor of the contract's table (contract/contract.def), f16 ones as f32.
#define SPLATCAST_DATA_MEMBER(name, view, value) std::vector<value> name;
  SPLATCAST_FIXED_TENSOR_TYPES(SPLATCAST_DATA_MEMBER)
#undef SPLATCAST_DATA_MEMBER
  std::vector<uint32_t> node_index;  // [N, 3], written as u16 when Ns <= 65536

  std::optional<Camera> default_camera;
  std::string generator = "splatcast";
  std::string training_set;
  uint64_t seed = 0;
  std::map<std::string, double> metrics;
  std::string notes;

  uint32_t num_gaussians() const { return static_cast<uint32_t>(opacity.size()); }
  uint32_t num_joints() const { return static_cast<uint32_t>(parents.size()); }
};

/// Dequantizes every tensor of `model` (f16 → f32).
ModelData to_model_data(const Model& model);

/// The same model with every Gaussian in every kept set (missing blendshape rows are zero).
ModelData densified(const ModelData& data);

}  // namespace splatcast::core
