// The packed model encoding (docs/model-packing.md) against the §6 f16 file it came from, in one
// run: sizes (raw quantised and deflated), PSNR of the CPU reference's renders of both at the
// same 10 poses × 3 cameras (the f16 model's images are the reference), load time (read and
// check; a packed file is also inflated and expanded) and decode time (the same §6 layout, so the
// same work on every decoder: this checks it).
//
//   bench_model_pack [--model FILE]... [--size W]   (default: the 200K demo built here and
//                                                    assets/demo-avatar.sca, at 384 px)
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "bench_common.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/image.h"
#include "splatcast/core/model_pack.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/rasterizer.h"

using namespace splatcast;
using namespace splatcast::core;

namespace {

struct Loaded {
  Model model;
  double load_ms;
};

Loaded timed_parse(std::span<const std::byte> bytes) {
  const double t0 = bench::now_ms();
  auto m = ModelReader::parse(bytes);
  if (!m) {
    fmt::print(stderr, "error: {}\n", m.message());
    std::exit(1);
  }
  return {std::move(*m), bench::now_ms() - t0};
}

double decode_ms(const Model& model, const std::vector<PoseParams>& poses) {
  Decoder decoder(model, &ThreadPool::shared());
  GaussianCloud cloud;
  decoder.decode(poses[0], cloud);
  std::vector<double> ms;
  for (const auto& p : poses) {
    const double t0 = bench::now_ms();
    decoder.decode(p, cloud);
    ms.push_back(bench::now_ms() - t0);
  }
  return bench::median(ms);
}

}  // namespace

int main(int argc, char** argv) {
  int size = 384;
  std::vector<std::string> files;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--model") files.push_back(argv[i + 1]);
    if (std::string(argv[i]) == "--size") size = std::atoi(argv[i + 1]);
  }
  std::vector<std::pair<std::string, std::vector<std::byte>>> sources;
  if (files.empty()) {
    fmt::print(stderr, "building the 200K demo avatar...\n");
    auto data = make_demo_avatar({});
    if (!data) return 1;
    sources.emplace_back("demo (procedural, 200K)", *serialize_model(*data));
    files.push_back("assets/demo-avatar.sca");
  }
  for (const auto& f : files) {
    auto bytes = read_file_bytes(f, kDefaultMaxModelBytes, "model");
    if (!bytes) {
      fmt::print(stderr, "skipping {}: {}\n", f, bytes.message());
      continue;
    }
    sources.emplace_back(std::filesystem::path(f).filename().string(), std::move(*bytes));
  }
  auto walk = procedural_motion("walk", 2.0, 30.0);
  auto wave = procedural_motion("wave", 2.0, 30.0);
  std::vector<PoseParams> poses;
  for (int i = 0; i < 5; ++i) poses.push_back(walk->frames[static_cast<size_t>(i * 11)]);
  for (int i = 0; i < 5; ++i) poses.push_back(wave->frames[static_cast<size_t>(i * 11 + 3)]);
  const std::array<double, 3> azimuths = {0, 60, 180};

  fmt::print("Packed models against their f16 file: CPU reference renders at {}x{}, 10 poses x 3 cameras (azimuth 0, 60, 180)\n\n", size, size);
  fmt::print("| model | encoding | MB | x smaller | PSNR min / mean dB | load ms | decode ms |\n");
  fmt::print("|---|---|---:|---:|---:|---:|---:|\n");
  for (const auto& [name, bytes] : sources) {
    const Loaded f16 = timed_parse(bytes);
    const ModelData data = to_model_data(f16.model);
    PackOptions raw;
    raw.deflate = false;
    auto quantised = pack_model(data, raw);
    auto packed = pack_model(data);
    if (!quantised || !packed) {
      fmt::print(stderr, "error: {}\n", (!quantised ? quantised : packed).message());
      return 1;
    }
    const Loaded q = timed_parse(*packed);
    // The reference images, then the packed model's at the same poses and cameras.
    Decoder ref_decoder(f16.model, &ThreadPool::shared()), q_decoder(q.model, &ThreadPool::shared());
    Rasterizer raster(&ThreadPool::shared());
    double worst = 1e9, sum = 0;
    int images = 0;
    for (const auto& pose : poses) {
      GaussianCloud a, b;
      ref_decoder.decode(pose, a);
      q_decoder.decode(pose, b);
      for (double az : azimuths) {
        const Camera cam = Camera::orbit({0, 0.9, 0}, az, 5, 3.2, size, size, 40.0);
        ImageF ia, ib;
        raster.render(a, cam, {}, ia);
        raster.render(b, cam, {}, ib);
        const double p = psnr(to_rgb8(ia), to_rgb8(ib));
        worst = std::min(worst, p);
        sum += std::min(p, 100.0);
        ++images;
      }
    }
    const double mb = static_cast<double>(bytes.size()) / 1e6;
    fmt::print("| {} | f16 (§6, baseline) | {:.2f} | 1.00 | - | {:.1f} | {:.2f} |\n", name, mb, f16.load_ms, decode_ms(f16.model, poses));
    fmt::print("| {} | quantised, not deflated | {:.2f} | {:.2f} | (same values) | - | - |\n", name,
               static_cast<double>(quantised->size()) / 1e6, mb / (static_cast<double>(quantised->size()) / 1e6));
    fmt::print("| {} | packed (quantised + deflate) | {:.2f} | {:.2f} | {:.2f} / {:.2f} | {:.1f} | {:.2f} |\n", name,
               static_cast<double>(packed->size()) / 1e6, mb / (static_cast<double>(packed->size()) / 1e6), worst,
               sum / images, q.load_ms, decode_ms(q.model, poses));
  }
  fmt::print("\nTarget (issue 26): <= 10 MB at 200K Gaussians, PSNR >= 45 dB against the f16 model's renders.\n");
  return 0;
}
