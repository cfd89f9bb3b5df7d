// The Vulkan renderer against the CPU reference rasterizer, both paths: the tile path (DESIGN §5
// parity: ≥ 50 dB; it is bit-identical) and the sorted-quad path (§5b: ≥ 45 dB), on lavapipe here,
// with the Khronos validation layer on: it must stay silent.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/test_support.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/ply.h"
#include "splatcast/core/random.h"
#include "splatcast/core/rasterizer.h"
#include "splatcast/vk/renderer.h"

namespace splatcast::vk {
namespace {

struct Gpu {
  std::unique_ptr<Context> context;
  std::unique_ptr<Renderer> renderer;
};

Gpu make_gpu() {
  Gpu g;
  ContextOptions o;
  o.validation = true;
  auto c = Context::create(o);
  if (!c) {
    ADD_FAILURE() << c.message();
    return g;
  }
  g.context = std::move(*c);
  auto r = Renderer::create(*g.context);
  if (!r) {
    ADD_FAILURE() << r.message();
    return g;
  }
  g.renderer = std::move(*r);
  return g;
}

// n isotropic Gaussians (variance s2) uniformly in the box x ∈ xr, y ∈ yr, z ∈ [1.5, 3], random colours.
core::GaussianCloud random_cloud(size_t n, std::array<double, 2> xr, std::array<double, 2> yr, float s2, float opacity) {
  core::GaussianCloud cloud;
  core::Rng rng(5);
  cloud.resize(n);
  for (size_t k = 0; k < n; ++k) {
    cloud.mean[3 * k] = static_cast<float>(rng.uniform(xr[0], xr[1]));
    cloud.mean[3 * k + 1] = static_cast<float>(rng.uniform(yr[0], yr[1]));
    cloud.mean[3 * k + 2] = static_cast<float>(rng.uniform(1.5, 3.0));
    const float cov[6] = {s2, 0, 0, s2, 0, s2};
    std::copy_n(cov, 6, &cloud.cov[6 * k]);
    for (size_t c = 0; c < 3; ++c) cloud.color[3 * k + c] = static_cast<float>(rng.uniform());
    cloud.opacity[k] = opacity;
  }
  return cloud;
}

core::Camera square_camera(int size, double focal) {
  core::Camera cam;
  cam.width = cam.height = size;
  cam.fx = cam.fy = focal;
  cam.cx = cam.cy = size / 2.0;
  return cam;
}

core::ImageRGB8 cpu_image(const core::GaussianCloud& cloud, const core::Camera& cam, const RenderOptions& o = {}) {
  core::Rasterizer r;
  core::RasterOptions ro;
  ro.background = o.background;
  core::ImageF im;
  r.render(cloud, cam, ro, im);
  return core::to_rgb8(im);
}

// The default demo avatar (200K Gaussians, 256 components, 10K nodes, 20K kept), built once.
const core::Model& demo_model() {
  static const core::Model m = [] {
    auto d = core::make_demo_avatar({});
    auto b = core::serialize_model(*d);
    return *core::ModelReader::parse(*b);
  }();
  return m;
}

#if defined(__SANITIZE_ADDRESS__)
constexpr int kAvatarPoses = 2;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr int kAvatarPoses = 2;
#else
constexpr int kAvatarPoses = 4;
#endif
#else
constexpr int kAvatarPoses = 4;
#endif

TEST(VkRenderer, AvatarMatchesTheCpuReference) {
  Gpu gpu = make_gpu();
  ASSERT_TRUE(gpu.renderer);
  const core::Model& model = demo_model();
  ASSERT_TRUE(gpu.renderer->load(model).ok());
  core::Decoder decoder(model);
  core::GaussianCloud cloud;
  auto walk = core::procedural_motion("walk", 2.0, 30.0);
  core::Rng rng(99);
  const core::Camera cameras[3] = {core::Camera::orbit({0, 0.9, 0}, 0, 5, 3.2, 160, 200, 40),
                                   core::Camera::orbit({0.1, 1.2, 0}, 70, 20, 1.6, 192, 128, 50),
                                   core::Camera::orbit({0, 0.6, 0}, -140, -10, 2.4, 100, 100, 60)};
  double worst_tiles = std::numeric_limits<double>::infinity(), worst_quads = worst_tiles;
  RenderOptions tiles, quads;
  tiles.raster = RasterPath::kTiles;
  quads.raster = RasterPath::kQuads;
  // Four poses a quarter of the walk apart, each pushed off it at random, on three cameras: the 200K
  // avatar costs lavapipe about two seconds an image. The sanitizer build, which checks the host
  // code's memory and not lavapipe's arithmetic, takes the first two.
  for (int i = 0; i < kAvatarPoses; ++i) {
    core::PoseParams pose = walk->frames[static_cast<size_t>(i * 15)];
    for (int j = core::kBodyPose; j < core::kExpression; ++j) pose[static_cast<size_t>(j)] += static_cast<float>(0.1 * rng.normal());
    pose[core::kExpression] = static_cast<float>(rng.uniform(-1, 1));
    decoder.decode(pose, cloud);
    for (const core::Camera& cam : cameras) {
      const core::ImageRGB8 reference = cpu_image(cloud, cam);
      auto image = gpu.renderer->render(pose, cam, tiles);
      ASSERT_TRUE(image.ok()) << image.message();
      const double p = core::psnr(*image, reference);
      worst_tiles = std::min(worst_tiles, p);
      EXPECT_GE(p, 50.0) << "tiles, pose " << i << " camera " << cam.width << "x" << cam.height;
      EXPECT_GT(gpu.renderer->timings().pairs, 1000u);
      auto quad_image = gpu.renderer->render(pose, cam, quads);
      ASSERT_TRUE(quad_image.ok()) << quad_image.message();
      const double q = core::psnr(*quad_image, reference);
      worst_quads = std::min(worst_quads, q);
      EXPECT_GE(q, 45.0) << "quads, pose " << i << " camera " << cam.width << "x" << cam.height;
      EXPECT_EQ(gpu.renderer->timings().raster, RasterPath::kQuads);
    }
  }
  EXPECT_EQ(gpu.context->validation_messages(), 0u) << gpu.context->last_validation_message();
  fmt::print("avatar: worst PSNR over {} images: tiles {:.1f} dB, quads {:.1f} dB\n", 3 * kAvatarPoses, worst_tiles, worst_quads);
}

// A room on the GPU: three avatars (two share a model) decoded into one cloud and sorted together,
// against the CPU decoding each and rasterizing the concatenation; poses change without a new
// layout, an avatar that joins or leaves lays the cloud out again.
TEST(VkRenderer, RoomOfAvatarsMatchesTheCpuReference) {
  Gpu gpu = make_gpu();
  ASSERT_TRUE(gpu.renderer);
  const core::Model& a = test::small_demo_model();
  static const core::Model b = [] {
    core::DemoAvatarOptions o;
    o.num_gaussians = 6000;
    o.num_components = 32;
    o.num_nodes = 400;
    o.kept_per_attribute = 900;
    o.seed = 11;
    return *core::ModelReader::parse(*core::serialize_model(*core::make_demo_avatar(o)));
  }();
  auto walk = core::procedural_motion("walk", 2.0, 30.0);
  const core::Camera cam = core::Camera::orbit({0, 0.9, 0}, 20, 5, 5.5, 192, 144, 40);
  RenderOptions tiles, quads;
  tiles.raster = RasterPath::kTiles;
  quads.raster = RasterPath::kQuads;
  auto check = [&](const std::vector<std::pair<const core::Model*, core::PoseParams>>& members, const char* what) {
    std::vector<RoomAvatar> room;
    core::GaussianCloud scene, cloud;
    for (size_t i = 0; i < members.size(); ++i) {
      room.push_back({static_cast<uint32_t>(10 + i), members[i].first, members[i].second});
      core::Decoder(*members[i].first).decode(members[i].second, cloud);
      scene.append(cloud);
    }
    const core::ImageRGB8 reference = cpu_image(scene, cam);
    auto t = gpu.renderer->render_room(room, cam, tiles);
    ASSERT_TRUE(t.ok()) << t.message();
    EXPECT_GE(core::psnr(*t, reference), 50.0) << what << ", tiles";
    auto q = gpu.renderer->render_room(room, cam, quads);
    ASSERT_TRUE(q.ok()) << q.message();
    EXPECT_GE(core::psnr(*q, reference), 45.0) << what << ", quads";
  };
  auto placed = [&](size_t frame, float x) {
    core::PoseParams p = walk->frames[frame];
    p[0] = x;
    return p;
  };
  check({{&a, placed(0, -1.0f)}, {&b, placed(10, 0.0f)}, {&a, placed(20, 1.0f)}}, "three avatars");
  EXPECT_EQ(gpu.renderer->room_size(), 3u);
  EXPECT_EQ(gpu.renderer->room_layouts(), 1u);
  check({{&a, placed(5, -1.2f)}, {&b, placed(15, 0.1f)}, {&a, placed(25, 0.9f)}}, "new poses");
  EXPECT_EQ(gpu.renderer->room_layouts(), 1u) << "a change of poses must not lay the cloud out again";
  check({{&a, placed(5, -1.2f)}, {&b, placed(15, 0.1f)}}, "one left");
  EXPECT_EQ(gpu.renderer->room_layouts(), 2u);
  EXPECT_EQ(gpu.renderer->room_size(), 2u);
  // A single-avatar render refuses while a room is loaded; loading a model ends the room.
  EXPECT_FALSE(gpu.renderer->render(placed(0, 0), cam).ok());
  ASSERT_TRUE(gpu.renderer->load(a).ok());
  EXPECT_EQ(gpu.renderer->room_size(), 0u);
  EXPECT_TRUE(gpu.renderer->render(placed(0, 0), cam).ok());
  EXPECT_FALSE(gpu.renderer->render_room({}, cam).ok());
  EXPECT_EQ(gpu.context->validation_messages(), 0u) << gpu.context->last_validation_message();
}

TEST(VkRenderer, DonutPlyMatchesTheCpuReference) {
  auto scene = core::read_inria_ply(test::shared_data("donut_inria.ply"));
  ASSERT_TRUE(scene.ok()) << scene.message();
  const core::GaussianCloud cloud = core::scene_to_cloud(*scene);
  Gpu gpu = make_gpu();
  ASSERT_TRUE(gpu.renderer);
  ASSERT_TRUE(gpu.renderer->load_scene(cloud).ok());
  RenderOptions black;
  black.background = {0, 0, 0};
  for (const core::Camera& cam : {core::Camera::look_at({0.0, 0.3, 0.4}, {0.0, 0.0, 0.05}, 200, 150, 45),
                                  core::Camera::look_at({0.3, -0.2, -0.3}, {0.0, 0.0, 0.05}, 128, 128, 60)}) {
    const core::ImageRGB8 reference = cpu_image(cloud, cam, black);
    for (const RasterPath path : {RasterPath::kTiles, RasterPath::kQuads}) {
      black.raster = path;
      auto image = gpu.renderer->render({}, cam, black);
      ASSERT_TRUE(image.ok()) << image.message();
      const double p = core::psnr(*image, reference);
      EXPECT_GE(p, path == RasterPath::kTiles ? 50.0 : 45.0) << raster_path_name(path);
      fmt::print("donut {}x{} {}: {:.1f} dB, {} keys\n", cam.width, cam.height, raster_path_name(path), p,
                 gpu.renderer->timings().pairs);
    }
  }
  EXPECT_EQ(gpu.context->validation_messages(), 0u) << gpu.context->last_validation_message();
}

TEST(VkRenderer, GrowsItsBuffersWhenAFrameOverflows) {
  Gpu gpu = make_gpu();
  ASSERT_TRUE(gpu.renderer);
  // 2000 large splats covering a 512² image: far more pairs than the initial 4·N capacity.
  const core::GaussianCloud cloud = random_cloud(2000, {-0.5, 0.5}, {-0.5, 0.5}, 0.02f, 0.3f);
  ASSERT_TRUE(gpu.renderer->load_scene(cloud).ok());
  const core::Camera cam = square_camera(512, 500);
  RenderOptions tiles;
  tiles.raster = RasterPath::kTiles;
  auto image = gpu.renderer->render({}, cam, tiles);
  ASSERT_TRUE(image.ok()) << image.message();
  EXPECT_GT(gpu.renderer->timings().pairs, 8000u);
  EXPECT_GE(core::psnr(*image, cpu_image(cloud, cam)), 50.0);
  EXPECT_EQ(gpu.context->validation_messages(), 0u) << gpu.context->last_validation_message();
}

// More than 65,536 splats in one tile, with pixels that never reach the transmittance floor:
// llvmpipe stops any loop after 65,535 iterations per invocation, which once cut these lists short.
TEST(VkRenderer, LongTileListsBlendCompletely) {
  Gpu gpu = make_gpu();
  ASSERT_TRUE(gpu.renderer);
  const int n = 70000;
  const core::GaussianCloud cloud = random_cloud(n, {-0.1, -0.05}, {-0.02, 0.02}, 1e-5f, 0.02f);
  ASSERT_TRUE(gpu.renderer->load_scene(cloud).ok());
  const core::Camera cam = square_camera(16, 100);
  RenderOptions tiles;
  tiles.raster = RasterPath::kTiles;
  auto image = gpu.renderer->render({}, cam, tiles);
  ASSERT_TRUE(image.ok()) << image.message();
  EXPECT_EQ(gpu.renderer->timings().pairs, static_cast<uint32_t>(n));
  EXPECT_TRUE(std::isinf(core::psnr(*image, cpu_image(cloud, cam))));
}

// The quads: one key per visible splat, every key width, overlapping layers, a background that
// shows through; a camera that sees nothing draws the background only.
TEST(VkRenderer, QuadsFollowTheReferenceWithEveryKeyWidth) {
  Gpu gpu = make_gpu();
  ASSERT_TRUE(gpu.renderer);
  const core::GaussianCloud cloud = random_cloud(3000, {-0.6, 0.6}, {-0.6, 0.6}, 0.002f, 0.6f);
  ASSERT_TRUE(gpu.renderer->load_scene(cloud).ok());
  const core::Camera cam = square_camera(200, 180);
  RenderOptions o;
  o.background = {0.2f, 0.4f, 0.9f};
  const core::ImageRGB8 reference = cpu_image(cloud, cam, o);
  for (const uint32_t bits : {16u, 24u, 32u}) {
    o.quad_key_bits = bits;
    auto image = gpu.renderer->render({}, cam, o);
    ASSERT_TRUE(image.ok()) << image.message();
    EXPECT_GE(core::psnr(*image, reference), 45.0) << bits << "-bit keys";
    EXPECT_GT(gpu.renderer->timings().pairs, 2000u);   // visible splats, not pairs
    EXPECT_LE(gpu.renderer->timings().pairs, 3000u);
  }
  o.quad_key_bits = 12;
  EXPECT_FALSE(gpu.renderer->render({}, cam, o).ok());
  o.quad_key_bits = 16;
  core::Camera away = cam;
  away.translation = {0, 0, -10};  // everything behind the camera
  auto empty = gpu.renderer->render({}, away, o);
  ASSERT_TRUE(empty.ok()) << empty.message();
  EXPECT_EQ(gpu.renderer->timings().pairs, 0u);
  EXPECT_TRUE(std::isinf(core::psnr(*empty, cpu_image(cloud, away, o))));
  EXPECT_EQ(gpu.context->validation_messages(), 0u) << gpu.context->last_validation_message();
}

TEST(VkRenderer, RefusesBadInput) {
  Gpu gpu = make_gpu();
  ASSERT_TRUE(gpu.renderer);
  core::Camera cam;
  EXPECT_FALSE(gpu.renderer->render({}, cam).ok());  // nothing loaded
  EXPECT_FALSE(gpu.renderer->load_scene(core::GaussianCloud{}).ok());
  ASSERT_TRUE(gpu.renderer->load(test::small_demo_model()).ok());
  std::vector<float> short_pose(10, 0.0f);
  EXPECT_FALSE(gpu.renderer->render(short_pose, cam).ok());
}

}  // namespace
}  // namespace splatcast::vk
