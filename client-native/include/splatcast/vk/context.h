// Vulkan context: a headless instance and compute (and, where it can, graphics) device (any Vulkan 1.1+ device; Mesa lavapipe
// on machines without a GPU), optional Khronos validation with a message counter, debug names,
// and buffer helpers.
#pragma once

#include <vulkan/vulkan.h>

#include <atomic>
#include <functional>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "splatcast/core/result.h"

namespace splatcast::vk {

struct ContextOptions {
  bool validation = false;      // enable VK_LAYER_KHRONOS_validation (an error if it is missing)
  std::string device_name;      // substring of the device to use; empty picks the first discrete, else any
};

/// A buffer and its memory. Host-visible buffers stay mapped.
struct Buffer {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize size = 0;
  void* mapped = nullptr;
};

/// A device-local 2D image (one mip, one layer) and a view of it.
struct Image {
  VkImage image = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;
  uint32_t width = 0, height = 0;
  VkFormat format = VK_FORMAT_UNDEFINED;
};

/// A descriptor set of `count` storage buffers (bindings 0..count-1), its layout, pool and a
/// pipeline layout with an optional push-constant range, for compute pipelines.
struct StorageBindings {
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  VkPipelineLayout pipeline_layout = VK_NULL_HANDLE;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  VkDescriptorSet set = VK_NULL_HANDLE;
};

class Context {
 public:
  /// A clear error (not a crash) when there is no Vulkan loader, no device, or no compute queue.
  static core::Result<std::unique_ptr<Context>> create(const ContextOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  VkCommandPool command_pool() const { return pool_; }
  const VkPhysicalDeviceProperties& properties() const { return properties_; }
  std::string device_name() const { return properties_.deviceName; }

  /// Validation-layer messages of warning or error severity seen so far.
  uint32_t validation_messages() const { return messages_.load(); }
  const std::string& last_validation_message() const { return last_message_; }

  /// Device-local (host_visible = false) or mapped host-visible, coherent memory.
  core::Result<Buffer> create_buffer(VkDeviceSize size, VkBufferUsageFlags usage, bool host_visible, const char* name);
  void destroy_buffer(Buffer& buffer);
  /// A render target (e.g. RGBA16F for blending) with its view.
  core::Result<Image> create_color_target(uint32_t width, uint32_t height, VkFormat format, VkImageUsageFlags usage, const char* name);
  void destroy_image(Image& image);
  /// Whether the queue draws as well as computes (the sorted-quad path needs it).
  bool graphics() const { return graphics_; }
  /// Copies `bytes` into a device-local buffer through a temporary staging buffer (waits).
  core::Status upload(const Buffer& dst, const void* bytes, VkDeviceSize size);
  /// Copies `size` bytes of a device buffer back to the host through a staging buffer (waits).
  core::Result<std::vector<std::byte>> download(const Buffer& src, VkDeviceSize size);
  /// Records with `record` into a one-time command buffer, submits and waits.
  core::Status submit_and_wait(const std::function<void(VkCommandBuffer)>& record);
  /// A primary command buffer from the context's pool, and an unsignalled fence, both named.
  core::Result<VkCommandBuffer> allocate_command_buffer(const char* name);
  core::Result<VkFence> create_fence(const char* name);
  /// Submits a recorded command buffer, waits on `fence` and resets it.
  core::Status submit_and_wait(VkCommandBuffer cb, VkFence fence);
  /// `stages`: where the buffers are visible (compute; the quad path's vertex stage reads some too).
  core::Result<StorageBindings> create_storage_bindings(uint32_t count, uint32_t push_constant_bytes, const char* name,
                                                        VkShaderStageFlags stages = VK_SHADER_STAGE_COMPUTE_BIT);
  void destroy_storage_bindings(StorageBindings& b);
  /// Points binding i of `set` at the whole of buffers[i] (skipping unallocated ones).
  void bind_storage_buffers(VkDescriptorSet set, std::span<const Buffer* const> buffers);
  /// Points binding `binding` of `set` at bytes [offset, offset + range) of `buffer` (offset a
  /// multiple of minStorageBufferOffsetAlignment).
  void bind_storage_range(VkDescriptorSet set, uint32_t binding, const Buffer& buffer, VkDeviceSize offset, VkDeviceSize range);
  /// A compute pipeline from embedded SPIR-V (the shader module is released once it is built).
  core::Result<VkPipeline> create_compute_pipeline(VkPipelineLayout layout, std::span<const uint32_t> spirv, const char* name,
                                                   const VkSpecializationInfo* specialization = nullptr);
  /// Names an object for debuggers and validation messages (no-op without debug utils).
  void name(VkObjectType type, uint64_t handle, const char* name) const;

 private:
  Context() = default;
  static VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                   VkDebugUtilsMessageTypeFlagsEXT type,
                                                   const VkDebugUtilsMessengerCallbackDataEXT* data, void* user);
  uint32_t memory_type(uint32_t bits, VkMemoryPropertyFlags flags) const;

  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkPhysicalDeviceProperties properties_{};
  VkPhysicalDeviceMemoryProperties memory_{};
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  bool graphics_ = false;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  PFN_vkSetDebugUtilsObjectNameEXT set_name_ = nullptr;
  std::atomic<uint32_t> messages_{0};
  std::string last_message_;
};

/// Records a global memory barrier: writes in `src_stage` (`src`) become visible to `dst` in `dst_stage`.
void memory_barrier(VkCommandBuffer cb, VkAccessFlags src, VkAccessFlags dst, VkPipelineStageFlags src_stage,
                    VkPipelineStageFlags dst_stage);

/// "VK_ERROR_…" for a VkResult.
const char* result_name(VkResult result);

/// The kind of a failed VkResult, for callers that branch on it: kOutOfMemory, kDeviceLost,
/// kUnavailable (no driver, device, layer or feature), else `otherwise` (kPipeline where a
/// pipeline or shader was being built). Every error of splatcast::vk carries such a code:
/// kUnavailable is the one a caller may answer by rendering on the CPU instead.
core::ErrorCode error_code(VkResult result, core::ErrorCode otherwise = core::ErrorCode::kInternal);

}  // namespace splatcast::vk
