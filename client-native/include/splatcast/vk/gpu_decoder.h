// GPU decode (DESIGN §4 on Vulkan): the model is uploaded once in its f16 form; per frame the CPU
// runs FK (55 joints) and writes the pose, then three compute passes — component MLPs, node
// correctives, per-Gaussian correctives + LBS + covariance — fill a buffer of DecodedGaussian.
// The command buffer is recorded once at load; a frame is one write and one submit.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "splatcast/core/gaussian_cloud.h"
#include "splatcast/core/model.h"
#include "splatcast/vk/context.h"

namespace splatcast::vk {

class GpuDecoder {
 public:
  /// Uploads `model` (which must outlive the decoder) and builds the pipelines for its sizes.
  /// With `own_output` false the decoder has no buffer of its own for the decoded Gaussians: the
  /// caller points it at a slice of one (set_output) — a room's cloud — before recording.
  static core::Result<std::unique_ptr<GpuDecoder>> create(Context& context, const core::Model& model, bool own_output = true);
  ~GpuDecoder();
  GpuDecoder(const GpuDecoder&) = delete;
  GpuDecoder& operator=(const GpuDecoder&) = delete;

  /// Decodes `pose` (79 values, validated by the caller) into the device buffer of decoded
  /// Gaussians (decoded_buffer()); waits for the GPU.
  core::Status decode(std::span<const float> pose);
  /// decode() then copies the result back into a cloud (for tests and the CPU rasterizer).
  core::Status decode_to_cloud(std::span<const float> pose, core::GaussianCloud& out);

  const Buffer& decoded_buffer() const { return decoded_; }
  /// Decode into `count` = N DecodedGaussian records of `buffer` from byte `offset` on (aligned to
  /// the device's storage offset alignment); call while the device is idle.
  void set_output(const Buffer& buffer, VkDeviceSize offset);

  /// For renderers that put the decode in their own command buffer: write the frame's inputs
  /// (FK on the CPU, the pose), then record the three passes (ending with a barrier that makes the
  /// decoded Gaussians visible to later compute and transfer work).
  void write_frame(std::span<const float> pose);
  void record(VkCommandBuffer cb) const;
  /// The three passes of several decoders, pass by pass: one barrier per pass whatever their
  /// number (what a tile-based GPU pays for), not one per pass and avatar.
  static void record_all(VkCommandBuffer cb, std::span<const GpuDecoder* const> decoders);

 private:
  explicit GpuDecoder(Context& context, const core::Model& model, bool own_output)
      : ctx_(context), model_(model), own_output_(own_output) {}
  core::Status build();
  void record_pass(VkCommandBuffer cb, size_t pass) const;

  Context& ctx_;
  const core::Model& model_;
  bool own_output_;
  Buffer model_buf_, rows_, frame_, features_, nodes_, decoded_, readback_;
  StorageBindings bindings_;
  std::vector<VkPipeline> pipelines_;  // features, nodes, gaussians
  VkCommandBuffer decode_cb_ = VK_NULL_HANDLE, readback_cb_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
};

}  // namespace splatcast::vk
