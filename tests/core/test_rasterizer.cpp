// The reference rasterizer (DESIGN.md §5) against analytic images and ordering cases.
#include <gtest/gtest.h>

#include <cmath>

#include "core/test_support.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/rasterizer.h"

namespace splatcast::core {
namespace {

Camera identity_camera(int w = 64, int h = 48) {
  Camera c;
  c.width = w, c.height = h;
  c.fx = c.fy = 60.0;
  c.cx = w / 2.0, c.cy = h / 2.0;
  return c;
}

void add(GaussianCloud& g, double x, double y, double z, double sigma, float o, std::array<float, 3> color) {
  const size_t k = g.size();
  g.resize(k + 1);
  g.mean[3 * k] = static_cast<float>(x), g.mean[3 * k + 1] = static_cast<float>(y), g.mean[3 * k + 2] = static_cast<float>(z);
  const float s2 = static_cast<float>(sigma * sigma);
  const float cov[6] = {s2, 0, 0, s2, 0, s2};
  std::copy_n(cov, 6, &g.cov[6 * k]);
  std::copy_n(color.data(), 3, &g.color[3 * k]);
  g.opacity[k] = o;
}

const float* pixel(const ImageF& im, int u, int v) { return &im.rgb[3 * (static_cast<size_t>(v) * static_cast<size_t>(im.width) + static_cast<size_t>(u))]; }

TEST(Rasterizer, SingleGaussianMatchesTheAnalyticImage) {
  const Camera cam = identity_camera();
  GaussianCloud g;
  const double X = 0.21, Y = -0.13, Z = 2.5, sigma = 0.04;
  const float o = 0.8f;
  add(g, X, Y, Z, sigma, o, {0.9f, 0.2f, 0.1f});
  Rasterizer r(nullptr);
  RasterOptions opt;
  opt.background = {0.1f, 0.3f, 0.5f};
  ImageF im;
  RasterTimings t;
  r.render(g, cam, opt, im, &t);
  ASSERT_EQ(im.width, 64);
  EXPECT_EQ(t.visible, 1u);
  // Σ' = J Σ Jᵀ + 0.3 I with J = [[fx/Z, 0, −fx X/Z²], [0, fy/Z, −fy Y/Z²]] and Σ = σ² I.
  const double f = cam.fx, s2 = sigma * sigma;
  const double j00 = f / Z, j02 = -f * X / (Z * Z), j11 = f / Z, j12 = -f * Y / (Z * Z);
  const double a = s2 * (j00 * j00 + j02 * j02) + 0.3, b = s2 * j02 * j12, c = s2 * (j11 * j11 + j12 * j12) + 0.3;
  const double det = a * c - b * b;
  const double mid = 0.5 * (a + c), lambda = mid + std::sqrt(std::max(0.0, mid * mid - det));
  const double radius = std::ceil(3.0 * std::sqrt(lambda));
  const double mx = f * X / Z + cam.cx, my = f * Y / Z + cam.cy;
  int touched = 0;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const double dx = u + 0.5 - mx, dy = v + 0.5 - my;
      double alpha = 0;
      if (std::fabs(dx) <= radius && std::fabs(dy) <= radius) {
        const double power = -0.5 * (c * dx * dx - 2 * b * dx * dy + a * dy * dy) / det;
        alpha = std::min(0.99, o * std::exp(power));
        if (alpha < 1.0 / 255.0) alpha = 0;
      }
      touched += alpha > 0;
      const float* p = pixel(im, u, v);
      const double expected[3] = {alpha * 0.9 + (1 - alpha) * 0.1, alpha * 0.2 + (1 - alpha) * 0.3, alpha * 0.1 + (1 - alpha) * 0.5};
      for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(p[ch], expected[ch], 2e-5) << u << "," << v;
    }
  }
  EXPECT_GT(touched, 20);
}

TEST(Rasterizer, FrontToBackByDepthNotByIndex) {
  const Camera cam = identity_camera();
  for (bool red_first : {true, false}) {
    GaussianCloud g;
    if (red_first) {
      add(g, 0, 0, 2.0, 0.3, 0.99f, {1, 0, 0});
      add(g, 0, 0, 3.0, 0.3, 0.99f, {0, 0, 1});
    } else {
      add(g, 0, 0, 3.0, 0.3, 0.99f, {0, 0, 1});
      add(g, 0, 0, 2.0, 0.3, 0.99f, {1, 0, 0});
    }
    Rasterizer r(nullptr);
    ImageF im;
    r.render(g, cam, {}, im);
    const float* p = pixel(im, 32, 24);
    EXPECT_GT(p[0], 0.95f) << red_first;
    EXPECT_LT(p[2], 0.05f) << red_first;
  }
}

TEST(Rasterizer, EqualDepthsBlendInIndexOrder) {
  const Camera cam = identity_camera();
  GaussianCloud g;
  add(g, 0, 0, 2.0, 0.08, 0.6f, {1, 0, 0});
  add(g, 0, 0, 2.0, 0.08, 0.6f, {0, 1, 0});
  Rasterizer r(nullptr);
  RasterOptions opt;
  opt.background = {0, 0, 0};
  ImageF im;
  r.render(g, cam, opt, im);
  ASSERT_EQ(r.sorted_splats().size(), 2u);
  EXPECT_EQ(r.sorted_splats()[0].index, 0u);
  // Pixel at the centre: both have the same α; the first (red) gets α, the second α(1−α).
  const float* p = pixel(im, 32, 24);
  EXPECT_GT(p[0], p[1]);
  EXPECT_NEAR(p[1] / p[0], 1.0f - p[0], 1e-5);
}

TEST(Rasterizer, NearPlaneAndBehindAreSkipped) {
  const Camera cam = identity_camera();
  GaussianCloud g;
  add(g, 0, 0, 0.005, 0.01, 1.0f, {1, 0, 0});  // in front of the camera but closer than 0.01
  add(g, 0, 0, -1.0, 0.05, 1.0f, {0, 1, 0});   // behind
  Rasterizer r(nullptr);
  ImageF im;
  RasterTimings t;
  r.render(g, cam, {}, im, &t);
  EXPECT_EQ(t.visible, 0u);
  for (float v : im.rgb) ASSERT_EQ(v, 1.0f);
  // Just past the near plane it is drawn.
  GaussianCloud g2;
  add(g2, 0, 0, 0.011, 0.0005, 1.0f, {1, 0, 0});
  r.render(g2, cam, {}, im, &t);
  EXPECT_EQ(t.visible, 1u);
}

TEST(Rasterizer, OffScreenAndEdgeGaussians) {
  const Camera cam = identity_camera();
  GaussianCloud g;
  add(g, 50, 0, 2.0, 0.05, 1.0f, {1, 0, 0});  // far outside the frustum
  Rasterizer r(nullptr);
  ImageF im;
  RasterTimings t;
  r.render(g, cam, {}, im, &t);
  EXPECT_EQ(t.visible, 0u);
  // Centred exactly on the top-left corner: only its visible quarter is drawn, no out-of-bounds.
  GaussianCloud e;
  add(e, -32.0 / 60.0 * 2.0, -24.0 / 60.0 * 2.0, 2.0, 0.05, 1.0f, {0, 0, 0});
  r.render(e, cam, {}, im, &t);
  EXPECT_EQ(t.visible, 1u);
  EXPECT_LT(pixel(im, 0, 0)[0], 0.5f);
  EXPECT_EQ(pixel(im, 63, 47)[0], 1.0f);
}

TEST(Rasterizer, BackgroundOnlyWhenEmpty) {
  Rasterizer r(nullptr);
  ImageF im;
  RasterOptions opt;
  opt.background = {0.25f, 0.5f, 0.75f};
  r.render(GaussianCloud{}, identity_camera(17, 9), opt, im);
  ASSERT_EQ(im.rgb.size(), 17u * 9u * 3u);
  for (size_t i = 0; i < im.rgb.size(); ++i) ASSERT_EQ(im.rgb[i], opt.background[i % 3]);
}

TEST(Rasterizer, OpaqueStackStopsAtTheTransmittanceFloor) {
  const Camera cam = identity_camera();
  GaussianCloud g;
  // α ≈ 0.943 per layer: T goes 1, 0.057, 0.0033, 0.00019; before layer 3, T(1−α) ≈ 1e-5 < 1e-4,
  // so layers 3.. (green) never blend and the black background adds nothing visible.
  for (int i = 0; i < 10; ++i) add(g, 0, 0, 2.0 + 0.1 * i, 0.2, 0.95f, {i < 3 ? 1.0f : 0.0f, i < 3 ? 0.0f : 1.0f, 0});
  Rasterizer r(nullptr);
  RasterOptions opt;
  opt.background = {0, 0, 0};
  ImageF im;
  r.render(g, cam, opt, im);
  const float* p = pixel(im, 32, 24);
  EXPECT_GT(p[0], 0.999f);
  EXPECT_EQ(p[1], 0.0f);
}

TEST(Rasterizer, DeterministicAcrossThreads) {
  const Model& model = test::small_demo_model();
  Decoder d(model, nullptr);
  GaussianCloud cloud;
  d.decode(rest_pose(), cloud);
  const Camera cam = Camera::orbit({0, 0.9, 0}, 20, 5, 3.0, 160, 200, 40);
  ThreadPool pool(4);
  Rasterizer a(nullptr), b(&pool);
  ImageF ia, ib;
  RasterTimings t;
  a.render(cloud, cam, {}, ia);
  b.render(cloud, cam, {}, ib, &t);
  EXPECT_EQ(ia.rgb, ib.rgb);
  EXPECT_GT(t.visible, 2000u);
}

}  // namespace
}  // namespace splatcast::core
