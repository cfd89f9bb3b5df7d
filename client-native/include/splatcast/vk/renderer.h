// The Vulkan renderer: decode (GpuDecoder) and a splat pipeline on the GPU, in one command buffer
// per frame with no CPU round trip before the image. Two paths share projection, prefix sums, key
// emission and a stable 8-bit LSD radix sort that uses no subgroup operations: the sorted-quad
// path (DESIGN §5b; the default) sorts one depth key per visible splat and draws one instanced
// quad per splat, blended front to back by the raster pipeline into an RGBA16F target; the tile
// path (§5, exact) sorts (tile, depth) keys per pair and blends per tile in a compute pass.
// Per-key passes use indirect dispatch and draw (counts are only known on the GPU). Buffers grow
// when a frame overflows them (the frame is then drawn again).
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "splatcast/core/camera.h"
#include "splatcast/core/gaussian_cloud.h"
#include "splatcast/core/image.h"
#include "splatcast/core/model.h"
#include "splatcast/vk/context.h"
#include "splatcast/vk/gpu_decoder.h"

namespace splatcast::vk {

/// How splats reach the image (DESIGN §5 and §5b).
enum class RasterPath {
  kQuads,  // one depth key per visible splat, sorted; instanced quads blended by the raster pipeline
  kTiles,  // (tile, depth) keys per pair, sorted; per-tile compute blending — the exact one
};

struct RenderOptions {
  std::array<float, 3> background = {1.0f, 1.0f, 1.0f};
  bool readback = true;  // false: render() returns an empty image, the frame stays in image_buffer()
  RasterPath raster = RasterPath::kQuads;
  uint32_t quad_key_bits = 16;  // quads: 16 or 24 (depth quantised over the visible range) or 32 (the float)
};

/// "quads" / "tiles" (for flags and logs), and back.
const char* raster_path_name(RasterPath path);
core::Result<RasterPath> parse_raster_path(std::string_view name);

/// GPU time per pass of the last frame (timestamp queries); valid is false where the device has
/// no compute timestamps.
struct GpuTimings {
  bool valid = false;
  double decode_ms = 0, project_ms = 0, scan_ms = 0, emit_ms = 0, sort_ms = 0, raster_ms = 0, readback_ms = 0;
  double total_ms = 0;
  double sort_hist_ms = 0, sort_scan_ms = 0, sort_scatter_ms = 0;  // the sort's three steps, all passes
  uint32_t pairs = 0;  // keys sorted: (tile, Gaussian) pairs, or visible splats on the quad path
  RasterPath raster = RasterPath::kTiles;
};

/// One avatar of a room: a key that stays the same while it is in the room, its model (which must
/// outlive the renderer's use of it) and this frame's pose (79 values).
struct RoomAvatar {
  uint32_t key;
  const core::Model* model;
  std::span<const float> pose;
};

class Renderer {
 public:
  static core::Result<std::unique_ptr<Renderer>> create(Context& context);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// An avatar: uploaded once (f16), decoded on the GPU each frame. `model` must outlive the renderer.
  core::Status load(const core::Model& model);
  /// A static scene (e.g. an INRIA PLY's activated Gaussians): no decode passes.
  core::Status load_scene(const core::GaussianCloud& cloud);

  /// Renders the loaded model in `pose` (79 values), or the loaded scene (pose ignored).
  core::Result<core::ImageRGB8> render(std::span<const float> pose, const core::Camera& camera,
                                       const RenderOptions& options = {});
  /// A room, the way the browser renders one: every avatar decoded on the GPU into its slice of
  /// one cloud, then projected, sorted and blended together. A model is uploaded when its key
  /// first appears (or its model changes); a frame writes each pose and submits one command
  /// buffer — the cloud is laid out again (device idle) only when the set of avatars changes.
  core::Result<core::ImageRGB8> render_room(std::span<const RoomAvatar> avatars, const core::Camera& camera,
                                            const RenderOptions& options = {});
  /// Avatars the room holds now, and how many times its cloud was laid out (for tests).
  size_t room_size() const { return room_.size(); }
  uint64_t room_layouts() const { return room_layouts_; }
  const GpuTimings& timings() const { return timings_; }
  /// The sorted (tile, Gaussian) pairs of the last frame, read back (for tests): tile ids and
  /// Gaussian indices, in order.
  core::Status read_sorted_pairs(std::vector<uint32_t>& tiles, std::vector<uint32_t>& gaussians);
  /// The last frame as RGBA8 (one uint32 per pixel, row-major), on the device.
  const Buffer& image_buffer() const { return image_; }

 private:
  struct RoomSlot {
    uint32_t key;
    const core::Model* model;
    std::string content_id;  // with the key and the address: what lets a decoder be kept
    std::unique_ptr<GpuDecoder> decoder;
    uint32_t base;  // first record of its slice of room_cloud_
  };

  explicit Renderer(Context& context) : ctx_(context) {}
  core::Status init();
  core::Status layout_room(std::span<const RoomAvatar> avatars);
  void clear_room();
  std::vector<const GpuDecoder*> decoders() const;
  core::Result<core::ImageRGB8> finish_frame(const core::Camera& camera, const RenderOptions& options);
  core::Status ensure_capacity(uint32_t gaussians, uint32_t pairs, uint32_t tiles, uint32_t pixels);
  void update_descriptors();
  core::Status ensure_quad_target(uint32_t width, uint32_t height);
  void record(VkCommandBuffer cb, uint32_t tiles_x, uint32_t tiles_y, uint32_t pixels, bool readback);
  void record_quads(VkCommandBuffer cb, uint32_t width, uint32_t height, uint32_t sort_passes, bool readback);
  core::Status draw(const core::Camera& camera, const RenderOptions& options, bool& overflow);

  Context& ctx_;
  std::unique_ptr<GpuDecoder> decoder_;
  Buffer scene_;  // DecodedGaussian[N] of a static scene
  std::vector<RoomSlot> room_;  // a room's avatars, in the order of their slices
  Buffer room_cloud_;           // DecodedGaussian records of every slice (gaps between them are zero: culled)
  uint64_t room_layouts_ = 0;
  uint32_t num_gaussians_ = 0;
  // Capacities of the buffers below.
  uint32_t cap_gaussians_ = 0, cap_pairs_ = 0, cap_tiles_ = 0, cap_pixels_ = 0;
  Buffer params_, splats_, offsets_, counters_, keys_lo_, keys_hi_, values_, hist_, sums_, ranges_, image_, readback_, hdr_;
  StorageBindings bindings_;
  std::vector<VkPipeline> pipelines_;
  // The sorted-quad path: an RGBA16F target in a render pass, the instanced-quad pipeline.
  VkRenderPass render_pass_ = VK_NULL_HANDLE;
  VkPipeline quad_pipeline_ = VK_NULL_HANDLE;
  Image color_;
  VkFramebuffer framebuffer_ = VK_NULL_HANDLE;
  VkCommandBuffer cb_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  bool timestamps_ = false;
  GpuTimings timings_;
};

}  // namespace splatcast::vk
