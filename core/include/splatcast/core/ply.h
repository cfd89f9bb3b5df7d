// Standard 3D Gaussian Splatting PLY (the INRIA binary layout): import as a static scene, export a
// model's canonical Gaussians so other viewers can open them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "splatcast/core/gaussian_cloud.h"
#include "splatcast/core/model.h"
#include "splatcast/core/model_data.h"
#include "splatcast/core/result.h"

namespace splatcast::core {

/// SH band-0 constant: colour = 0.5 + kShC0 · f_dc.
inline constexpr float kShC0 = 0.28209479f;

struct PlyReadOptions {
  /// The file's f_dc_* are already RGB in [0, 1] (LAM-style exports), not SH coefficients.
  bool dc_is_rgb = false;
  uint64_t max_vertices = 1u << 24;
  uint64_t max_file_bytes = 2ull << 30;
};

/// A static splat scene in INRIA's parameterisation (raw file values, not activated).
struct PlyScene {
  std::vector<float> position;  // [N, 3]
  std::vector<float> f_dc;      // [N, 3] SH band 0, or RGB when dc_is_rgb
  std::vector<float> opacity;   // [N] logit
  std::vector<float> scale;     // [N, 3] log
  std::vector<float> rotation;  // [N, 4] (w, x, y, z), not normalised
  std::vector<float> f_rest;    // [N, 3 * ((d+1)² - 1)] INRIA's channel-major order, may be empty
  int sh_degree = 0;
  bool dc_is_rgb = false;

  size_t size() const { return opacity.size(); }
};

/// Parses INRIA binary_little_endian bytes. Other dialects (ASCII, big-endian, PlayCanvas
/// compressed) and malformed files give an error that names the problem.
Result<PlyScene> parse_inria_ply(std::span<const std::byte> bytes, const PlyReadOptions& options = {});
Result<PlyScene> read_inria_ply(const std::filesystem::path& path, const PlyReadOptions& options = {});

/// The file's bytes in INRIA's layout (x y z nx ny nz f_dc_0..2 [f_rest_*] opacity scale_0..2 rot_0..3).
std::vector<std::byte> serialize_inria_ply(const PlyScene& scene);
Status write_inria_ply(const PlyScene& scene, const std::filesystem::path& path);

/// Activates a scene per DESIGN.md §5: o = sigmoid(opacity), s = exp(scale), q = normalize(rot),
/// colour = max(0.5 + C0 · f_dc, 0) (or f_dc itself when dc_is_rgb). Band 0 only.
GaussianCloud scene_to_cloud(const PlyScene& scene);

/// The canonical (rest-pose, before any corrective) Gaussians of a model as a scene.
PlyScene scene_from_model(const ModelData& model);

/// A static model (G = 1, one control node, everything skinned to the pelvis, no blendshapes)
/// holding the scene's Gaussians: it renders the scene in the rest pose and moves with the root.
Result<ModelData> model_from_scene(const PlyScene& scene, const std::string& name);

}  // namespace splatcast::core
