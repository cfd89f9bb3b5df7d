// The packed model encoding (docs/model-packing.md) against the §6 f16 file it came from, in one
// run: sizes (raw quantised and deflated), PSNR of the CPU reference's renders of both at the
// same 10 poses × 3 cameras (the f16 model's images are the reference), load time (read and
// check; a packed file is also inflated and expanded) and decode time on the CPU reference and on
// Vulkan where a device is there (the same §6 layout, so the same work on every decoder: this
// checks it; the page's WebGPU decode is bench_web's). A second table: the progressive previews — what a
// viewer renders from each prefix of the packed file that ends a level, against the complete
// model's renders — in importance order and, as the baseline, in the model's own order.
//
//   bench_model_pack [--model FILE]... [--size W] [--images DIR]
//     (default: the 200K demo built here and assets/demo-avatar.sca, at 384 px). --images: per
//     model, a strip of the previews level by level and the complete model (importance order
//     above, the model's own order below) as DIR/<model>-progressive.png.
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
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
#include "splatcast/vk/context.h"
#include "splatcast/vk/gpu_decoder.h"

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

// Median ms of a Vulkan decode (write, three passes, wait), or a negative number without a device.
double vk_decode_ms(vk::Context* ctx, const Model& model, const std::vector<PoseParams>& poses) {
  if (!ctx) return -1;
  auto decoder = vk::GpuDecoder::create(*ctx, model);
  if (!decoder) return -1;
  (void)(*decoder)->decode(poses[0]);
  std::vector<double> ms;
  for (int round = 0; round < 3; ++round) {
    for (const auto& p : poses) {
      const double t0 = bench::now_ms();
      if (!(*decoder)->decode(p)) return -1;
      ms.push_back(bench::now_ms() - t0);
    }
  }
  return bench::median(ms);
}

std::string ms_or_dash(double ms) { return ms < 0 ? "-" : fmt::format("{:.2f}", ms); }

// The CPU reference's images of `model` at every pose and camera.
std::vector<ImageRGB8> renders(const Model& model, const std::vector<PoseParams>& poses, const std::array<double, 3>& azimuths, int size) {
  Decoder decoder(model, &ThreadPool::shared());
  Rasterizer raster(&ThreadPool::shared());
  std::vector<ImageRGB8> out;
  for (const auto& pose : poses) {
    GaussianCloud cloud;
    decoder.decode(pose, cloud);
    for (double az : azimuths) {
      ImageF image;
      raster.render(cloud, Camera::orbit({0, 0.9, 0}, az, 5, 3.2, size, size, 40.0), {}, image);
      out.push_back(to_rgb8(image));
    }
  }
  return out;
}

// PSNR of each image against its reference: the worst and the mean (each capped at 100 dB).
std::pair<double, double> compare(const std::vector<ImageRGB8>& ref, const std::vector<ImageRGB8>& test) {
  double worst = 1e9, sum = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    const double p = psnr(ref[i], test[i]);
    worst = std::min(worst, p);
    sum += std::min(p, 100.0);
  }
  return {worst, sum / static_cast<double>(ref.size())};
}

}  // namespace

int main(int argc, char** argv) {
  int size = 384;
  std::string images_dir;
  std::vector<std::string> files;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--model") files.push_back(argv[i + 1]);
    if (std::string(argv[i]) == "--size") size = std::atoi(argv[i + 1]);
    if (std::string(argv[i]) == "--images") images_dir = argv[i + 1];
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

  auto vk_context = vk::Context::create({});
  vk::Context* vk_ctx = vk_context ? vk_context->get() : nullptr;
  fmt::print("Packed models against their f16 file: CPU reference renders at {}x{}, 10 poses x 3 cameras (azimuth 0, 60, 180);\n"
             "decode ms: the CPU reference and Vulkan ({})\n\n", size, size, vk_ctx ? vk_ctx->device_name() : std::string("no device"));
  struct Progressive {
    std::string name;
    ModelData data;
    std::vector<ImageRGB8> complete;
  };
  std::vector<Progressive> previews;
  fmt::print("| model | encoding | MB | x smaller | PSNR min / mean dB | load ms | decode ms CPU | decode ms Vulkan |\n");
  fmt::print("|---|---|---:|---:|---:|---:|---:|---:|\n");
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
    const std::vector<ImageRGB8> reference = renders(f16.model, poses, azimuths, size), complete = renders(q.model, poses, azimuths, size);
    const auto [worst, mean] = compare(reference, complete);
    previews.push_back({name, data, complete});
    const double mb = static_cast<double>(bytes.size()) / 1e6;
    fmt::print("| {} | f16 (§6, baseline) | {:.2f} | 1.00 | - | {:.1f} | {:.2f} | {} |\n", name, mb, f16.load_ms, decode_ms(f16.model, poses),
               ms_or_dash(vk_decode_ms(vk_ctx, f16.model, poses)));
    fmt::print("| {} | quantised, not deflated | {:.2f} | {:.2f} | (same values) | - | - | - |\n", name,
               static_cast<double>(quantised->size()) / 1e6, mb / (static_cast<double>(quantised->size()) / 1e6));
    fmt::print("| {} | packed (quantised + deflate) | {:.2f} | {:.2f} | {:.2f} / {:.2f} | {:.1f} | {:.2f} | {} |\n", name,
               static_cast<double>(packed->size()) / 1e6, mb / (static_cast<double>(packed->size()) / 1e6), worst,
               mean, q.load_ms, decode_ms(q.model, poses), ms_or_dash(vk_decode_ms(vk_ctx, q.model, poses)));
  }
  fmt::print("\nTarget (issue 26): <= 10 MB at 200K Gaussians, PSNR >= 45 dB against the f16 model's renders.\n");

  fmt::print("\nProgressive previews: the model a viewer renders from the first bytes of the packed file (the head and\n"
             "the first levels; the rest invisible), against the complete model's renders (same poses and cameras).\n"
             "The model's own order (within each component) is the baseline.\n\n");
  fmt::print("| model | order | levels | Gaussians | first MB | s at 10 Mbit/s | PSNR min / mean dB |\n");
  fmt::print("|---|---|---:|---:|---:|---:|---:|\n");
  for (const auto& [name, data, complete] : previews) {
    // The strip: one image per level (the first pose, the front camera), importance order above.
    ImageRGB8 strip;
    strip.width = size * static_cast<int>(PackOptions{}.levels);
    strip.height = 2 * size;
    strip.pixels.assign(static_cast<size_t>(strip.width) * static_cast<size_t>(strip.height) * 3, 255);
    auto place = [&](const ImageRGB8& image, int column, int row) {
      for (int y = 0; y < image.height; ++y) {
        std::copy_n(&image.pixels[static_cast<size_t>(y) * static_cast<size_t>(image.width) * 3], static_cast<size_t>(image.width) * 3,
                    &strip.pixels[(static_cast<size_t>(row * size + y) * static_cast<size_t>(strip.width) + static_cast<size_t>(column * size)) * 3]);
      }
    };
    for (bool importance : {true, false}) {
      PackOptions options;
      options.importance_order = importance;
      auto file = pack_model(data, options);
      auto layout = file ? packed_layout(*file) : Result<PackedLayout>(file.error());
      if (!layout) {
        fmt::print(stderr, "error: {}\n", layout.message());
        return 1;
      }
      fmt::print("| {} | {} | head only | 0 | {:.2f} | {:.2f} | (nothing visible) |\n", name, importance ? "importance" : "model's own (baseline)",
                 static_cast<double>(layout->parts[0].end) / 1e6, static_cast<double>(layout->parts[0].end) * 8 / 10e6);
      for (size_t l = 1; l < layout->parts.size(); ++l) {
        const uint64_t end = layout->parts[l].end;
        auto preview = ModelReader::preview(std::span<const std::byte>(*file).first(end));
        if (!preview) {
          fmt::print(stderr, "error: {}\n", preview.message());
          return 1;
        }
        const std::vector<ImageRGB8> images = renders(preview->model, poses, azimuths, size);
        place(images[0], static_cast<int>(l) - 1, importance ? 0 : 1);
        const auto [lo, avg] = compare(complete, images);
        fmt::print("| {} | {} | {} of {} | {} | {:.2f} | {:.2f} | {} |\n", name, importance ? "importance" : "model's own (baseline)", l,
                   layout->parts.size() - 1, preview->gaussians_present, static_cast<double>(end) / 1e6, static_cast<double>(end) * 8 / 10e6,
                   l + 1 == layout->parts.size() ? std::string("(complete)") : fmt::format("{:.2f} / {:.2f}", lo, avg));
      }
    }
    if (!images_dir.empty()) {
      std::filesystem::create_directories(images_dir);
      std::string slug;
      for (char ch : name) slug += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '-';
      const auto file = std::filesystem::path(images_dir) / (slug + "-progressive.png");
      if (auto st = write_png(file, strip); !st) fmt::print(stderr, "error: {}\n", st.message());
      else fmt::print(stderr, "wrote {}\n", file.string());
    }
  }
  return 0;
}
