// Rasterizer: the CPU reference of DESIGN.md §5 — projection, depth sort, 16x16 tile binning and
// front-to-back blending; multithreaded over Gaussians and tiles, deterministic.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "splatcast/contract.h"
#include "splatcast/core/camera.h"
#include "splatcast/core/gaussian_cloud.h"
#include "splatcast/core/image.h"
#include "splatcast/core/thread_pool.h"

namespace splatcast::core {

// DESIGN §5's constants, from the contract the GPU paths share (contract/contract.def).
inline constexpr int kTileSize = static_cast<int>(contract::kTile);
inline constexpr float kNearPlane = contract::kNearPlane;
inline constexpr float kCovarianceBlur = contract::kCovarianceBlur;
inline constexpr float kFrustumClamp = contract::kFrustumClamp;
inline constexpr float kMaxAlpha = contract::kMaxAlpha;
inline constexpr float kMinAlpha = contract::kMinAlpha;
inline constexpr float kMinTransmittance = contract::kMinTransmittance;

struct RasterOptions {
  std::array<float, 3> background = {1.0f, 1.0f, 1.0f};  // white, as evaluation uses
};

struct RasterTimings {
  double project_ms = 0, sort_ms = 0, bin_ms = 0, raster_ms = 0, total_ms = 0;
  size_t visible = 0;     // Gaussians that touch at least one pixel
  size_t tile_pairs = 0;  // (tile, Gaussian) pairs
};

/// One projected Gaussian.
struct Splat {
  float mean_x, mean_y;  // pixels
  float conic[3];        // Σ'⁻¹ as (a, b, c): dᵀΣ'⁻¹d = a dx² + 2b dx dy + c dy²
  float depth;           // camera Z, metres
  float opacity;
  float skip_below;      // a power under which α < 1/255 for certain (log(1/255 / o) less a margin)
  float color[3];
  int32_t u0, u1, v0, v1;  // inclusive pixel bounds of the radius square, clipped to the image
  uint32_t index;          // the Gaussian's index in the cloud
};

/// Projects Gaussian `i` of `cloud`; false when it is culled (near plane, det ≤ 0, off-screen,
/// or an opacity that can never reach 1/255).
bool project_gaussian(const GaussianCloud& cloud, size_t i, const Camera& camera, Splat& out);

class Rasterizer {
 public:
  /// `pool` nullptr renders on the calling thread only.
  explicit Rasterizer(ThreadPool* pool = &ThreadPool::shared());

  /// Renders `cloud` from `camera` into `out` (resized to the camera). Scratch buffers are kept
  /// between frames.
  void render(const GaussianCloud& cloud, const Camera& camera, const RasterOptions& options, ImageF& out,
              RasterTimings* timings = nullptr);

  /// The visible splats of the last frame in blending order (depth, then index).
  const std::vector<Splat>& sorted_splats() const { return sorted_; }

 private:
  ThreadPool* pool_;
  std::vector<Splat> projected_;       // [N]
  std::vector<uint8_t> visible_;       // [N]
  std::vector<uint64_t> keys_, keys_tmp_;  // (depth bits << 32 | visible ordinal)
  std::vector<Splat> sorted_;          // [visible]
  std::vector<uint32_t> tile_offsets_; // [tiles + 1]
  std::vector<uint32_t> tile_lists_;   // [pairs] indices into sorted_
  std::vector<uint32_t> tile_fill_;    // [tiles] scatter cursors
  std::vector<uint32_t> radix_count_;  // [65536]
};

}  // namespace splatcast::core
