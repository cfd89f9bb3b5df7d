// PNG through libpng (setjmp error handling confined here) and the image metrics.
#include "splatcast/core/image.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

namespace splatcast::core {
namespace {

constexpr uint32_t kMaxPngSide = 16384;

struct FileCloser {
  void operator()(FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<FILE, FileCloser>;

}  // namespace

ImageRGB8 to_rgb8(const ImageF& image) {
  ImageRGB8 out;
  out.width = image.width;
  out.height = image.height;
  out.pixels.resize(image.rgb.size());
  for (size_t i = 0; i < image.rgb.size(); ++i) out.pixels[i] = to_u8(image.rgb[i]);
  return out;
}

Status write_png(const std::filesystem::path& path, const ImageRGB8& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 3) {
    return make_error("{}: image is empty or its pixel buffer does not match {}x{}", path.string(), image.width, image.height);
  }
  FilePtr file(std::fopen(path.c_str(), "wb"));
  if (!file) return make_error("{}: cannot open for writing", path.string());
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    return make_error("{}: libpng initialisation failed", path.string());
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return make_error("{}: libpng write failed", path.string());
  }
  png_init_io(png, file.get());
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 6);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png, image.pixels.data() + static_cast<size_t>(y) * static_cast<size_t>(image.width) * 3);
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return ok_status();
}

Result<ImageRGB8> read_png(const std::filesystem::path& path) {
  FilePtr file(std::fopen(path.c_str(), "rb"));
  if (!file) return make_error("{}: cannot open", path.string());
  unsigned char signature[8];
  if (std::fread(signature, 1, 8, file.get()) != 8 || png_sig_cmp(signature, 0, 8) != 0) {
    return make_error("{}: not a PNG file", path.string());
  }
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_read_struct(&png, &info, nullptr);
    return make_error("{}: libpng initialisation failed", path.string());
  }
  ImageRGB8 out;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return make_error("{}: corrupt PNG", path.string());
  }
  png_set_user_limits(png, kMaxPngSide, kMaxPngSide);
  png_init_io(png, file.get());
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  png_set_strip_16(png);
  png_set_palette_to_rgb(png);
  png_set_expand_gray_1_2_4_to_8(png);
  png_set_gray_to_rgb(png);
  png_set_strip_alpha(png);
  png_read_update_info(png, info);
  out.width = static_cast<int>(png_get_image_width(png, info));
  out.height = static_cast<int>(png_get_image_height(png, info));
  if (png_get_rowbytes(png, info) != static_cast<size_t>(out.width) * 3) {
    png_destroy_read_struct(&png, &info, nullptr);
    return make_error("{}: unsupported PNG layout", path.string());
  }
  out.pixels.resize(static_cast<size_t>(out.width) * static_cast<size_t>(out.height) * 3);
  std::vector<png_bytep> rows(static_cast<size_t>(out.height));
  for (int y = 0; y < out.height; ++y) rows[static_cast<size_t>(y)] = out.pixels.data() + static_cast<size_t>(y) * static_cast<size_t>(out.width) * 3;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return out;
}

double psnr(const ImageRGB8& a, const ImageRGB8& b) {
  if (a.width != b.width || a.height != b.height || a.pixels.size() != b.pixels.size() || a.pixels.empty()) return 0.0;
  double sum = 0.0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    const double d = static_cast<double>(a.pixels[i]) - static_cast<double>(b.pixels[i]);
    sum += d * d;
  }
  if (sum == 0.0) return std::numeric_limits<double>::infinity();
  const double mse = sum / static_cast<double>(a.pixels.size());
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

double ssim(const ImageRGB8& a, const ImageRGB8& b, const ImageRGB8* mask) {
  if (a.width != b.width || a.height != b.height || a.pixels.size() != b.pixels.size() || a.pixels.empty()) return 0.0;
  if (mask && mask->pixels.size() != a.pixels.size()) return 0.0;
  constexpr int kRadius = 5;
  constexpr double kSigma = 1.5;
  double kernel[2 * kRadius + 1];
  double ksum = 0;
  for (int i = -kRadius; i <= kRadius; ++i) ksum += kernel[i + kRadius] = std::exp(-0.5 * i * i / (kSigma * kSigma));
  for (double& k : kernel) k /= ksum;
  const double c1 = (0.01 * 255) * (0.01 * 255), c2 = (0.03 * 255) * (0.03 * 255);
  const int w = a.width, h = a.height;
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(h);
  // Separable Gaussian filter of the five moment images, per channel; borders clamp.
  auto blur = [&](const std::vector<double>& src) {
    std::vector<double> tmp(n), dst(n);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        double s = 0;
        for (int i = -kRadius; i <= kRadius; ++i) s += kernel[i + kRadius] * src[static_cast<size_t>(y * w + std::clamp(x + i, 0, w - 1))];
        tmp[static_cast<size_t>(y * w + x)] = s;
      }
    }
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        double s = 0;
        for (int i = -kRadius; i <= kRadius; ++i) s += kernel[i + kRadius] * tmp[static_cast<size_t>(std::clamp(y + i, 0, h - 1) * w + x)];
        dst[static_cast<size_t>(y * w + x)] = s;
      }
    }
    return dst;
  };
  double total = 0;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> x(n), y(n), xx(n), yy(n), xy(n);
    for (size_t i = 0; i < n; ++i) {
      x[i] = a.pixels[3 * i + static_cast<size_t>(c)];
      y[i] = b.pixels[3 * i + static_cast<size_t>(c)];
      xx[i] = x[i] * x[i];
      yy[i] = y[i] * y[i];
      xy[i] = x[i] * y[i];
    }
    const auto mx = blur(x), my = blur(y), sxx = blur(xx), syy = blur(yy), sxy = blur(xy);
    double sum = 0;
    size_t counted = 0;
    for (size_t i = 0; i < n; ++i) {
      if (mask && mask->pixels[3 * i] <= 127) continue;
      const double vx = sxx[i] - mx[i] * mx[i], vy = syy[i] - my[i] * my[i], cxy = sxy[i] - mx[i] * my[i];
      sum += ((2 * mx[i] * my[i] + c1) * (2 * cxy + c2)) / ((mx[i] * mx[i] + my[i] * my[i] + c1) * (vx + vy + c2));
      ++counted;
    }
    if (counted == 0) return 0.0;
    total += sum / static_cast<double>(counted);
  }
  return total / 3.0;
}

ImageRGB8 hstack(const std::vector<const ImageRGB8*>& images) {
  ImageRGB8 out;
  if (images.empty()) return out;
  out.height = images[0]->height;
  for (const auto* im : images) out.width += im->width;
  out.pixels.assign(static_cast<size_t>(out.width) * static_cast<size_t>(out.height) * 3, 0);
  int x0 = 0;
  for (const auto* im : images) {
    for (int y = 0; y < std::min(out.height, im->height); ++y) {
      std::copy_n(im->pixels.data() + static_cast<size_t>(y * im->width) * 3, static_cast<size_t>(im->width) * 3,
                  out.pixels.data() + (static_cast<size_t>(y) * static_cast<size_t>(out.width) + static_cast<size_t>(x0)) * 3);
    }
    x0 += im->width;
  }
  return out;
}

}  // namespace splatcast::core
