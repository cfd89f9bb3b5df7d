// PNG I/O, the 8-bit conversion, PSNR and SSIM.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/test_support.h"
#include "splatcast/core/image.h"

namespace splatcast::core {
namespace {

ImageRGB8 gradient(int w, int h) {
  ImageRGB8 im{w, h, std::vector<uint8_t>(static_cast<size_t>(w * h * 3))};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      uint8_t* p = &im.pixels[static_cast<size_t>(3 * (y * w + x))];
      p[0] = static_cast<uint8_t>(x * 255 / (w - 1));
      p[1] = static_cast<uint8_t>(y * 255 / (h - 1));
      p[2] = static_cast<uint8_t>((x * y) % 256);
    }
  }
  return im;
}

TEST(Image, EightBitConversionRoundsAndClamps) {
  ImageF f{3, 1, {-0.5f, 0.0f, 1.0f / 255.0f * 0.49f, 0.5f, 1.0f, 7.0f, 0.2f, 0.8f, 0.999f}};
  const ImageRGB8 b = to_rgb8(f);
  EXPECT_EQ(b.pixels, (std::vector<uint8_t>{0, 0, 0, 128, 255, 255, 51, 204, 255}));
}

TEST(Image, PngRoundTrip) {
  const auto dir = test::temp_dir("png");
  const ImageRGB8 im = gradient(37, 21);
  ASSERT_TRUE(write_png(dir / "g.png", im).ok());
  auto back = read_png(dir / "g.png");
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->width, 37);
  EXPECT_EQ(back->pixels, im.pixels);
  std::ofstream(dir / "bad.png") << "not a png";
  auto bad = read_png(dir / "bad.png");
  EXPECT_FALSE(bad.ok());
  EXPECT_FALSE(read_png(dir / "missing.png").ok());
  std::filesystem::remove_all(dir);
}

TEST(Image, PsnrAndSsim) {
  const ImageRGB8 a = gradient(64, 48);
  EXPECT_TRUE(std::isinf(psnr(a, a)));
  EXPECT_NEAR(ssim(a, a), 1.0, 1e-12);
  ImageRGB8 b = a;
  for (auto& p : b.pixels) p = static_cast<uint8_t>(p < 255 ? p + 1 : p - 1);  // |error| = 1 everywhere
  EXPECT_NEAR(psnr(a, b), 10.0 * std::log10(255.0 * 255.0), 1e-9);
  const double s = ssim(a, b);
  EXPECT_LT(s, 1.0);
  EXPECT_GT(s, 0.95);
  ImageRGB8 noise = a;
  for (size_t i = 0; i < noise.pixels.size(); ++i) noise.pixels[i] = static_cast<uint8_t>((i * 7919) % 256);
  EXPECT_LT(ssim(a, noise), 0.3);
  EXPECT_LT(psnr(a, noise), 15.0);
  // Over a mask: noise on the left half only, the right half the same — the mean over the right
  // half's inner pixels is 1, over the left half low, over all in between; an empty mask is 0.
  ImageRGB8 half = a, right = a, left = a, none = a;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) {
      const size_t p = 3 * (size_t(y) * a.width + x);
      for (size_t c = 0; c < 3; ++c) {
        if (x < a.width / 2) half.pixels[p + c] = noise.pixels[p + c];
        right.pixels[p + c] = x >= a.width / 2 + 6 ? 255 : 0;
        left.pixels[p + c] = x < a.width / 2 ? 255 : 0;
        none.pixels[p + c] = 0;
      }
    }
  }
  EXPECT_NEAR(ssim(a, half, &right), 1.0, 1e-9);
  EXPECT_LT(ssim(a, half, &left), 0.35);
  EXPECT_GT(ssim(a, half), ssim(a, half, &left));
  EXPECT_LT(ssim(a, half), ssim(a, half, &right));
  EXPECT_EQ(ssim(a, half, &none), 0.0);
}

TEST(Image, Hstack) {
  const ImageRGB8 a = gradient(4, 3), b = gradient(5, 3);
  const ImageRGB8 c = hstack({&a, &b});
  EXPECT_EQ(c.width, 9);
  EXPECT_EQ(c.height, 3);
  EXPECT_EQ(c.pixels[3 * 4], b.pixels[0]);
}

}  // namespace
}  // namespace splatcast::core
