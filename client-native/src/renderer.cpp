// The Vulkan splat pipeline: pipelines, buffers that grow on demand, the per-frame command buffer.
#include "splatcast/vk/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "splatcast/core/pose.h"
#include "splatcast/emit.spv.h"
#include "splatcast/contract.h"
#include "splatcast/pairs.spv.h"
#include "splatcast/project.spv.h"
#include "splatcast/quad_frag.spv.h"
#include "splatcast/quad_resolve.spv.h"
#include "splatcast/quad_vert.spv.h"
#include "splatcast/radix_hist.spv.h"
#include "splatcast/radix_scatter.spv.h"
#include "splatcast/ranges.spv.h"
#include "splatcast/raster.spv.h"
#include "splatcast/scan_add.spv.h"
#include "splatcast/scan_blocks.spv.h"
#include "splatcast/scan_sums.spv.h"
#include "vk_check.h"

namespace splatcast::vk {
namespace {

using core::make_error;

enum Pass {
  kProject, kScanBlocks, kScanSums, kScanAdd, kPairs, kEmit, kRadixHist, kRadixScatter, kRanges, kRaster, kQuadResolve, kNumPasses
};
constexpr uint32_t kBindings = contract::kRasterBindings;
constexpr VkFormat kQuadFormat = VK_FORMAT_R16G16B16A16_SFLOAT;  // blendable on every Vulkan device (spec-mandated)
constexpr uint32_t kTile = contract::kTile;
constexpr uint32_t kScanBlock = contract::kScanBlock;
// The width of the one-dimensional passes, every one of which the contract gives 256 (but pairs).
constexpr uint32_t kGroup = contract::kProjectWorkgroup;
static_assert(contract::kEmitWorkgroup == kGroup && contract::kRangesWorkgroup == kGroup && contract::kScanBlocksWorkgroup == kGroup &&
              contract::kScanSumsWorkgroup == kGroup && contract::kScanAddWorkgroup == kGroup && contract::kRadixHistWorkgroup == kGroup &&
              contract::kRadixScatterWorkgroup == kGroup && contract::kQuadResolveWorkgroup == kGroup && contract::kRadixBins == kGroup);
static_assert(contract::kRasterWorkgroupX == kTile && contract::kRasterWorkgroupY == kTile, "one raster workgroup per tile");
using contract::Push;

enum Stamp { kStart, kDecoded, kProjected, kScanned, kEmitted, kSorted, kRasterized, kEnd, kSortSteps };
constexpr uint32_t kNumStamps = kSortSteps + 6 * 3;  // plus, per radix pass: after hist, scan, scatter

// Compute (or transfer) writes visible to later compute passes, and to indirect-argument reads.
void compute_barrier(VkCommandBuffer cb, bool indirect = false) {
  memory_barrier(cb, VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT,
                 VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | (indirect ? VkAccessFlags{VK_ACCESS_INDIRECT_COMMAND_READ_BIT} : VkAccessFlags{0}),
                 VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                 VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | (indirect ? VkPipelineStageFlags{VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT} : VkPipelineStageFlags{0}));
}

uint32_t groups_of(uint32_t n) { return (n + kGroup - 1) / kGroup; }

// What both paths record the same way: timestamps, passes, push constants, indirect dispatches,
// the exclusive scan, and the frame's opening (queries reset, the avatar decoded).
struct Recorder {
  VkCommandBuffer cb;
  VkPipelineLayout layout;
  const std::vector<VkPipeline>& pipelines;
  VkBuffer counters;
  VkQueryPool queries;
  bool timestamps;
  uint32_t num_gaussians;

  void stamp(uint32_t query) const {
    if (timestamps) vkCmdWriteTimestamp(cb, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries, query);
  }
  void bind(Pass p) const { vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_COMPUTE, pipelines[p]); }
  void push(const Push& p) const { vkCmdPushConstants(cb, layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(Push), &p); }
  void indirect(Pass p) const {
    bind(p);
    vkCmdDispatchIndirect(cb, counters, offsetof(contract::Counters, dispatch));
  }
  // The exclusive scan (1024 elements per workgroup) of the offsets (target 0, direct dispatch) or
  // of the radix histograms (target 1, indirect: their size is only known on the GPU).
  void scan(uint32_t target, const Push& base) const {
    Push p = base;
    p.scan_target = target;
    push(p);
    for (Pass step : {kScanBlocks, kScanSums, kScanAdd}) {
      bind(step);
      if (step == kScanSums) {
        vkCmdDispatch(cb, 1, 1, 1);
      } else if (target == 0) {
        vkCmdDispatch(cb, (num_gaussians + kScanBlock - 1) / kScanBlock, 1, 1);
      } else {
        vkCmdDispatchIndirect(cb, counters, offsetof(contract::Counters, scan_dispatch));
      }
      compute_barrier(cb);
    }
  }
  // Projection, the scan of its counts, the totals and indirect arguments, then the keys: the
  // same passes for tiles (pairs per tile) and quads (one key per visible splat).
  void project_and_emit(const Push& zero) const {
    const uint32_t groups = groups_of(num_gaussians);
    push(zero);
    bind(kProject);
    vkCmdDispatch(cb, groups, 1, 1);
    compute_barrier(cb);
    stamp(kProjected);
    scan(0, zero);
    bind(kPairs);
    vkCmdDispatch(cb, 1, 1, 1);
    compute_barrier(cb, true);
    stamp(kScanned);
    bind(kEmit);
    vkCmdDispatch(cb, groups, 1, 1);
    compute_barrier(cb);
    stamp(kEmitted);
  }
  void begin(std::span<const GpuDecoder* const> decoders) const {
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vkBeginCommandBuffer(cb, &bi);
    if (timestamps) vkCmdResetQueryPool(cb, queries, 0, kNumStamps);
    stamp(kStart);
    if (!decoders.empty()) GpuDecoder::record_all(cb, decoders);
    stamp(kDecoded);
  }
};

// One attachment, cleared to (0, 0, 0, 0) — no colour, full transmittance — and left ready to be
// copied out: what a tile-based GPU keeps on chip for the whole pass.
core::Result<VkRenderPass> make_quad_render_pass(Context& ctx) {
  VkAttachmentDescription color{};
  color.format = kQuadFormat;
  color.samples = VK_SAMPLE_COUNT_1_BIT;
  color.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  color.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  color.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  color.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  color.finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
  const VkAttachmentReference ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  VkSubpassDescription subpass{};
  subpass.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  subpass.colorAttachmentCount = 1;
  subpass.pColorAttachments = &ref;
  // In: the compute passes wrote the splats, the sorted order and the draw count. Out: the copy.
  VkSubpassDependency deps[2]{};
  deps[0].srcSubpass = VK_SUBPASS_EXTERNAL;
  deps[0].dstSubpass = 0;
  deps[0].srcStageMask = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
  deps[0].dstStageMask = VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_VERTEX_SHADER_BIT |
                         VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  deps[0].srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT;
  deps[0].dstAccessMask = VK_ACCESS_INDIRECT_COMMAND_READ_BIT | VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  deps[1].srcSubpass = 0;
  deps[1].dstSubpass = VK_SUBPASS_EXTERNAL;
  deps[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  deps[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
  deps[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  deps[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
  VkRenderPassCreateInfo rpci{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
  rpci.attachmentCount = 1;
  rpci.pAttachments = &color;
  rpci.subpassCount = 1;
  rpci.pSubpasses = &subpass;
  rpci.dependencyCount = 2;
  rpci.pDependencies = deps;
  VkRenderPass rp = VK_NULL_HANDLE;
  SPLATCAST_VK_TRY(vkCreateRenderPass(ctx.device(), &rpci, nullptr, &rp), "vkCreateRenderPass");
  ctx.name(VK_OBJECT_TYPE_RENDER_PASS, reinterpret_cast<uint64_t>(rp), "quad splats");
  return rp;
}

// Quads as two triangles per splat in one non-instanced list, no vertex buffers, the "over" blend: back to
// front, dst = src + (1 − src.α) · dst on premultiplied colour and on α (measured more exact in
// RGBA16F than front-to-back "under", whose coverage near 1 loses the precision later splats need).
core::Result<VkPipeline> make_quad_pipeline(Context& ctx, VkPipelineLayout layout, VkRenderPass render_pass) {
  const VkDevice dev = ctx.device();
  VkShaderModule modules[2] = {VK_NULL_HANDLE, VK_NULL_HANDLE};
  const std::span<const uint32_t> code[2] = {kSpirvQuadVert, kSpirvQuadFrag};
  for (int i = 0; i < 2; ++i) {
    VkShaderModuleCreateInfo smci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    smci.codeSize = code[i].size_bytes();
    smci.pCode = code[i].data();
    if (vkCreateShaderModule(dev, &smci, nullptr, &modules[i]) != VK_SUCCESS) {
      if (modules[0]) vkDestroyShaderModule(dev, modules[0], nullptr);
      return make_error(core::ErrorCode::kPipeline, "vulkan: the quad shaders do not load");
    }
    ctx.name(VK_OBJECT_TYPE_SHADER_MODULE, reinterpret_cast<uint64_t>(modules[i]), i == 0 ? "quad.vert" : "quad.frag");
  }
  VkPipelineShaderStageCreateInfo stages[2]{};
  for (int i = 0; i < 2; ++i) {
    stages[i].sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    stages[i].stage = i == 0 ? VK_SHADER_STAGE_VERTEX_BIT : VK_SHADER_STAGE_FRAGMENT_BIT;
    stages[i].module = modules[i];
    stages[i].pName = "main";
  }
  VkPipelineVertexInputStateCreateInfo vertex_input{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
  VkPipelineInputAssemblyStateCreateInfo assembly{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
  assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  VkPipelineViewportStateCreateInfo viewport{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  viewport.viewportCount = 1;
  viewport.scissorCount = 1;
  VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  raster.polygonMode = VK_POLYGON_MODE_FILL;
  raster.cullMode = VK_CULL_MODE_NONE;
  raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  raster.lineWidth = 1.0f;
  VkPipelineMultisampleStateCreateInfo multisample{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
  multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  VkPipelineColorBlendAttachmentState blend{};
  blend.blendEnable = VK_TRUE;
  blend.srcColorBlendFactor = VK_BLEND_FACTOR_ONE;
  blend.dstColorBlendFactor = VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA;
  blend.colorBlendOp = VK_BLEND_OP_ADD;
  blend.srcAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
  blend.dstAlphaBlendFactor = VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA;
  blend.alphaBlendOp = VK_BLEND_OP_ADD;
  blend.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
  VkPipelineColorBlendStateCreateInfo blend_state{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
  blend_state.attachmentCount = 1;
  blend_state.pAttachments = &blend;
  const VkDynamicState dynamic_states[2] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
  VkPipelineDynamicStateCreateInfo dynamic{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
  dynamic.dynamicStateCount = 2;
  dynamic.pDynamicStates = dynamic_states;
  VkGraphicsPipelineCreateInfo gpci{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
  gpci.stageCount = 2;
  gpci.pStages = stages;
  gpci.pVertexInputState = &vertex_input;
  gpci.pInputAssemblyState = &assembly;
  gpci.pViewportState = &viewport;
  gpci.pRasterizationState = &raster;
  gpci.pMultisampleState = &multisample;
  gpci.pColorBlendState = &blend_state;
  gpci.pDynamicState = &dynamic;
  gpci.layout = layout;
  gpci.renderPass = render_pass;
  VkPipeline pipeline = VK_NULL_HANDLE;
  const VkResult r = vkCreateGraphicsPipelines(dev, VK_NULL_HANDLE, 1, &gpci, nullptr, &pipeline);
  for (VkShaderModule m : modules) vkDestroyShaderModule(dev, m, nullptr);
  if (r != VK_SUCCESS) return make_error(error_code(r, core::ErrorCode::kPipeline), "vulkan: building the quad pipeline failed: {}", result_name(r));
  ctx.name(VK_OBJECT_TYPE_PIPELINE, reinterpret_cast<uint64_t>(pipeline), "quad splats");
  return pipeline;
}

}  // namespace

const char* raster_path_name(RasterPath path) { return path == RasterPath::kQuads ? "quads" : "tiles"; }

core::Result<RasterPath> parse_raster_path(std::string_view name) {
  if (name == "quads") return RasterPath::kQuads;
  if (name == "tiles") return RasterPath::kTiles;
  return make_error(core::ErrorCode::kInvalidArgument, "raster path '{}': use quads or tiles", name);
}


core::Result<std::unique_ptr<Renderer>> Renderer::create(Context& context) {
  std::unique_ptr<Renderer> r(new Renderer(context));
  if (auto s = r->init(); !s) return s.error();
  return r;
}

core::Status Renderer::init() {
  const VkDevice dev = ctx_.device();
  auto bindings = ctx_.create_storage_bindings(kBindings, sizeof(Push), "raster", VK_SHADER_STAGE_COMPUTE_BIT | VK_SHADER_STAGE_VERTEX_BIT);
  if (!bindings) return bindings.error();
  bindings_ = *bindings;
  struct Shader {
    std::span<const uint32_t> code;
    const char* name;
  };
  const Shader shaders[kNumPasses] = {
      {kSpirvProject, "project"},       {kSpirvScanBlocks, "scan_blocks"},     {kSpirvScanSums, "scan_sums"},
      {kSpirvScanAdd, "scan_add"},      {kSpirvPairs, "pairs"},                {kSpirvEmit, "emit"},
      {kSpirvRadixHist, "radix_hist"},  {kSpirvRadixScatter, "radix_scatter"}, {kSpirvRanges, "ranges"},
      {kSpirvRaster, "raster"},         {kSpirvQuadResolve, "quad_resolve"},
  };
  for (const Shader& s : shaders) {
    auto pipeline = ctx_.create_compute_pipeline(bindings_.pipeline_layout, s.code, s.name);
    if (!pipeline) return pipeline.error();
    pipelines_.push_back(*pipeline);
  }
  if (ctx_.graphics()) {
    auto rp = make_quad_render_pass(ctx_);
    if (!rp) return rp.error();
    render_pass_ = *rp;
    auto qp = make_quad_pipeline(ctx_, bindings_.pipeline_layout, render_pass_);
    if (!qp) return qp.error();
    quad_pipeline_ = *qp;
  }
  auto cb = ctx_.allocate_command_buffer("render frame");
  if (!cb) return cb.error();
  cb_ = *cb;
  auto fence = ctx_.create_fence("render frame done");
  if (!fence) return fence.error();
  fence_ = *fence;
  timestamps_ = ctx_.properties().limits.timestampComputeAndGraphics == VK_TRUE;
  if (timestamps_) {
    VkQueryPoolCreateInfo qpci{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qpci.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qpci.queryCount = kNumStamps;
    SPLATCAST_VK_TRY(vkCreateQueryPool(dev, &qpci, nullptr, &queries_), "vkCreateQueryPool");
    ctx_.name(VK_OBJECT_TYPE_QUERY_POOL, reinterpret_cast<uint64_t>(queries_), "pass timestamps");
  }
  auto p = ctx_.create_buffer(sizeof(contract::RasterParams), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true, "raster params");
  if (!p) return p.error();
  params_ = *p;
  auto c = ctx_.create_buffer(sizeof(contract::Counters), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT, true,
                              "counters");
  if (!c) return c.error();
  counters_ = *c;
  return core::ok_status();
}

core::Status Renderer::ensure_capacity(uint32_t gaussians, uint32_t pairs, uint32_t tiles, uint32_t pixels) {
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  auto grow = [&](Buffer& b, VkDeviceSize bytes, VkBufferUsageFlags usage, bool host, const char* name) -> core::Status {
    ctx_.destroy_buffer(b);
    auto nb = ctx_.create_buffer(std::max<VkDeviceSize>(bytes, 16), usage, host, name);
    if (!nb) return nb.error();
    b = *nb;
    return core::ok_status();
  };
  const bool grows = gaussians > cap_gaussians_ || pairs > cap_pairs_ || tiles > cap_tiles_ || pixels > cap_pixels_;
  if (!grows) return core::ok_status();
  vkDeviceWaitIdle(ctx_.device());  // only when a buffer must be replaced
  bool changed = false;
  if (gaussians > cap_gaussians_) {
    cap_gaussians_ = gaussians;
    if (auto s = grow(splats_, uint64_t{gaussians} * sizeof(contract::ProjectedSplat), storage, false, "projected splats"); !s) return s;
    if (auto s = grow(offsets_, uint64_t{gaussians} * 4, storage, false, "tile offsets"); !s) return s;
    changed = true;
  }
  if (pairs > cap_pairs_) {
    cap_pairs_ = (pairs + kGroup - 1) / kGroup * kGroup;
    const uint64_t bytes = uint64_t{cap_pairs_} * 4 * 2;  // two halves: ping-pong
    if (auto s = grow(keys_lo_, bytes, storage, false, "keys (depth)"); !s) return s;
    if (auto s = grow(keys_hi_, bytes, storage | VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false, "keys (tile)"); !s) return s;
    if (auto s = grow(values_, bytes, storage | VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false, "values"); !s) return s;
    if (auto s = grow(hist_, uint64_t{cap_pairs_} * 4, storage, false, "radix histograms"); !s) return s;
    changed = true;
  }
  const uint32_t blocks = std::max(groups_of(cap_gaussians_), groups_of(cap_pairs_)) + 1;
  if (changed) {
    if (auto s = grow(sums_, uint64_t{blocks} * 4, storage, false, "scan sums"); !s) return s;
  }
  if (tiles > cap_tiles_) {
    cap_tiles_ = tiles;
    if (auto s = grow(ranges_, uint64_t{tiles} * 8, storage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false, "tile ranges"); !s) return s;
    changed = true;
  }
  if (pixels > cap_pixels_) {
    cap_pixels_ = pixels;
    if (auto s = grow(image_, uint64_t{pixels} * 4, storage | VK_BUFFER_USAGE_TRANSFER_SRC_BIT, false, "image"); !s) return s;
    if (auto s = grow(readback_, uint64_t{pixels} * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true, "image readback"); !s) return s;
    if (auto s = grow(hdr_, uint64_t{pixels} * 8, storage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false, "quad target copy"); !s) return s;
    changed = true;
  }
  if (changed) update_descriptors();
  return core::ok_status();
}

void Renderer::update_descriptors() {
  const Buffer* cloud = !room_.empty() ? &room_cloud_ : decoder_ ? &decoder_->decoded_buffer() : &scene_;
  const Buffer* bound[kBindings] = {&params_, cloud, &splats_, &offsets_, &counters_, &keys_lo_, &keys_hi_,
                                    &values_, &hist_, &sums_, &ranges_, &image_, &hdr_};
  ctx_.bind_storage_buffers(bindings_.set, bound);
}

core::Status Renderer::load(const core::Model& model) {
  vkDeviceWaitIdle(ctx_.device());
  clear_room();
  decoder_.reset();
  auto d = GpuDecoder::create(ctx_, model);
  if (!d) return d.error();
  decoder_ = std::move(*d);
  ctx_.destroy_buffer(scene_);
  num_gaussians_ = model.counts().num_gaussians;
  if (auto s = ensure_capacity(num_gaussians_, std::max(cap_pairs_, num_gaussians_ * 4), cap_tiles_, cap_pixels_); !s) return s;
  update_descriptors();
  return core::ok_status();
}

core::Status Renderer::load_scene(const core::GaussianCloud& cloud) {
  if (cloud.size() == 0) return make_error("vulkan renderer: the scene has no Gaussians");
  if (cloud.size() > (1u << 24)) return make_error("vulkan renderer: {} Gaussians is above the limit of 2^24", cloud.size());
  vkDeviceWaitIdle(ctx_.device());
  clear_room();
  decoder_.reset();
  ctx_.destroy_buffer(scene_);
  const size_t n = cloud.size();
  std::vector<contract::DecodedGaussian> g(n);
  for (size_t k = 0; k < n; ++k) {
    std::memcpy(g[k].mean, &cloud.mean[3 * k], 12);
    g[k].opacity = cloud.opacity[k];
    std::memcpy(g[k].cov, &cloud.cov[6 * k], 24);
    g[k].pad0[0] = g[k].pad0[1] = 0;
    std::memcpy(g[k].color, &cloud.color[3 * k], 12);
    g[k].pad1 = 0;
  }
  auto b = ctx_.create_buffer(n * sizeof(contract::DecodedGaussian), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                              false, "scene Gaussians");
  if (!b) return b.error();
  scene_ = *b;
  if (auto s = ctx_.upload(scene_, g.data(), n * sizeof(contract::DecodedGaussian)); !s) return s;
  num_gaussians_ = static_cast<uint32_t>(n);
  if (auto s = ensure_capacity(num_gaussians_, std::max(cap_pairs_, num_gaussians_ * 4), cap_tiles_, cap_pixels_); !s) return s;
  update_descriptors();
  return core::ok_status();
}

void Renderer::record(VkCommandBuffer cb, uint32_t tiles_x, uint32_t tiles_y, uint32_t pixels, bool readback) {
  const Recorder rec{cb, bindings_.pipeline_layout, pipelines_, counters_.buffer, queries_, timestamps_, num_gaussians_};
  rec.begin(decoders());
  vkCmdFillBuffer(cb, ranges_.buffer, 0, uint64_t{tiles_x} * tiles_y * 8, 0);
  vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_COMPUTE, bindings_.pipeline_layout, 0, 1, &bindings_.set, 0, nullptr);
  const Push zero{0, 0, 0, 0, 0};
  rec.project_and_emit(zero);
  // Stable LSD radix sort: four bytes of depth, then two of the tile id; ping-pong halves.
  for (uint32_t pass = 0; pass < 6; ++pass) {
    const Push p{8 * (pass % 4), pass < 4 ? 0u : 1u, (pass % 2) * cap_pairs_, ((pass + 1) % 2) * cap_pairs_, 1};
    rec.push(p);
    rec.indirect(kRadixHist);
    compute_barrier(cb);
    rec.stamp(kSortSteps + 3 * pass);
    rec.scan(1, p);
    rec.stamp(kSortSteps + 3 * pass + 1);
    rec.push(p);
    rec.indirect(kRadixScatter);
    compute_barrier(cb);
    rec.stamp(kSortSteps + 3 * pass + 2);
  }
  rec.stamp(kSorted);
  rec.push(zero);
  rec.indirect(kRanges);
  compute_barrier(cb);
  rec.bind(kRaster);
  vkCmdDispatch(cb, tiles_x, tiles_y, 1);
  rec.stamp(kRasterized);
  memory_barrier(cb, VK_ACCESS_SHADER_WRITE_BIT, VK_ACCESS_TRANSFER_READ_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                 VK_PIPELINE_STAGE_TRANSFER_BIT);
  const VkBufferCopy copy{0, 0, uint64_t{pixels} * 4};
  if (readback) vkCmdCopyBuffer(cb, image_.buffer, readback_.buffer, 1, &copy);
  memory_barrier(cb, VK_ACCESS_TRANSFER_WRITE_BIT | VK_ACCESS_SHADER_WRITE_BIT, VK_ACCESS_HOST_READ_BIT,
                 VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_HOST_BIT);
  rec.stamp(kEnd);
  vkEndCommandBuffer(cb);
}

core::Status Renderer::ensure_quad_target(uint32_t width, uint32_t height) {
  if (color_.image && color_.width == width && color_.height == height) return core::ok_status();
  vkDeviceWaitIdle(ctx_.device());  // only when the image size changes
  if (framebuffer_) vkDestroyFramebuffer(ctx_.device(), framebuffer_, nullptr);
  framebuffer_ = VK_NULL_HANDLE;
  ctx_.destroy_image(color_);
  auto im = ctx_.create_color_target(width, height, kQuadFormat, VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                                     "quad target (RGBA16F)");
  if (!im) return im.error();
  color_ = *im;
  VkFramebufferCreateInfo fci{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
  fci.renderPass = render_pass_;
  fci.attachmentCount = 1;
  fci.pAttachments = &color_.view;
  fci.width = width;
  fci.height = height;
  fci.layers = 1;
  SPLATCAST_VK_TRY(vkCreateFramebuffer(ctx_.device(), &fci, nullptr, &framebuffer_), "vkCreateFramebuffer");
  ctx_.name(VK_OBJECT_TYPE_FRAMEBUFFER, reinterpret_cast<uint64_t>(framebuffer_), "quad target");
  return core::ok_status();
}

void Renderer::record_quads(VkCommandBuffer cb, uint32_t width, uint32_t height, uint32_t sort_passes, bool readback) {
  const Recorder rec{cb, bindings_.pipeline_layout, pipelines_, counters_.buffer, queries_, timestamps_, num_gaussians_};
  rec.begin(decoders());
  vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_COMPUTE, bindings_.pipeline_layout, 0, 1, &bindings_.set, 0, nullptr);
  // One key per visible splat: projection (with the visible depth range), a scan of the 0/1
  // counts, the count and the indirect draw, the keys in index order.
  const Push zero{0, 0, 0, 0, 0};
  rec.project_and_emit(zero);
  // As many 8-bit radix passes as the key has bytes, over the depth word only.
  for (uint32_t pass = 0; pass < sort_passes; ++pass) {
    const Push p{8 * pass, 0, (pass % 2) * cap_pairs_, ((pass + 1) % 2) * cap_pairs_, 1};
    rec.push(p);
    rec.indirect(kRadixHist);
    compute_barrier(cb);
    rec.scan(1, p);
    rec.push(p);
    rec.indirect(kRadixScatter);
    compute_barrier(cb);
  }
  rec.stamp(kSorted);
  VkClearValue clear{};
  clear.color = {{0.0f, 0.0f, 0.0f, 0.0f}};
  VkRenderPassBeginInfo rpbi{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
  rpbi.renderPass = render_pass_;
  rpbi.framebuffer = framebuffer_;
  rpbi.renderArea = {{0, 0}, {width, height}};
  rpbi.clearValueCount = 1;
  rpbi.pClearValues = &clear;
  vkCmdBeginRenderPass(cb, &rpbi, VK_SUBPASS_CONTENTS_INLINE);
  vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, quad_pipeline_);
  vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, bindings_.pipeline_layout, 0, 1, &bindings_.set, 0, nullptr);
  const VkViewport viewport{0.0f, 0.0f, static_cast<float>(width), static_cast<float>(height), 0.0f, 1.0f};
  const VkRect2D scissor{{0, 0}, {width, height}};
  vkCmdSetViewport(cb, 0, 1, &viewport);
  vkCmdSetScissor(cb, 0, 1, &scissor);
  vkCmdDrawIndirect(cb, counters_.buffer, offsetof(contract::Counters, draw), 1, sizeof(VkDrawIndirectCommand));
  vkCmdEndRenderPass(cb);
  // The blended target, over the background, to the RGBA8 image.
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {width, height, 1};
  vkCmdCopyImageToBuffer(cb, color_.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, hdr_.buffer, 1, &region);
  compute_barrier(cb);
  rec.bind(kQuadResolve);
  vkCmdDispatch(cb, groups_of(width * height), 1, 1);
  rec.stamp(kRasterized);
  memory_barrier(cb, VK_ACCESS_SHADER_WRITE_BIT, VK_ACCESS_TRANSFER_READ_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                 VK_PIPELINE_STAGE_TRANSFER_BIT);
  const VkBufferCopy copy{0, 0, uint64_t{width} * height * 4};
  if (readback) vkCmdCopyBuffer(cb, image_.buffer, readback_.buffer, 1, &copy);
  memory_barrier(cb, VK_ACCESS_TRANSFER_WRITE_BIT | VK_ACCESS_SHADER_WRITE_BIT, VK_ACCESS_HOST_READ_BIT,
                 VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_HOST_BIT);
  rec.stamp(kEnd);
  vkEndCommandBuffer(cb);
}

core::Status Renderer::draw(const core::Camera& camera, const RenderOptions& options, bool& overflow) {
  const bool readback = options.readback;
  const auto w = static_cast<uint32_t>(camera.width), h = static_cast<uint32_t>(camera.height);
  const uint32_t tiles_x = (w + kTile - 1) / kTile, tiles_y = (h + kTile - 1) / kTile;
  if (uint64_t{tiles_x} * tiles_y > 65536) return make_error("vulkan renderer: {}x{} needs more than 65536 tiles (4096x4096 at most)", w, h);
  const bool quads = options.raster == RasterPath::kQuads;
  if (quads && !quad_pipeline_) return make_error("vulkan renderer: device '{}' cannot draw (no graphics queue): use the tile path", ctx_.device_name());
  if (quads && options.quad_key_bits != 16 && options.quad_key_bits != 24 && options.quad_key_bits != 32) {
    return make_error("vulkan renderer: quad depth keys of {} bits (use 16, 24 or 32)", options.quad_key_bits);
  }
  if (auto s = ensure_capacity(num_gaussians_, cap_pairs_, tiles_x * tiles_y, w * h); !s) return s;
  if (quads) {
    if (auto s = ensure_quad_target(w, h); !s) return s;
  }
  const uint32_t sort_passes = quads ? options.quad_key_bits / 8 : 6;
  auto* p = static_cast<contract::RasterParams*>(params_.mapped);
  for (int i = 0; i < 9; ++i) p->rotation[i] = static_cast<float>(camera.rotation[static_cast<size_t>(i)]);
  for (int i = 0; i < 3; ++i) p->translation[i] = static_cast<float>(camera.translation[static_cast<size_t>(i)]);
  p->fx = static_cast<float>(camera.fx);
  p->fy = static_cast<float>(camera.fy);
  p->cx = static_cast<float>(camera.cx);
  p->cy = static_cast<float>(camera.cy);
  // The same float arithmetic as the CPU reference.
  p->lim_x = contract::kFrustumClamp * 0.5f * static_cast<float>(camera.width) / p->fx;
  p->lim_y = contract::kFrustumClamp * 0.5f * static_cast<float>(camera.height) / p->fy;
  p->width = w;
  p->height = h;
  p->tiles_x = tiles_x;
  p->tiles_y = tiles_y;
  p->num_gaussians = num_gaussians_;
  p->pair_capacity = cap_pairs_;
  for (int i = 0; i < 3; ++i) p->background[i] = options.background[static_cast<size_t>(i)];
  p->quads = quads ? 1u : 0u;
  p->key_bits = quads ? options.quad_key_bits : 32u;
  p->sorted_half = (sort_passes % 2) * cap_pairs_;  // where the last radix pass wrote
  p->pad0[0] = p->pad0[1] = 0;
  auto* reset = static_cast<contract::Counters*>(counters_.mapped);
  reset->depth_min = 0xffffffffu;
  reset->depth_max = 0;
  vkResetCommandBuffer(cb_, 0);
  if (quads) {
    record_quads(cb_, w, h, sort_passes, readback);
  } else {
    record(cb_, tiles_x, tiles_y, w * h, readback);
  }
  if (auto s = ctx_.submit_and_wait(cb_, fence_); !s) return s;
  const auto* counters = static_cast<const contract::Counters*>(counters_.mapped);
  overflow = counters->overflow != 0;
  timings_ = GpuTimings{};
  timings_.pairs = counters->num_pairs;
  timings_.raster = options.raster;
  if (overflow) return ensure_capacity(num_gaussians_, counters->num_pairs + counters->num_pairs / 4, tiles_x * tiles_y, w * h);
  if (timestamps_) {
    uint64_t t[kNumStamps];
    const uint32_t written = quads ? uint32_t{kSortSteps} : kNumStamps;  // the quads write no per-radix-pass stamps
    if (vkGetQueryPoolResults(ctx_.device(), queries_, 0, written, written * 8, t, 8, VK_QUERY_RESULT_64_BIT) == VK_SUCCESS) {
      const double period = ctx_.properties().limits.timestampPeriod * 1e-6;  // ns -> ms
      auto ms = [&](uint32_t a, uint32_t b) { return static_cast<double>(t[b] - t[a]) * period; };
      for (uint32_t pass = 0; pass < 6 && !quads; ++pass) {
        const uint32_t q = kSortSteps + 3 * pass;
        timings_.sort_hist_ms += ms(pass == 0 ? uint32_t{kEmitted} : q - 1, q);
        timings_.sort_scan_ms += ms(q, q + 1);
        timings_.sort_scatter_ms += ms(q + 1, q + 2);
      }
      timings_.valid = true;
      timings_.decode_ms = ms(kStart, kDecoded);
      timings_.project_ms = ms(kDecoded, kProjected);
      timings_.scan_ms = ms(kProjected, kScanned);
      timings_.emit_ms = ms(kScanned, kEmitted);
      timings_.sort_ms = ms(kEmitted, kSorted);
      timings_.raster_ms = ms(kSorted, kRasterized);
      timings_.readback_ms = ms(kRasterized, kEnd);
      timings_.total_ms = ms(kStart, kEnd);
    }
  }
  return core::ok_status();
}

core::Result<core::ImageRGB8> Renderer::render(std::span<const float> pose, const core::Camera& camera, const RenderOptions& options) {
  if (num_gaussians_ == 0) return make_error("vulkan renderer: nothing loaded (call load or load_scene first)");
  if (!room_.empty()) return make_error(core::ErrorCode::kInvalidArgument, "vulkan renderer: a room is loaded (render it with render_room)");
  if (auto s = core::validate_camera(camera); !s) return s.error();
  if (decoder_) {
    if (auto s = core::validate_pose(pose); !s) return s.error();
    decoder_->write_frame(pose);
  }
  return finish_frame(camera, options);
}

std::vector<const GpuDecoder*> Renderer::decoders() const {
  std::vector<const GpuDecoder*> out;
  for (const RoomSlot& s : room_) out.push_back(s.decoder.get());
  if (decoder_) out.push_back(decoder_.get());
  return out;
}

void Renderer::clear_room() {
  room_.clear();
  ctx_.destroy_buffer(room_cloud_);
}

core::Status Renderer::layout_room(std::span<const RoomAvatar> avatars) {
  vkDeviceWaitIdle(ctx_.device());
  decoder_.reset();
  ctx_.destroy_buffer(scene_);
  // A layout that fails leaves nothing loaded (not a room with some decoders missing).
  auto fail = [&](core::Error e) -> core::Status {
    clear_room();
    num_gaussians_ = 0;
    return e;
  };
  // Slices start at records the device's storage offset alignment allows.
  const VkDeviceSize align = std::max<VkDeviceSize>(ctx_.properties().limits.minStorageBufferOffsetAlignment, 1);
  const uint64_t record = sizeof(contract::DecodedGaussian);
  const uint64_t step = align <= record ? 1 : (align + record - 1) / record;
  std::vector<RoomSlot> next;
  uint64_t total = 0;
  for (const RoomAvatar& a : avatars) {
    total = (total + step - 1) / step * step;
    RoomSlot slot{a.key, a.model, a.model->content_id(), nullptr, static_cast<uint32_t>(total)};
    // An avatar that stays (same key, same model) keeps its decoder and its upload.
    for (RoomSlot& old : room_) {
      if (old.key == a.key && old.model == a.model && old.content_id == slot.content_id && old.decoder) slot.decoder = std::move(old.decoder);
    }
    if (!slot.decoder) {
      auto d = GpuDecoder::create(ctx_, *a.model, false);
      if (!d) return fail(d.error());
      slot.decoder = std::move(*d);
    }
    total += a.model->counts().num_gaussians;
    next.push_back(std::move(slot));
  }
  if (total > (1u << 24)) return fail(make_error(core::ErrorCode::kLimit, "vulkan renderer: a room of {} Gaussians is above the limit of 2^24", total));
  room_ = std::move(next);
  if (room_cloud_.size < total * record) {
    ctx_.destroy_buffer(room_cloud_);
    auto b = ctx_.create_buffer(total * record, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false, "room cloud");
    if (!b) return fail(b.error());
    room_cloud_ = *b;
  }
  // Zero records (opacity 0) in the gaps between slices: projection culls them.
  if (auto s = ctx_.submit_and_wait([&](VkCommandBuffer cb) { vkCmdFillBuffer(cb, room_cloud_.buffer, 0, VK_WHOLE_SIZE, 0); }); !s) {
    return fail(s.error());
  }
  for (const RoomSlot& s : room_) s.decoder->set_output(room_cloud_, VkDeviceSize{s.base} * record);
  num_gaussians_ = static_cast<uint32_t>(total);
  if (auto s = ensure_capacity(num_gaussians_, std::max(cap_pairs_, num_gaussians_ * 4), cap_tiles_, cap_pixels_); !s) return fail(s.error());
  update_descriptors();
  ++room_layouts_;
  return core::ok_status();
}

core::Result<core::ImageRGB8> Renderer::render_room(std::span<const RoomAvatar> avatars, const core::Camera& camera,
                                                    const RenderOptions& options) {
  if (avatars.empty()) return make_error(core::ErrorCode::kInvalidArgument, "vulkan renderer: a room needs at least one avatar");
  if (auto s = core::validate_camera(camera); !s) return s.error();
  for (const RoomAvatar& a : avatars) {
    if (!a.model) return make_error(core::ErrorCode::kInvalidArgument, "vulkan renderer: room avatar {} has no model", a.key);
    if (auto s = core::validate_pose(a.pose); !s) return make_error(core::ErrorCode::kInvalidArgument, "room avatar {}: {}", a.key, s.message());
  }
  bool same = avatars.size() == room_.size();
  for (size_t i = 0; same && i < avatars.size(); ++i) {
    same = avatars[i].key == room_[i].key && avatars[i].model == room_[i].model && avatars[i].model->content_id() == room_[i].content_id;
  }
  if (!same) {
    if (auto s = layout_room(avatars); !s) return s.error();
  }
  for (size_t i = 0; i < avatars.size(); ++i) room_[i].decoder->write_frame(avatars[i].pose);
  return finish_frame(camera, options);
}

core::Result<core::ImageRGB8> Renderer::finish_frame(const core::Camera& camera, const RenderOptions& options) {
  bool overflow = false;
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (auto s = draw(camera, options, overflow); !s) return s.error();
    if (!overflow) break;
  }
  if (overflow) return make_error("vulkan renderer: the pair buffers kept overflowing");
  core::ImageRGB8 out;
  if (!options.readback) return out;  // the image stays in image_buffer()
  out.width = camera.width;
  out.height = camera.height;
  const size_t pixels = static_cast<size_t>(camera.width) * static_cast<size_t>(camera.height);
  out.pixels.resize(3 * pixels);
  const auto* rgba = static_cast<const uint32_t*>(readback_.mapped);
  for (size_t i = 0; i < pixels; ++i) {
    out.pixels[3 * i] = static_cast<uint8_t>(rgba[i] & 0xffu);
    out.pixels[3 * i + 1] = static_cast<uint8_t>((rgba[i] >> 8) & 0xffu);
    out.pixels[3 * i + 2] = static_cast<uint8_t>((rgba[i] >> 16) & 0xffu);
  }
  return out;
}

core::Status Renderer::read_sorted_pairs(std::vector<uint32_t>& tiles, std::vector<uint32_t>& gaussians) {
  const uint32_t n = std::min(timings_.pairs, cap_pairs_);
  for (auto [buffer, out] : {std::pair{&keys_hi_, &tiles}, std::pair{&values_, &gaussians}}) {
    auto bytes = ctx_.download(*buffer, std::max<VkDeviceSize>(uint64_t{n} * 4, 4));
    if (!bytes) return bytes.error();
    out->resize(n);
    std::memcpy(out->data(), bytes->data(), uint64_t{n} * 4);
  }
  return core::ok_status();
}

Renderer::~Renderer() {
  const VkDevice dev = ctx_.device();
  vkDeviceWaitIdle(dev);
  decoder_.reset();
  clear_room();
  if (queries_) vkDestroyQueryPool(dev, queries_, nullptr);
  if (fence_) vkDestroyFence(dev, fence_, nullptr);
  if (cb_) vkFreeCommandBuffers(dev, ctx_.command_pool(), 1, &cb_);
  for (VkPipeline p : pipelines_) vkDestroyPipeline(dev, p, nullptr);
  if (quad_pipeline_) vkDestroyPipeline(dev, quad_pipeline_, nullptr);
  if (framebuffer_) vkDestroyFramebuffer(dev, framebuffer_, nullptr);
  ctx_.destroy_image(color_);
  if (render_pass_) vkDestroyRenderPass(dev, render_pass_, nullptr);
  ctx_.destroy_storage_bindings(bindings_);
  for (Buffer* b : {&scene_, &params_, &splats_, &offsets_, &counters_, &keys_lo_, &keys_hi_, &values_, &hist_, &sums_, &ranges_,
                    &image_, &readback_, &hdr_}) {
    ctx_.destroy_buffer(*b);
  }
}

}  // namespace splatcast::vk
