// Vulkan decode passes: buffers, specialization constants, the pre-recorded command buffer.
#include "splatcast/vk/gpu_decoder.h"

#include <array>
#include <cstring>

#include "splatcast/core/skeleton.h"
#include "splatcast/decode_features.spv.h"
#include "splatcast/decode_gaussians.spv.h"
#include "splatcast/decode_nodes.spv.h"
#include "splatcast/contract.h"
#include "vk_check.h"

namespace splatcast::vk {
namespace {

using core::make_error;

constexpr uint32_t kNoRow = contract::kNoRow;
constexpr uint32_t kGroupSize = contract::kDecodeNodesWorkgroup;  // the nodes and Gaussians passes' workgroup
static_assert(contract::kDecodeGaussiansWorkgroup == kGroupSize);

}  // namespace


core::Result<std::unique_ptr<GpuDecoder>> GpuDecoder::create(Context& context, const core::Model& model, bool own_output) {
  std::unique_ptr<GpuDecoder> d(new GpuDecoder(context, model, own_output));
  if (auto s = d->build(); !s) return s.error();
  return d;
}

core::Status GpuDecoder::build() {
  const core::ModelCounts& c = model_.counts();
  const core::ModelTensors& t = model_.tensors();
  const auto file = model_.layout_bytes();  // a packed model's §6 expansion
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;

  // Model bytes once, device-local; the kept-set inverse maps (row of Gaussian k, or none).
  auto mb = ctx_.create_buffer(file.size(), storage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false, "model file");
  if (!mb) return mb.error();
  model_buf_ = *mb;
  if (auto s = ctx_.upload(model_buf_, file.data(), file.size()); !s) return s;
  std::vector<uint32_t> rows(3 * size_t{c.num_gaussians}, kNoRow);
  const std::array<std::span<const uint32_t>, 3> kept = {t.bs_rotation_index, t.bs_scale_index, t.bs_color_index};
  for (size_t a = 0; a < 3; ++a) {
    for (size_t r = 0; r < kept[a].size(); ++r) rows[a * c.num_gaussians + kept[a][r]] = static_cast<uint32_t>(r);
  }
  auto rb = ctx_.create_buffer(rows.size() * 4, storage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false, "kept rows");
  if (!rb) return rb.error();
  rows_ = *rb;
  if (auto s = ctx_.upload(rows_, rows.data(), rows.size() * 4); !s) return s;

  struct Alloc {
    Buffer* buffer;
    VkDeviceSize size;
    VkBufferUsageFlags usage;
    bool host;
    const char* name;
  };
  const VkDeviceSize decoded_bytes = size_t{c.num_gaussians} * sizeof(contract::DecodedGaussian);
  const Alloc allocs[] = {
      {&frame_, sizeof(contract::FrameInputs), storage, true, "frame inputs"},
      {&features_, size_t{c.num_components} * c.feature_size * 4, storage, false, "features"},
      {&nodes_, size_t{c.num_nodes} * 16, storage, false, "node deltas"},
      {&decoded_, decoded_bytes, storage | VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false, "decoded Gaussians"},
      {&readback_, decoded_bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true, "decoded readback"},
  };
  for (const Alloc& a : allocs) {
    if (!own_output_ && (a.buffer == &decoded_ || a.buffer == &readback_)) continue;
    auto b = ctx_.create_buffer(a.size, a.usage, a.host, a.name);
    if (!b) return b.error();
    *a.buffer = *b;
  }

  // Descriptor set: six storage buffers, in the contract's order.
  auto bindings = ctx_.create_storage_bindings(contract::kDecodeBindings, 0, "decode");
  if (!bindings) return bindings.error();
  bindings_ = *bindings;
  const Buffer* bound[contract::kDecodeBindings] = {&frame_, &features_, &nodes_, &decoded_, &model_buf_, &rows_};
  ctx_.bind_storage_buffers(bindings_.set, bound);

  // Specialization constants (the contract's ids): the sizes, then every tensor's word offset.
  std::vector<uint32_t> values;
  std::vector<VkSpecializationMapEntry> entries;
  auto constant = [&](uint32_t id, uint32_t value) {
    entries.push_back({id, static_cast<uint32_t>(4 * values.size()), 4});
    values.push_back(value);
  };
  constant(contract::kSpecN, c.num_gaussians);
  constant(contract::kSpecG, c.num_components);
  constant(contract::kSpecB, c.feature_size);
  constant(contract::kSpecH, c.hidden_size);
  constant(contract::kSpecNs, c.num_nodes);
  constant(contract::kSpecNodeIndexU32, t.node_index32.empty() ? 0u : 1u);
  for (const contract::TensorSpec& spec : contract::kTensors) {
    if (spec.spec_id < 0) continue;
    uint64_t offset = 0;
    for (const core::TensorEntry& e : model_.tensor_table()) {
      if (e.name == spec.name) offset = e.offset;
    }
    constant(static_cast<uint32_t>(spec.spec_id), static_cast<uint32_t>(offset / 4));
  }
  const VkSpecializationInfo spec{static_cast<uint32_t>(entries.size()), entries.data(), values.size() * 4, values.data()};

  struct Shader {
    std::span<const uint32_t> code;
    const char* name;
  };
  const Shader shaders[] = {{kSpirvDecodeFeatures, "decode_features"},
                            {kSpirvDecodeNodes, "decode_nodes"},
                            {kSpirvDecodeGaussians, "decode_gaussians"}};
  for (const Shader& s : shaders) {
    auto pipeline = ctx_.create_compute_pipeline(bindings_.pipeline_layout, s.code, s.name, &spec);
    if (!pipeline) return pipeline.error();
    pipelines_.push_back(*pipeline);
  }

  // Record the frame once: three dispatches with barriers; and a readback copy.
  auto decode_cb = ctx_.allocate_command_buffer("decode frame");
  if (!decode_cb) return decode_cb.error();
  decode_cb_ = *decode_cb;
  auto readback_cb = ctx_.allocate_command_buffer("decode readback");
  if (!readback_cb) return readback_cb.error();
  readback_cb_ = *readback_cb;
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  vkBeginCommandBuffer(decode_cb_, &bi);
  if (own_output_) record(decode_cb_);  // without an output of its own, binding 3 is set later
  vkEndCommandBuffer(decode_cb_);
  vkBeginCommandBuffer(readback_cb_, &bi);
  if (own_output_) {
    const VkBufferCopy copy{0, 0, decoded_.size};
    vkCmdCopyBuffer(readback_cb_, decoded_.buffer, readback_.buffer, 1, &copy);
    memory_barrier(readback_cb_, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_HOST_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                   VK_PIPELINE_STAGE_HOST_BIT);
  }
  vkEndCommandBuffer(readback_cb_);
  auto fence = ctx_.create_fence("decode done");
  if (!fence) return fence.error();
  fence_ = *fence;
  return core::ok_status();
}

void GpuDecoder::set_output(const Buffer& buffer, VkDeviceSize offset) {
  ctx_.bind_storage_range(bindings_.set, 3, buffer, offset, VkDeviceSize{model_.counts().num_gaussians} * sizeof(contract::DecodedGaussian));
}

void GpuDecoder::record_pass(VkCommandBuffer cb, size_t pass) const {
  const core::ModelCounts& c = model_.counts();
  const uint32_t groups[3] = {c.num_components, (c.num_nodes + kGroupSize - 1) / kGroupSize,
                              (c.num_gaussians + kGroupSize - 1) / kGroupSize};
  vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_COMPUTE, bindings_.pipeline_layout, 0, 1, &bindings_.set, 0, nullptr);
  vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_COMPUTE, pipelines_[pass]);
  vkCmdDispatch(cb, groups[pass], 1, 1);
}

void GpuDecoder::record_all(VkCommandBuffer cb, std::span<const GpuDecoder* const> decoders) {
  for (size_t p = 0; p < 3; ++p) {
    for (const GpuDecoder* d : decoders) d->record_pass(cb, p);
    memory_barrier(cb, VK_ACCESS_SHADER_WRITE_BIT, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT,
                   VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT);
  }
}

void GpuDecoder::record(VkCommandBuffer cb) const {
  const GpuDecoder* self[1] = {this};
  record_all(cb, self);
}

void GpuDecoder::write_frame(std::span<const float> pose) {
  auto* frame = static_cast<contract::FrameInputs*>(frame_.mapped);
  std::array<core::Affine34, core::kNumJoints> skin;
  core::forward_kinematics(pose, model_.parents(), model_.tensors().joint_rest, skin);
  for (uint32_t i = 0; i < contract::kThetaSize; ++i) frame->theta[i] = pose[static_cast<size_t>(core::kBodyPose + i)];
  for (size_t j = 0; j < skin.size(); ++j) std::memcpy(&frame->skin[12 * j], skin[j].data(), 48);
}

core::Status GpuDecoder::decode(std::span<const float> pose) {
  if (!own_output_) return make_error(core::ErrorCode::kInternal, "gpu decode: this decoder writes into a room's cloud (record it)");
  if (pose.size() != core::kPoseSize) return make_error("gpu decode: pose has {} values (need {})", pose.size(), core::kPoseSize);
  write_frame(pose);
  return ctx_.submit_and_wait(decode_cb_, fence_);
}

core::Status GpuDecoder::decode_to_cloud(std::span<const float> pose, core::GaussianCloud& out) {
  if (auto s = decode(pose); !s) return s;
  if (auto s = ctx_.submit_and_wait(readback_cb_, fence_); !s) return s;
  const size_t n = model_.counts().num_gaussians;
  out.resize(n);
  const auto* g = static_cast<const contract::DecodedGaussian*>(readback_.mapped);
  for (size_t k = 0; k < n; ++k) {
    std::memcpy(&out.mean[3 * k], g[k].mean, 12);
    std::memcpy(&out.cov[6 * k], g[k].cov, 24);
    std::memcpy(&out.color[3 * k], g[k].color, 12);
    out.opacity[k] = g[k].opacity;
  }
  return core::ok_status();
}

GpuDecoder::~GpuDecoder() {
  const VkDevice dev = ctx_.device();
  vkDeviceWaitIdle(dev);
  if (fence_) vkDestroyFence(dev, fence_, nullptr);
  VkCommandBuffer cbs[2] = {decode_cb_, readback_cb_};
  for (VkCommandBuffer cb : cbs) {
    if (cb) vkFreeCommandBuffers(dev, ctx_.command_pool(), 1, &cb);
  }
  for (VkPipeline p : pipelines_) vkDestroyPipeline(dev, p, nullptr);
  ctx_.destroy_storage_bindings(bindings_);
  for (Buffer* b : {&model_buf_, &rows_, &frame_, &features_, &nodes_, &decoded_, &readback_}) ctx_.destroy_buffer(*b);
}

}  // namespace splatcast::vk
