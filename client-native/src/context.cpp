// Headless Vulkan instance/device creation, validation messenger, buffers and one-shot submits.
#include "splatcast/vk/context.h"

#include "vk_check.h"

#include <cstring>
#include <functional>
#include <vector>

namespace splatcast::vk {

using core::ErrorCode;
using core::make_error;

ErrorCode error_code(VkResult r, ErrorCode otherwise) {
  switch (r) {
    case VK_ERROR_OUT_OF_HOST_MEMORY:
    case VK_ERROR_OUT_OF_DEVICE_MEMORY: return ErrorCode::kOutOfMemory;
    case VK_ERROR_DEVICE_LOST: return ErrorCode::kDeviceLost;
    case VK_ERROR_INCOMPATIBLE_DRIVER:
    case VK_ERROR_INITIALIZATION_FAILED:
    case VK_ERROR_LAYER_NOT_PRESENT:
    case VK_ERROR_EXTENSION_NOT_PRESENT:
    case VK_ERROR_FEATURE_NOT_PRESENT: return ErrorCode::kUnavailable;
    default: return otherwise;
  }
}

const char* result_name(VkResult r) {
  switch (r) {
    case VK_SUCCESS: return "VK_SUCCESS";
    case VK_ERROR_OUT_OF_HOST_MEMORY: return "VK_ERROR_OUT_OF_HOST_MEMORY";
    case VK_ERROR_OUT_OF_DEVICE_MEMORY: return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
    case VK_ERROR_INITIALIZATION_FAILED: return "VK_ERROR_INITIALIZATION_FAILED";
    case VK_ERROR_DEVICE_LOST: return "VK_ERROR_DEVICE_LOST";
    case VK_ERROR_LAYER_NOT_PRESENT: return "VK_ERROR_LAYER_NOT_PRESENT";
    case VK_ERROR_EXTENSION_NOT_PRESENT: return "VK_ERROR_EXTENSION_NOT_PRESENT";
    case VK_ERROR_INCOMPATIBLE_DRIVER: return "VK_ERROR_INCOMPATIBLE_DRIVER";
    default: return "VK_ERROR (other)";
  }
}


VKAPI_ATTR VkBool32 VKAPI_CALL Context::on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                   VkDebugUtilsMessageTypeFlagsEXT, const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                   void* user) {
  auto* self = static_cast<Context*>(user);
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    self->messages_.fetch_add(1);
    self->last_message_ = data && data->pMessage ? data->pMessage : "(no text)";
    fmt::print(stderr, "vulkan validation: {}\n", self->last_message_);
  }
  return VK_FALSE;
}

core::Result<std::unique_ptr<Context>> Context::create(const ContextOptions& options) {
  std::unique_ptr<Context> c(new Context());
  uint32_t count = 0;
  if (vkEnumerateInstanceExtensionProperties(nullptr, &count, nullptr) != VK_SUCCESS) {
    return make_error(ErrorCode::kUnavailable, "vulkan: no usable Vulkan loader or driver (install mesa-vulkan-drivers for lavapipe)");
  }
  std::vector<VkExtensionProperties> exts(count);
  vkEnumerateInstanceExtensionProperties(nullptr, &count, exts.data());
  bool has_debug_utils = false;
  for (const auto& e : exts) has_debug_utils |= std::strcmp(e.extensionName, VK_EXT_DEBUG_UTILS_EXTENSION_NAME) == 0;
  std::vector<const char*> layers, instance_exts;
  if (options.validation) {
    vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> props(count);
    vkEnumerateInstanceLayerProperties(&count, props.data());
    bool found = false;
    for (const auto& l : props) found |= std::strcmp(l.layerName, "VK_LAYER_KHRONOS_validation") == 0;
    if (!found) return make_error(ErrorCode::kUnavailable, "vulkan: validation requested but VK_LAYER_KHRONOS_validation is not installed (vulkan-validationlayers)");
    layers.push_back("VK_LAYER_KHRONOS_validation");
  }
  if (has_debug_utils) instance_exts.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);

  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "splatcast";
  app.apiVersion = VK_API_VERSION_1_1;
  VkDebugUtilsMessengerCreateInfoEXT messenger_info{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  messenger_info.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  messenger_info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                               VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  messenger_info.pfnUserCallback = &Context::on_message;
  messenger_info.pUserData = c.get();
  VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ici.pApplicationInfo = &app;
  ici.enabledLayerCount = static_cast<uint32_t>(layers.size());
  ici.ppEnabledLayerNames = layers.data();
  ici.enabledExtensionCount = static_cast<uint32_t>(instance_exts.size());
  ici.ppEnabledExtensionNames = instance_exts.data();
  if (has_debug_utils && options.validation) ici.pNext = &messenger_info;
  if (const VkResult r = vkCreateInstance(&ici, nullptr, &c->instance_); r != VK_SUCCESS) {
    if (r == VK_ERROR_INCOMPATIBLE_DRIVER) {
      return make_error(ErrorCode::kUnavailable, "vulkan: no Vulkan driver found (VK_ERROR_INCOMPATIBLE_DRIVER); install mesa-vulkan-drivers for lavapipe");
    }
    return make_error(error_code(r, ErrorCode::kUnavailable), "vulkan: vkCreateInstance failed: {}", result_name(r));
  }
  if (has_debug_utils) {
    if (options.validation) {
      auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(vkGetInstanceProcAddr(c->instance_, "vkCreateDebugUtilsMessengerEXT"));
      if (create) SPLATCAST_VK_TRY(create(c->instance_, &messenger_info, nullptr, &c->messenger_), "vkCreateDebugUtilsMessengerEXT");
    }
    c->set_name_ = reinterpret_cast<PFN_vkSetDebugUtilsObjectNameEXT>(vkGetInstanceProcAddr(c->instance_, "vkSetDebugUtilsObjectNameEXT"));
  }

  vkEnumeratePhysicalDevices(c->instance_, &count, nullptr);
  if (count == 0) return make_error(ErrorCode::kUnavailable, "vulkan: no Vulkan device found (install mesa-vulkan-drivers for the lavapipe CPU device)");
  std::vector<VkPhysicalDevice> devices(count);
  vkEnumeratePhysicalDevices(c->instance_, &count, devices.data());
  int best = -1, best_score = -1;
  for (size_t i = 0; i < devices.size(); ++i) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(devices[i], &p);
    if (p.apiVersion < VK_API_VERSION_1_1) continue;
    if (!options.device_name.empty() && std::string(p.deviceName).find(options.device_name) == std::string::npos) continue;
    const int score = p.deviceType == VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU ? 3 : p.deviceType == VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU ? 2 : 1;
    if (score > best_score) best = static_cast<int>(i), best_score = score;
  }
  if (best < 0) {
    return make_error(ErrorCode::kUnavailable, "vulkan: no Vulkan 1.1 device{}", options.device_name.empty() ? "" : " matching '" + options.device_name + "'");
  }
  c->physical_ = devices[static_cast<size_t>(best)];
  vkGetPhysicalDeviceProperties(c->physical_, &c->properties_);
  vkGetPhysicalDeviceMemoryProperties(c->physical_, &c->memory_);
  vkGetPhysicalDeviceQueueFamilyProperties(c->physical_, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(c->physical_, &count, families.data());
  // A queue that draws as well as computes (the sorted-quad path draws), else a compute queue.
  bool found_queue = false;
  for (const VkQueueFlags want : {VkQueueFlags{VK_QUEUE_COMPUTE_BIT | VK_QUEUE_GRAPHICS_BIT}, VkQueueFlags{VK_QUEUE_COMPUTE_BIT}}) {
    for (uint32_t i = 0; i < count && !found_queue; ++i) {
      if ((families[i].queueFlags & want) == want) {
        c->queue_family_ = i;
        c->graphics_ = (families[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) != 0;
        found_queue = true;
      }
    }
  }
  if (!found_queue) return make_error(ErrorCode::kUnavailable, "vulkan: device '{}' has no compute queue", c->properties_.deviceName);
  const float priority = 1.0f;
  VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qci.queueFamilyIndex = c->queue_family_;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  SPLATCAST_VK_TRY(vkCreateDevice(c->physical_, &dci, nullptr, &c->device_), "vkCreateDevice");
  vkGetDeviceQueue(c->device_, c->queue_family_, 0, &c->queue_);
  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = c->queue_family_;
  SPLATCAST_VK_TRY(vkCreateCommandPool(c->device_, &pci, nullptr, &c->pool_), "vkCreateCommandPool");
  c->name(VK_OBJECT_TYPE_COMMAND_POOL, reinterpret_cast<uint64_t>(c->pool_), "splatcast command pool");
  return c;
}

Context::~Context() {
  if (device_) {
    vkDeviceWaitIdle(device_);
    if (pool_) vkDestroyCommandPool(device_, pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
  }
  if (messenger_) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
  }
  if (instance_) vkDestroyInstance(instance_, nullptr);
}

void Context::name(VkObjectType type, uint64_t handle, const char* object_name) const {
  if (!set_name_ || !handle) return;
  VkDebugUtilsObjectNameInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT};
  info.objectType = type;
  info.objectHandle = handle;
  info.pObjectName = object_name;
  set_name_(device_, &info);
}

uint32_t Context::memory_type(uint32_t bits, VkMemoryPropertyFlags flags) const {
  for (uint32_t i = 0; i < memory_.memoryTypeCount; ++i) {
    if ((bits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & flags) == flags) return i;
  }
  return UINT32_MAX;
}

core::Result<Buffer> Context::create_buffer(VkDeviceSize size, VkBufferUsageFlags usage, bool host_visible, const char* buffer_name) {
  Buffer b;
  b.size = size;
  VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bci.size = size;
  bci.usage = usage;
  bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  SPLATCAST_VK_TRY(vkCreateBuffer(device_, &bci, nullptr, &b.buffer), "vkCreateBuffer");
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(device_, b.buffer, &req);
  const VkMemoryPropertyFlags flags = host_visible ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                                                   : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
  const uint32_t type = memory_type(req.memoryTypeBits, flags);
  if (type == UINT32_MAX) {
    vkDestroyBuffer(device_, b.buffer, nullptr);
    return make_error(ErrorCode::kOutOfMemory, "vulkan: no memory type for buffer '{}'", buffer_name);
  }
  VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  mai.allocationSize = req.size;
  mai.memoryTypeIndex = type;
  if (const VkResult r = vkAllocateMemory(device_, &mai, nullptr, &b.memory); r != VK_SUCCESS) {
    vkDestroyBuffer(device_, b.buffer, nullptr);
    return make_error(error_code(r, ErrorCode::kOutOfMemory), "vulkan: allocating {} bytes for '{}' failed: {}", size, buffer_name, result_name(r));
  }
  vkBindBufferMemory(device_, b.buffer, b.memory, 0);
  if (host_visible) vkMapMemory(device_, b.memory, 0, VK_WHOLE_SIZE, 0, &b.mapped);
  name(VK_OBJECT_TYPE_BUFFER, reinterpret_cast<uint64_t>(b.buffer), buffer_name);
  name(VK_OBJECT_TYPE_DEVICE_MEMORY, reinterpret_cast<uint64_t>(b.memory), buffer_name);
  return b;
}

core::Result<Image> Context::create_color_target(uint32_t width, uint32_t height, VkFormat format, VkImageUsageFlags usage,
                                                  const char* image_name) {
  Image im;
  im.width = width;
  im.height = height;
  im.format = format;
  VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ici.imageType = VK_IMAGE_TYPE_2D;
  ici.format = format;
  ici.extent = {width, height, 1};
  ici.mipLevels = 1;
  ici.arrayLayers = 1;
  ici.samples = VK_SAMPLE_COUNT_1_BIT;
  ici.tiling = VK_IMAGE_TILING_OPTIMAL;
  ici.usage = usage;
  ici.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ici.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  SPLATCAST_VK_TRY(vkCreateImage(device_, &ici, nullptr, &im.image), "vkCreateImage");
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(device_, im.image, &req);
  const uint32_t type = memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  mai.allocationSize = req.size;
  mai.memoryTypeIndex = type;
  if (type == UINT32_MAX || vkAllocateMemory(device_, &mai, nullptr, &im.memory) != VK_SUCCESS) {
    vkDestroyImage(device_, im.image, nullptr);
    return make_error(ErrorCode::kOutOfMemory, "vulkan: no memory for the {}x{} image '{}'", width, height, image_name);
  }
  vkBindImageMemory(device_, im.image, im.memory, 0);
  VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  vci.image = im.image;
  vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
  vci.format = format;
  vci.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  if (const VkResult r = vkCreateImageView(device_, &vci, nullptr, &im.view); r != VK_SUCCESS) {
    destroy_image(im);
    return make_error(error_code(r), "vulkan: vkCreateImageView for '{}' failed: {}", image_name, result_name(r));
  }
  name(VK_OBJECT_TYPE_IMAGE, reinterpret_cast<uint64_t>(im.image), image_name);
  name(VK_OBJECT_TYPE_IMAGE_VIEW, reinterpret_cast<uint64_t>(im.view), image_name);
  name(VK_OBJECT_TYPE_DEVICE_MEMORY, reinterpret_cast<uint64_t>(im.memory), image_name);
  return im;
}

void Context::destroy_image(Image& im) {
  if (im.view) vkDestroyImageView(device_, im.view, nullptr);
  if (im.image) vkDestroyImage(device_, im.image, nullptr);
  if (im.memory) vkFreeMemory(device_, im.memory, nullptr);
  im = Image{};
}

void Context::destroy_buffer(Buffer& b) {
  if (b.buffer) vkDestroyBuffer(device_, b.buffer, nullptr);
  if (b.memory) vkFreeMemory(device_, b.memory, nullptr);
  b = Buffer{};
}

void memory_barrier(VkCommandBuffer cb, VkAccessFlags src, VkAccessFlags dst, VkPipelineStageFlags src_stage,
                    VkPipelineStageFlags dst_stage) {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = src;
  mb.dstAccessMask = dst;
  vkCmdPipelineBarrier(cb, src_stage, dst_stage, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

core::Result<VkCommandBuffer> Context::allocate_command_buffer(const char* what) {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VkCommandBuffer cb;
  SPLATCAST_VK_TRY(vkAllocateCommandBuffers(device_, &ai, &cb), "vkAllocateCommandBuffers");
  name(VK_OBJECT_TYPE_COMMAND_BUFFER, reinterpret_cast<uint64_t>(cb), what);
  return cb;
}

core::Result<VkFence> Context::create_fence(const char* what) {
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VkFence fence;
  SPLATCAST_VK_TRY(vkCreateFence(device_, &fci, nullptr, &fence), "vkCreateFence");
  name(VK_OBJECT_TYPE_FENCE, reinterpret_cast<uint64_t>(fence), what);
  return fence;
}

core::Status Context::submit_and_wait(const std::function<void(VkCommandBuffer)>& record) {
  auto allocated = allocate_command_buffer("one-time submit");
  if (!allocated) return allocated.error();
  VkCommandBuffer cb = *allocated;
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vkBeginCommandBuffer(cb, &bi);
  record(cb);
  vkEndCommandBuffer(cb);
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cb;
  const VkResult r = vkQueueSubmit(queue_, 1, &si, VK_NULL_HANDLE);
  if (r == VK_SUCCESS) vkQueueWaitIdle(queue_);
  vkFreeCommandBuffers(device_, pool_, 1, &cb);
  if (r != VK_SUCCESS) return make_error(error_code(r), "vulkan: vkQueueSubmit failed: {}", result_name(r));
  return core::ok_status();
}

core::Status Context::upload(const Buffer& dst, const void* bytes, VkDeviceSize size) {
  auto staging = create_buffer(size, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true, "staging");
  if (!staging) return staging.error();
  std::memcpy(staging->mapped, bytes, size);
  auto s = submit_and_wait([&](VkCommandBuffer cb) {
    VkBufferCopy copy{0, 0, size};
    vkCmdCopyBuffer(cb, staging->buffer, dst.buffer, 1, &copy);
  });
  destroy_buffer(*staging);
  return s;
}

core::Result<std::vector<std::byte>> Context::download(const Buffer& src, VkDeviceSize size) {
  auto staging = create_buffer(size, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true, "download staging");
  if (!staging) return staging.error();
  auto s = submit_and_wait([&](VkCommandBuffer cb) {
    VkBufferCopy copy{0, 0, size};
    vkCmdCopyBuffer(cb, src.buffer, staging->buffer, 1, &copy);
  });
  std::vector<std::byte> out(size);
  if (s) std::memcpy(out.data(), staging->mapped, size);
  destroy_buffer(*staging);
  if (!s) return s.error();
  return out;
}

core::Status Context::submit_and_wait(VkCommandBuffer cb, VkFence fence) {
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cb;
  SPLATCAST_VK_TRY(vkQueueSubmit(queue_, 1, &si, fence), "vkQueueSubmit");
  SPLATCAST_VK_TRY(vkWaitForFences(device_, 1, &fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
  vkResetFences(device_, 1, &fence);
  return core::ok_status();
}

core::Result<StorageBindings> Context::create_storage_bindings(uint32_t count, uint32_t push_constant_bytes, const char* what,
                                                               VkShaderStageFlags stages) {
  StorageBindings b;
  std::vector<VkDescriptorSetLayoutBinding> bindings(count);
  for (uint32_t i = 0; i < count; ++i) bindings[i] = {i, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, stages, nullptr};
  VkDescriptorSetLayoutCreateInfo dslci{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  dslci.bindingCount = count;
  dslci.pBindings = bindings.data();
  SPLATCAST_VK_TRY(vkCreateDescriptorSetLayout(device_, &dslci, nullptr, &b.set_layout), "vkCreateDescriptorSetLayout");
  const VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, push_constant_bytes};
  VkPipelineLayoutCreateInfo plci{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  plci.setLayoutCount = 1;
  plci.pSetLayouts = &b.set_layout;
  plci.pushConstantRangeCount = push_constant_bytes ? 1u : 0u;
  plci.pPushConstantRanges = push_constant_bytes ? &push : nullptr;
  SPLATCAST_VK_TRY(vkCreatePipelineLayout(device_, &plci, nullptr, &b.pipeline_layout), "vkCreatePipelineLayout");
  const VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, count};
  VkDescriptorPoolCreateInfo dpci{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  dpci.maxSets = 1;
  dpci.poolSizeCount = 1;
  dpci.pPoolSizes = &size;
  SPLATCAST_VK_TRY(vkCreateDescriptorPool(device_, &dpci, nullptr, &b.pool), "vkCreateDescriptorPool");
  VkDescriptorSetAllocateInfo dsai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  dsai.descriptorPool = b.pool;
  dsai.descriptorSetCount = 1;
  dsai.pSetLayouts = &b.set_layout;
  SPLATCAST_VK_TRY(vkAllocateDescriptorSets(device_, &dsai, &b.set), "vkAllocateDescriptorSets");
  const std::string base = what;
  name(VK_OBJECT_TYPE_DESCRIPTOR_SET_LAYOUT, reinterpret_cast<uint64_t>(b.set_layout), (base + " bindings").c_str());
  name(VK_OBJECT_TYPE_PIPELINE_LAYOUT, reinterpret_cast<uint64_t>(b.pipeline_layout), (base + " pipeline layout").c_str());
  name(VK_OBJECT_TYPE_DESCRIPTOR_POOL, reinterpret_cast<uint64_t>(b.pool), (base + " descriptors").c_str());
  name(VK_OBJECT_TYPE_DESCRIPTOR_SET, reinterpret_cast<uint64_t>(b.set), (base + " set").c_str());
  return b;
}

void Context::destroy_storage_bindings(StorageBindings& b) {
  if (b.pool) vkDestroyDescriptorPool(device_, b.pool, nullptr);
  if (b.pipeline_layout) vkDestroyPipelineLayout(device_, b.pipeline_layout, nullptr);
  if (b.set_layout) vkDestroyDescriptorSetLayout(device_, b.set_layout, nullptr);
  b = StorageBindings{};
}

void Context::bind_storage_buffers(VkDescriptorSet set, std::span<const Buffer* const> buffers) {
  std::vector<VkDescriptorBufferInfo> infos(buffers.size());
  std::vector<VkWriteDescriptorSet> writes;
  for (uint32_t i = 0; i < buffers.size(); ++i) {
    if (!buffers[i]->buffer) continue;
    infos[i] = {buffers[i]->buffer, 0, VK_WHOLE_SIZE};
    VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstSet = set;
    w.dstBinding = i;
    w.descriptorCount = 1;
    w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    w.pBufferInfo = &infos[i];
    writes.push_back(w);
  }
  vkUpdateDescriptorSets(device_, static_cast<uint32_t>(writes.size()), writes.data(), 0, nullptr);
}

void Context::bind_storage_range(VkDescriptorSet set, uint32_t binding, const Buffer& buffer, VkDeviceSize offset, VkDeviceSize range) {
  const VkDescriptorBufferInfo info{buffer.buffer, offset, range};
  VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
  w.dstSet = set;
  w.dstBinding = binding;
  w.descriptorCount = 1;
  w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  w.pBufferInfo = &info;
  vkUpdateDescriptorSets(device_, 1, &w, 0, nullptr);
}

core::Result<VkPipeline> Context::create_compute_pipeline(VkPipelineLayout layout, std::span<const uint32_t> spirv, const char* what,
                                                          const VkSpecializationInfo* specialization) {
  VkShaderModuleCreateInfo smci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  smci.codeSize = spirv.size_bytes();
  smci.pCode = spirv.data();
  VkShaderModule module;
  if (const VkResult r = vkCreateShaderModule(device_, &smci, nullptr, &module); r != VK_SUCCESS) {
    return make_error(error_code(r, ErrorCode::kPipeline), "vulkan: vkCreateShaderModule for {} failed: {}", what, result_name(r));
  }
  name(VK_OBJECT_TYPE_SHADER_MODULE, reinterpret_cast<uint64_t>(module), what);
  VkComputePipelineCreateInfo cpci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  cpci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  cpci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  cpci.stage.module = module;
  cpci.stage.pName = "main";
  cpci.stage.pSpecializationInfo = specialization;
  cpci.layout = layout;
  VkPipeline pipeline = VK_NULL_HANDLE;
  const VkResult r = vkCreateComputePipelines(device_, VK_NULL_HANDLE, 1, &cpci, nullptr, &pipeline);
  vkDestroyShaderModule(device_, module, nullptr);
  if (r != VK_SUCCESS) return make_error(error_code(r, ErrorCode::kPipeline), "vulkan: building the {} pipeline failed: {}", what, result_name(r));
  name(VK_OBJECT_TYPE_PIPELINE, reinterpret_cast<uint64_t>(pipeline), what);
  return pipeline;
}

}  // namespace splatcast::vk
