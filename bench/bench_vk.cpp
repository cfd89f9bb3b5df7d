// Vulkan renderer benchmark: per-pass GPU time (timestamp queries) and wall time per frame for the
// demo avatar at 512², 1080p and 2048², the sorted-quad path against the tile path and the CPU
// reference (decode + rasterize), all measured in the same run, with each path's PSNR against the
// reference and the radix sort's keys per second.
#include "bench_common.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/rasterizer.h"
#include "splatcast/vk/renderer.h"

using namespace splatcast;
using namespace splatcast::core;

int main(int argc, char** argv) {
  const int frames = bench::has_flag(argc, argv, "--quick") ? 1 : 3;
  const Model model = bench::load_or_build(argc, argv);
  auto ctx = vk::Context::create({});
  if (!ctx) {
    fmt::print(stderr, "error: {}\n", ctx.message());
    return 1;
  }
  auto renderer = vk::Renderer::create(**ctx);
  if (!renderer || !(*renderer)->load(model)) {
    fmt::print(stderr, "error: cannot create the renderer\n");
    return 1;
  }
  const PoseParams pose = procedural_motion("walk", 1.0, 30.0)->frames[10];
  Decoder decoder(model);
  Rasterizer raster;
  GaussianCloud cloud;
  struct Size {
    const char* name;
    int w, h;
  };
  const Size sizes[] = {{"512x512", 512, 512}, {"1920x1080", 1920, 1080}, {"2048x2048", 2048, 2048}};
  fmt::print("\nVulkan renderer on {}, {} Gaussians (demo avatar, walk frame 10); median of {} frames after a warm-up\n\n",
             (*ctx)->device_name(), model.counts().num_gaussians, frames);
  fmt::print("| size      | backend | frame ms | decode | project | scan | emit | sort | raster | readback | keys    | sort Mkeys/s | PSNR  | speed-up |\n");
  fmt::print("|-----------|---------|---------:|-------:|--------:|-----:|-----:|-----:|-------:|---------:|--------:|-------------:|------:|---------:|\n");
  std::vector<std::string> sort_steps;
  for (const Size& s : sizes) {
    const Camera cam = Camera::orbit({0, 0.9, 0}, 20, 5, 3.2, s.w, s.h, 40);
    // CPU reference: decode and rasterize on all threads.
    std::vector<double> cpu_ms;
    ImageF im;
    RasterTimings rt;
    DecodeTimings dt;
    for (int f = 0; f <= frames; ++f) {
      const double t0 = bench::now_ms();
      decoder.decode(pose, cloud, &dt);
      raster.render(cloud, cam, {}, im, &rt);
      if (f > 0) cpu_ms.push_back(bench::now_ms() - t0);
    }
    fmt::print("| {:<9} | cpu     | {:>8.1f} | {:>6.1f} | {:>7.1f} |    - |    - | {:>4.1f} | {:>6.1f} |        - | {:>7} |            - |   ref |          |\n", s.name,
               bench::median(cpu_ms), dt.total_ms, rt.project_ms, rt.sort_ms + rt.bin_ms, rt.raster_ms, rt.tile_pairs);
    const ImageRGB8 reference = to_rgb8(im);
    double tile_frame = 0;
    for (const vk::RasterPath path : {vk::RasterPath::kTiles, vk::RasterPath::kQuads}) {
      vk::RenderOptions options;
      options.raster = path;
      std::vector<double> wall;
      vk::GpuTimings t;
      double psnr_db = 0;
      for (int f = 0; f <= frames; ++f) {
        const double t0 = bench::now_ms();
        auto image = (*renderer)->render(pose, cam, options);
        if (!image) {
          fmt::print(stderr, "error: {}\n", image.message());
          return 1;
        }
        if (f > 0) wall.push_back(bench::now_ms() - t0);
        t = (*renderer)->timings();
        psnr_db = psnr(*image, reference);
      }
      const bool quads = path == vk::RasterPath::kQuads;
      if (!quads) {
        tile_frame = bench::median(wall);
        sort_steps.push_back(fmt::format("{}: histogram {:.1f} ms, scans {:.1f} ms, scatter {:.1f} ms", s.name, t.sort_hist_ms,
                                         t.sort_scan_ms, t.sort_scatter_ms));
      }
      fmt::print("| {:<9} | {:<7} | {:>8.1f} | {:>6.1f} | {:>7.1f} | {:>4.1f} | {:>4.1f} | {:>4.0f} | {:>6.1f} | {:>8.1f} | {:>7} | {:>12.1f} | {:>5.1f} | {:>8} |\n",
                 s.name, quads ? "quads" : "tiles", bench::median(wall), t.decode_ms, t.project_ms, t.scan_ms, t.emit_ms, t.sort_ms,
                 t.raster_ms, t.readback_ms, t.pairs, t.sort_ms > 0 ? t.pairs / t.sort_ms / 1e3 : 0.0, psnr_db,
                 quads ? fmt::format("{:.2f}", tile_frame / bench::median(wall)) : std::string("baseline"));
    }
  }
  fmt::print("\nkeys: (tile, Gaussian) pairs on the tile path, visible splats on the quad path (16-bit depth keys, 2 radix passes)\n");
  fmt::print("\nGPU sort steps of the tile path (6 passes of 8 bits):\n");
  for (const auto& line : sort_steps) fmt::print("  {}\n", line);
  fmt::print("\n(cpu sort column: depth sort + tile binning. GPU times come from timestamp queries; on lavapipe the\n"
             "\"GPU\" is this CPU, so these rows measure the pipeline's work, not a GPU's speed.)\n");
  return 0;
}
