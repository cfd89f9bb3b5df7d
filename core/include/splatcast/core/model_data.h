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
  std::vector<float> joint_rest;   // [J, 3] metres

  std::vector<float> position;     // [N, 3] metres, canonical
  std::vector<float> rotation;     // [N, 4] (w, x, y, z)
  std::vector<float> log_scale;    // [N, 3]
  std::vector<float> color;        // [N, 3] linear RGB
  std::vector<float> opacity;      // [N] in [0, 1]
  std::vector<uint16_t> component; // [N] ascending
  std::vector<uint8_t> skin_joint; // [N, 4]
  std::vector<float> skin_weight;  // [N, 4]
  std::vector<uint32_t> node_index;  // [N, 3]
  std::vector<float> node_weight;    // [N, 3]

  std::vector<uint8_t> uses_expression;  // [G]
  std::vector<float> mlp_w0;  // [G, H, 73]
  std::vector<float> mlp_b0;  // [G, H]
  std::vector<float> mlp_w1;  // [G, B, H]
  std::vector<float> mlp_b1;  // [G, B]

  std::vector<uint32_t> bs_rotation_index;  // [K_r]
  std::vector<float> bs_rotation;           // [K_r, B, 4]
  std::vector<uint32_t> bs_scale_index;     // [K_s]
  std::vector<float> bs_scale;              // [K_s, B, 3]
  std::vector<uint32_t> bs_color_index;     // [K_c]
  std::vector<float> bs_color;              // [K_c, B, 3]

  std::vector<uint16_t> node_component;  // [Ns]
  std::vector<float> bs_node;            // [Ns, B, 3]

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
