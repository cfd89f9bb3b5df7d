// Images: float RGB render targets, 8-bit RGB, PNG I/O, and PSNR/SSIM for comparisons.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "splatcast/core/result.h"

namespace splatcast::core {

struct ImageF {
  int width = 0;
  int height = 0;
  std::vector<float> rgb;  // [H, W, 3] linear, row-major from the top-left pixel
};

struct ImageRGB8 {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // [H, W, 3]
};

/// The 8-bit output of DESIGN.md §5: floor(255 · clamp(C, 0, 1) + 0.5) per channel.
ImageRGB8 to_rgb8(const ImageF& image);
/// Same conversion for one value.
inline uint8_t to_u8(float c) {
  const float v = c < 0.0f ? 0.0f : (c > 1.0f ? 1.0f : c);
  return static_cast<uint8_t>(static_cast<int>(255.0f * v + 0.5f));
}

Status write_png(const std::filesystem::path& path, const ImageRGB8& image);
/// Reads an 8-bit or 16-bit PNG of any colour type as RGB8 (alpha dropped, grey expanded).
Result<ImageRGB8> read_png(const std::filesystem::path& path);

/// PSNR in dB over all channels of two same-sized 8-bit images (infinity when identical).
double psnr(const ImageRGB8& a, const ImageRGB8& b);
/// Mean SSIM (11x11 Gaussian window, sigma 1.5, K1 0.01, K2 0.03) averaged over the channels; with
/// a `mask` of the same size, the mean of the SSIM map over its pixels above 127 only (0 when none).
double ssim(const ImageRGB8& a, const ImageRGB8& b, const ImageRGB8* mask = nullptr);

/// Side-by-side composite of images with equal heights (for reports).
ImageRGB8 hstack(const std::vector<const ImageRGB8*>& images);

}  // namespace splatcast::core
