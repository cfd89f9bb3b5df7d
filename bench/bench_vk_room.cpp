// A room of avatars on Vulkan, the native client's way before and after it rendered rooms like the
// page: "scene" decodes every avatar on the CPU, concatenates them and uploads the cloud each frame
// (Renderer::load_scene, which waits for the device and recreates its buffers); "room" decodes
// every avatar on the GPU into its slice of one cloud (Renderer::render_room). The CPU reference
// (decode + rasterize) is the baseline, measured in the same run, with each path's PSNR against it.
#include "bench_common.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/rasterizer.h"
#include "splatcast/vk/renderer.h"

using namespace splatcast;
using namespace splatcast::core;

int main(int argc, char** argv) {
  const int frames = bench::has_flag(argc, argv, "--quick") ? 2 : 5;
  DemoAvatarOptions o;
  o.num_gaussians = 50000;
  o.num_components = 128;
  o.num_nodes = 2500;
  o.kept_per_attribute = 5000;
  auto data = make_demo_avatar(o);
  auto bytes = serialize_model(*data);
  const Model model = *ModelReader::parse(*bytes);
  auto ctx = vk::Context::create({});
  if (!ctx) {
    fmt::print(stderr, "error: {}\n", ctx.message());
    return 1;
  }
  // One renderer per path, so that neither undoes the other's state between frames.
  auto renderer = vk::Renderer::create(**ctx);
  auto room_renderer = vk::Renderer::create(**ctx);
  if (!renderer || !room_renderer) {
    fmt::print(stderr, "error: {}\n", renderer ? room_renderer.message() : renderer.message());
    return 1;
  }
  auto walk = procedural_motion("walk", 2.0, 30.0);
  const Camera cam = Camera::orbit({0, 0.9, 0}, 20, 5, 7.0, 960, 540, 40);
  ThreadPool& pool = ThreadPool::shared();
  Rasterizer raster(&pool);
  fmt::print("\nA room on Vulkan ({}), avatars of {} Gaussians side by side at 960x540, tile path (exact);\n"
             "median wall ms per frame over {} frames after a warm-up, each avatar in its own pose every frame\n\n",
             (*ctx)->device_name(), model.counts().num_gaussians, frames);
  fmt::print("| avatars | cpu reference | scene: frame | CPU decode | load_scene | room: frame | GPU decode | room vs scene | PSNR scene | PSNR room |\n");
  fmt::print("|--------:|--------------:|-------------:|-----------:|-----------:|------------:|-----------:|--------------:|-----------:|----------:|\n");
  vk::RenderOptions tiles;
  tiles.raster = vk::RasterPath::kTiles;
  for (int n : {1, 2, 4}) {
    std::vector<std::unique_ptr<Decoder>> decoders;
    for (int i = 0; i < n; ++i) decoders.push_back(std::make_unique<Decoder>(model, &pool));
    auto poses_at = [&](int f) {
      std::vector<PoseParams> poses;
      for (int i = 0; i < n; ++i) {
        PoseParams p = walk->frames[static_cast<size_t>((f * 3 + i * 7) % static_cast<int>(walk->frames.size()))];
        p[0] = static_cast<float>(1.2 * (i - (n - 1) / 2.0));
        poses.push_back(p);
      }
      return poses;
    };
    std::vector<double> cpu_ms, scene_ms, room_ms, decode_ms, upload_ms, gpu_decode_ms;
    double psnr_scene = 0, psnr_room = 0;
    for (int f = 0; f <= frames; ++f) {
      const auto poses = poses_at(f);
      // The CPU reference.
      double t0 = bench::now_ms();
      GaussianCloud all, cloud;
      for (int i = 0; i < n; ++i) {
        decoders[static_cast<size_t>(i)]->decode(poses[static_cast<size_t>(i)], cloud);
        all.append(cloud);
      }
      ImageF im;
      raster.render(all, cam, {}, im);
      if (f > 0) cpu_ms.push_back(bench::now_ms() - t0);
      const ImageRGB8 reference = to_rgb8(im);
      // Before: the decoded scene uploaded every frame.
      t0 = bench::now_ms();
      GaussianCloud scene;
      for (int i = 0; i < n; ++i) {
        decoders[static_cast<size_t>(i)]->decode(poses[static_cast<size_t>(i)], cloud);
        scene.append(cloud);
      }
      const double t1 = bench::now_ms();
      if (auto s = (*renderer)->load_scene(scene); !s) {
        fmt::print(stderr, "error: {}\n", s.message());
        return 1;
      }
      const double t2 = bench::now_ms();
      auto a = (*renderer)->render({}, cam, tiles);
      if (!a) {
        fmt::print(stderr, "error: {}\n", a.message());
        return 1;
      }
      if (f > 0) {
        scene_ms.push_back(bench::now_ms() - t0);
        decode_ms.push_back(t1 - t0);
        upload_ms.push_back(t2 - t1);
      }
      psnr_scene = psnr(*a, reference);
      // After: the room (laid out on its first frame, the warm-up).
      std::vector<vk::RoomAvatar> room;
      for (int i = 0; i < n; ++i) room.push_back({static_cast<uint32_t>(i), &model, poses[static_cast<size_t>(i)]});
      t0 = bench::now_ms();
      auto b = (*room_renderer)->render_room(room, cam, tiles);
      if (!b) {
        fmt::print(stderr, "error: {}\n", b.message());
        return 1;
      }
      if (f > 0) {
        room_ms.push_back(bench::now_ms() - t0);
        const auto& t = (*room_renderer)->timings();
        gpu_decode_ms.push_back(t.valid ? t.decode_ms : 0);
      }
      psnr_room = psnr(*b, reference);
    }
    const double s = bench::median(scene_ms), r = bench::median(room_ms);
    fmt::print("| {:>7} | {:>13.1f} | {:>12.1f} | {:>10.1f} | {:>10.1f} | {:>11.1f} | {:>10.1f} | {:>12.2f}x | {:>10.1f} | {:>9.1f} |\n", n,
               bench::median(cpu_ms), s, bench::median(decode_ms), bench::median(upload_ms), r, bench::median(gpu_decode_ms), s / r,
               psnr_scene, psnr_room);
  }
  fmt::print("\n(the room is laid out once, in the warm-up frame; a scene frame is the CPU decode (all threads), the\n"
             "upload (load_scene: device idle, buffers recreated) and the render. GPU decode: timestamp queries. On\n"
             "lavapipe the \"GPU\" is these same CPU cores, where the decode passes are slower than the CPU decoder; on a\n"
             "GPU they run on the device and the per-frame CPU decode and upload are gone. Both renderers share one device.)\n");
  return 0;
}
