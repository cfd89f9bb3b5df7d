// The Vulkan decode passes against the CPU reference decoder (on Mesa lavapipe here), with the
// Khronos validation layer on: it must stay silent.
#include <gtest/gtest.h>

#include <cmath>

#include "core/test_support.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/model_pack.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/random.h"
#include "splatcast/vk/gpu_decoder.h"

namespace splatcast::vk {
namespace {

std::unique_ptr<Context> make_context() {
  ContextOptions o;
  o.validation = true;
  auto c = Context::create(o);
  if (!c) {
    ADD_FAILURE() << c.message();
    return nullptr;
  }
  return std::move(*c);
}

// Walk frames with random extra joint rotations and expressions.
std::vector<core::PoseParams> random_poses(int count) {
  auto walk = core::procedural_motion("walk", 2.0, 30.0);
  core::Rng rng(1234);
  std::vector<core::PoseParams> poses;
  for (int i = 0; i < count; ++i) {
    core::PoseParams p = walk->frames[static_cast<size_t>(i * 7) % walk->frames.size()];
    for (int j = core::kBodyPose; j < core::kExpression; ++j) p[static_cast<size_t>(j)] += static_cast<float>(0.15 * rng.normal());
    for (int e = 0; e < core::kNumExpression; ++e) p[static_cast<size_t>(core::kExpression + e)] = static_cast<float>(rng.uniform(-1.5, 1.5));
    p[0] = static_cast<float>(rng.uniform(-1, 1));
    p[2] = static_cast<float>(rng.uniform(-1, 1));
    poses.push_back(p);
  }
  return poses;
}

TEST(VkContext, MissingDeviceIsAClearError) {
  ContextOptions o;
  o.device_name = "no-such-device-anywhere";
  auto c = Context::create(o);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.message().find("no Vulkan"), std::string::npos) << c.message();
  // "No device" is the kind a caller may answer with the CPU reference; the others are errors.
  EXPECT_EQ(c.code(), core::ErrorCode::kUnavailable);
}

TEST(VkContext, ResultsMapToErrorKinds) {
  EXPECT_EQ(error_code(VK_ERROR_OUT_OF_DEVICE_MEMORY), core::ErrorCode::kOutOfMemory);
  EXPECT_EQ(error_code(VK_ERROR_OUT_OF_HOST_MEMORY, core::ErrorCode::kPipeline), core::ErrorCode::kOutOfMemory);
  EXPECT_EQ(error_code(VK_ERROR_DEVICE_LOST), core::ErrorCode::kDeviceLost);
  EXPECT_EQ(error_code(VK_ERROR_INCOMPATIBLE_DRIVER), core::ErrorCode::kUnavailable);
  EXPECT_EQ(error_code(VK_ERROR_INVALID_SHADER_NV, core::ErrorCode::kPipeline), core::ErrorCode::kPipeline);
}

// One pose of `model` on the GPU against the CPU reference: means and colours.
void expect_decode_matches_the_cpu(Context& ctx, const core::Model& model, const core::PoseParams& pose) {
  auto gpu = GpuDecoder::create(ctx, model);
  ASSERT_TRUE(gpu.ok()) << gpu.message();
  core::Decoder cpu(model);
  core::GaussianCloud a, b;
  cpu.decode(pose, a);
  ASSERT_TRUE((*gpu)->decode_to_cloud(pose, b).ok());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.mean.size(); ++i) ASSERT_NEAR(a.mean[i], b.mean[i], 2e-5);
  for (size_t i = 0; i < a.color.size(); ++i) ASSERT_NEAR(a.color[i], b.color[i], 2e-5);
  EXPECT_EQ(ctx.validation_messages(), 0u) << ctx.last_validation_message();
}

TEST(VkDecoder, MatchesTheCpuReference) {
  auto ctx = make_context();
  ASSERT_TRUE(ctx);
  const core::Model& model = test::small_demo_model();
  auto gpu = GpuDecoder::create(*ctx, model);
  ASSERT_TRUE(gpu.ok()) << gpu.message();
  core::Decoder cpu(model);
  core::GaussianCloud a, b;
  double worst_mean = 0, worst_cov = 0, worst_color = 0;
  for (const core::PoseParams& pose : random_poses(10)) {
    ASSERT_TRUE(core::validate_pose(pose).ok());
    cpu.decode(pose, a);
    ASSERT_TRUE((*gpu)->decode_to_cloud(pose, b).ok());
    ASSERT_EQ(a.size(), b.size());
    for (size_t k = 0; k < a.size(); ++k) {
      for (size_t c = 0; c < 3; ++c) worst_mean = std::max(worst_mean, double{std::fabs(a.mean[3 * k + c] - b.mean[3 * k + c])});
      for (size_t c = 0; c < 3; ++c) worst_color = std::max(worst_color, double{std::fabs(a.color[3 * k + c] - b.color[3 * k + c])});
      const double scale = std::max(1e-8, double{a.cov[6 * k]} + a.cov[6 * k + 3] + a.cov[6 * k + 5]);
      for (size_t c = 0; c < 6; ++c) worst_cov = std::max(worst_cov, std::fabs(a.cov[6 * k + c] - b.cov[6 * k + c]) / scale);
      ASSERT_EQ(a.opacity[k], b.opacity[k]);
    }
  }
  // Tolerances: f32 on both sides, different summation and exp/sqrt implementations.
  EXPECT_LT(worst_mean, 2e-5) << "metres";
  EXPECT_LT(worst_cov, 1e-4) << "relative to the trace";
  EXPECT_LT(worst_color, 2e-5);
  RecordProperty("worst_mean_m", std::to_string(worst_mean));
  RecordProperty("worst_cov_rel", std::to_string(worst_cov));
  EXPECT_EQ(ctx->validation_messages(), 0u) << ctx->last_validation_message();
  fmt::print("device {}: worst |Δmean| {:.2e} m, worst |Δcov|/trace {:.2e}, worst |Δcolor| {:.2e}\n", ctx->device_name(),
             worst_mean, worst_cov, worst_color);
}

TEST(VkDecoder, DenseTwinDecodesToo) {
  auto ctx = make_context();
  ASSERT_TRUE(ctx);
  const core::ModelData dense_data = core::densified(core::to_model_data(test::small_demo_model()));
  auto bytes = core::serialize_model(dense_data);
  ASSERT_TRUE(bytes.ok());
  auto dense = core::ModelReader::parse(*bytes);
  ASSERT_TRUE(dense.ok());
  expect_decode_matches_the_cpu(*ctx, *dense, random_poses(1)[0]);
}

TEST(VkDecoder, APackedModelDecodesAsItsExpansion) {
  // The GPU takes a packed model's §6 layout (docs/model-packing.md), never the packed bytes.
  auto ctx = make_context();
  ASSERT_TRUE(ctx);
  auto bytes = core::pack_model(core::to_model_data(test::small_demo_model()));
  ASSERT_TRUE(bytes.ok()) << bytes.message();
  auto packed = core::ModelReader::parse(*bytes);
  ASSERT_TRUE(packed.ok()) << packed.message();
  ASSERT_TRUE(packed->packed());
  expect_decode_matches_the_cpu(*ctx, *packed, random_poses(2)[1]);
  // And a progressive preview (the first level; the rest invisible placeholders) decodes as its CPU twin.
  auto layout = core::packed_layout(*bytes);
  ASSERT_TRUE(layout.ok()) << layout.message();
  auto preview = core::ModelReader::preview(std::span<const std::byte>(*bytes).first(layout->parts[1].end));
  ASSERT_TRUE(preview.ok()) << preview.message();
  EXPECT_EQ(preview->levels_present, 1u);
  expect_decode_matches_the_cpu(*ctx, preview->model, random_poses(2)[1]);
}

}  // namespace
}  // namespace splatcast::vk
