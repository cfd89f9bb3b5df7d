// Rasterizer benchmark: the decoded demo avatar at 512², 1080p and 2048², per stage, one thread
// (the baseline) and all threads.
#include "bench_common.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/rasterizer.h"

using namespace splatcast;
using namespace splatcast::core;

int main(int argc, char** argv) {
  const int frames = bench::has_flag(argc, argv, "--quick") ? 2 : 7;
  const Model model = bench::load_or_build(argc, argv);
  GaussianCloud cloud;
  Decoder(model).decode(procedural_motion("walk", 1.0, 30.0)->frames[10], cloud);
  struct Size {
    const char* name;
    int w, h;
  };
  const Size sizes[] = {{"512x512", 512, 512}, {"1920x1080", 1920, 1080}, {"2048x2048", 2048, 2048}};
  ThreadPool& all = ThreadPool::shared();
  fmt::print("\nRasterizer, {} Gaussians (demo avatar, walk frame 10, full body in view); median of {} frames\n\n",
             cloud.size(), frames);
  fmt::print("| size      | threads | total ms | project | sort | bin | raster | visible | tile pairs | speed-up |\n");
  fmt::print("|-----------|--------:|---------:|--------:|-----:|----:|-------:|--------:|-----------:|---------:|\n");
  for (const Size& s : sizes) {
    // The avatar fills the frame height the same way at every size.
    const double fov = 40.0;
    const Camera cam = Camera::orbit({0, 0.9, 0}, 20, 5, 3.2, s.w, s.h, fov);
    double base = 0;
    for (ThreadPool* pool : {static_cast<ThreadPool*>(nullptr), &all}) {
      Rasterizer r(pool);
      ImageF im;
      r.render(cloud, cam, {}, im);  // warm-up
      std::vector<RasterTimings> ts;
      for (int f = 0; f < frames; ++f) {
        RasterTimings t;
        r.render(cloud, cam, {}, im, &t);
        ts.push_back(t);
      }
      std::sort(ts.begin(), ts.end(), [](const auto& a, const auto& b) { return a.total_ms < b.total_ms; });
      const RasterTimings& t = ts[ts.size() / 2];
      if (!pool) base = t.total_ms;
      fmt::print("| {:<9} | {:>7} | {:>8.1f} | {:>7.1f} | {:>4.1f} | {:>3.1f} | {:>6.1f} | {:>7} | {:>10} | {:>8} |\n", s.name,
                 pool ? all.num_threads() : 1u, t.total_ms, t.project_ms, t.sort_ms, t.bin_ms, t.raster_ms, t.visible,
                 t.tile_pairs, pool ? fmt::format("{:.2f}", base / t.total_ms) : std::string("baseline"));
    }
  }
  return 0;
}
