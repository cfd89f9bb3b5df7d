// The trainer's differentiable rasterizer: its float forward against the CPU reference (DESIGN
// parity target ≥ 50 dB), and every backward stage against central finite differences in double.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/test_support.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/image.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/rasterizer.h"
#include "splatcast/train/diff_raster.h"

using namespace splatcast;
using train::Cloud;
using train::DiffRasterizer;

namespace {

core::ImageRGB8 quantize(const std::vector<float>& rgb, int w, int h) {
  core::ImageF f;
  f.width = w;
  f.height = h;
  f.rgb = rgb;
  return core::to_rgb8(f);
}

TEST(DiffRaster, ForwardMatchesTheCpuReference) {
  const core::Model& model = test::small_demo_model();
  core::Decoder decoder(model);
  core::GaussianCloud cloud;
  const auto pose = core::procedural_motion("walk", 1.0, 30.0)->frames[7];
  decoder.decode(pose, cloud);
  for (double azimuth : {0.0, 70.0}) {
    const core::Camera camera = core::Camera::orbit({0, 0.9, 0}, azimuth, 10, 2.6, 160, 200, 40);
    core::Rasterizer reference;
    core::ImageF ref;
    reference.render(cloud, camera, {}, ref);
    Cloud<float> c;
    c.mean = cloud.mean;
    c.cov = cloud.cov;
    c.color = cloud.color;
    c.opacity = cloud.opacity;
    DiffRasterizer<float> diff(&core::ThreadPool::shared());
    std::vector<float> image;
    diff.forward(c, camera, {1, 1, 1}, image);
    const double p = core::psnr(core::to_rgb8(ref), quantize(image, camera.width, camera.height));
    std::printf("trainer forward vs CPU reference, azimuth %.0f: PSNR %.2f dB\n", azimuth, p);
    EXPECT_GE(p, 50.0) << "azimuth " << azimuth;
    EXPECT_GT(diff.visible(), cloud.size() / 2);
  }
}

// A small random scene in front of a camera: Gaussians of a few pixels, opacities below the 0.99
// clamp, colours in [0, 1].
struct Scene {
  Cloud<double> cloud;
  core::Camera camera;
  std::vector<double> weights;  // the loss is Σ weights · image
};

Scene make_scene(uint32_t seed, int n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Scene s;
  s.camera = core::Camera::look_at({0.1, 0.2, 3.0}, {0, 0, 0}, 40, 32, 40);
  s.cloud.resize(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<size_t>(i);
    for (int a = 0; a < 3; ++a) s.cloud.mean[3 * k + static_cast<size_t>(a)] = 0.35 * u(rng);
    const double q[4] = {1 + 0.3 * u(rng), 0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng)};
    const double ls[3] = {-2.6 + 0.4 * u(rng), -2.6 + 0.4 * u(rng), -2.9 + 0.4 * u(rng)};
    train::covariance_forward(q, ls, static_cast<const double*>(nullptr), &s.cloud.cov[6 * k]);
    for (int c = 0; c < 3; ++c) s.cloud.color[3 * k + static_cast<size_t>(c)] = 0.5 + 0.45 * u(rng);
    s.cloud.opacity[k] = 0.55 + 0.35 * u(rng);
  }
  s.weights.resize(static_cast<size_t>(3 * s.camera.width * s.camera.height));
  for (double& w : s.weights) w = u(rng);
  return s;
}

double loss_of(const Scene& s, const Cloud<double>& cloud) {
  DiffRasterizer<double> r;
  std::vector<double> image;
  r.forward(cloud, s.camera, {0.2, 0.4, 0.9}, image);
  double l = 0;
  for (size_t i = 0; i < image.size(); ++i) l += s.weights[i] * image[i];
  return l;
}

// Compares the analytic gradient of every parameter of one field with central differences. The
// §5 contract has hard cut-offs (α < 1/255 is skipped, the radius square, early termination): a
// parameter whose finite differences at h and h/4 disagree sits on one of them and is not
// comparable; those are counted and may be at most a few percent.
void check_field(Scene& s, std::vector<double> Cloud<double>::*field, const char* name) {
  DiffRasterizer<double> r;
  std::vector<double> image;
  r.forward(s.cloud, s.camera, {0.2, 0.4, 0.9}, image);
  Cloud<double> grad;
  r.backward(s.weights, grad);
  std::vector<double>& values = s.cloud.*field;
  const std::vector<double>& analytic = grad.*field;
  auto central = [&](size_t k, double h) {
    const double keep = values[k];
    values[k] = keep + h;
    const double up = loss_of(s, s.cloud);
    values[k] = keep - h;
    const double down = loss_of(s, s.cloud);
    values[k] = keep;
    return (up - down) / (2 * h);
  };
  double worst = 0, scale = 0;
  size_t on_cutoff = 0;
  for (size_t k = 0; k < values.size(); ++k) {
    const double fd = central(k, 1e-7), fd4 = central(k, 2.5e-8);
    if (std::abs(fd - fd4) > 1e-4 * std::max(1.0, std::abs(fd))) {
      ++on_cutoff;
      continue;
    }
    worst = std::max(worst, std::abs(fd - analytic[k]));
    scale = std::max(scale, std::abs(fd));
  }
  std::printf("%s: %zu parameters, worst error %.3g at gradient scale %.3g, %zu on a cut-off\n", name, values.size(), worst, scale, on_cutoff);
  EXPECT_GT(scale, 1e-3) << name << ": the loss does not depend on it (a dead test)";
  EXPECT_LT(worst, 1e-5 * std::max(1.0, scale)) << name << ": worst |analytic - finite difference| " << worst << " (scale " << scale << ")";
  EXPECT_LE(on_cutoff, values.size() / 20) << name << ": " << on_cutoff << " of " << values.size() << " parameters sit on a cut-off";
}

TEST(DiffRaster, GradientsMatchFiniteDifferences) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    Scene s = make_scene(seed, 14);
    ASSERT_GT(std::abs(loss_of(s, s.cloud)), 0);
    check_field(s, &Cloud<double>::color, "color");
    check_field(s, &Cloud<double>::opacity, "opacity");
    check_field(s, &Cloud<double>::mean, "mean");
    check_field(s, &Cloud<double>::cov, "cov");
  }
}

TEST(DiffRaster, GradientsCoverOcclusionAndTheBackground) {
  // Many overlapping, nearly opaque splats: transmittance falls fast and early termination kicks in.
  Scene s = make_scene(9, 60);
  for (double& o : s.cloud.opacity) o = std::min(0.97, o + 0.3);
  check_field(s, &Cloud<double>::opacity, "opacity");
  check_field(s, &Cloud<double>::mean, "mean");
}

TEST(Covariance, BackwardMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    double q[4] = {u(rng), u(rng), u(rng), u(rng)};
    double ls[3] = {u(rng), u(rng), u(rng)};
    double l[9];
    for (double& v : l) v = u(rng);
    double w[6];
    for (double& v : w) v = u(rng);
    auto loss = [&](const double* qq, const double* ss, const double* ll) {
      double c[6];
      train::covariance_forward(qq, ss, ll, c);
      double sum = 0;
      for (int k = 0; k < 6; ++k) sum += w[k] * c[k];
      return sum;
    };
    double dq[4] = {}, dls[3] = {}, dl[9] = {};
    train::covariance_backward(q, ls, l, w, dq, dls, dl);
    const double h = 1e-6;
    auto fd = [&](double* p, int k) {
      const double keep = p[k];
      p[k] = keep + h;
      const double up = loss(q, ls, l);
      p[k] = keep - h;
      const double down = loss(q, ls, l);
      p[k] = keep;
      return (up - down) / (2 * h);
    };
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(dq[k], fd(q, k), 1e-6) << "q " << k;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(dls[k], fd(ls, k), 1e-6) << "log_s " << k;
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(dl[k], fd(l, k), 1e-6) << "L " << k;
  }
}

TEST(Covariance, NormalizeBackwardMatchesFiniteDifferences) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    double q[4] = {u(rng), u(rng), u(rng), u(rng)};
    const double w[4] = {u(rng), u(rng), u(rng), u(rng)};
    double dq[4] = {};
    train::normalize_quat_backward(q, w, dq);
    for (int k = 0; k < 4; ++k) {
      const double keep = q[k];
      double a[4], b[4];
      q[k] = keep + 1e-6;
      train::normalize_quat(q, a);
      q[k] = keep - 1e-6;
      train::normalize_quat(q, b);
      q[k] = keep;
      double fd = 0;
      for (int j = 0; j < 4; ++j) fd += w[j] * (a[j] - b[j]) / 2e-6;
      EXPECT_NEAR(dq[k], fd, 1e-6);
    }
  }
}

}  // namespace
