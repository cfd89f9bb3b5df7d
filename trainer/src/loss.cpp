// L1 and D-SSIM with gradients (see loss.h). SSIM's local moments are separable Gaussian
// filterings; with zero padding the filter is its own adjoint, so the backward filters the
// per-pixel partial derivatives with the same kernel.
#include "splatcast/train/loss.h"

#include <array>
#include <cmath>

namespace splatcast::train {
namespace {

constexpr int kRadius = 5;

std::array<double, 2 * kRadius + 1> kernel() {
  std::array<double, 2 * kRadius + 1> k{};
  double sum = 0;
  for (int i = -kRadius; i <= kRadius; ++i) sum += k[static_cast<size_t>(i + kRadius)] = std::exp(-(i * i) / (2 * 1.5 * 1.5));
  for (double& v : k) v /= sum;
  return k;
}

// Separable "same" filtering of one channel with zero padding.
void blur(const std::vector<double>& in, std::vector<double>& out, int w, int h) {
  static const auto k = kernel();
  std::vector<double> tmp(in.size(), 0.0);
  out.assign(in.size(), 0.0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double acc = 0;
      for (int d = -kRadius; d <= kRadius; ++d) {
        const int xx = x + d;
        if (xx >= 0 && xx < w) acc += k[static_cast<size_t>(d + kRadius)] * in[static_cast<size_t>(y * w + xx)];
      }
      tmp[static_cast<size_t>(y * w + x)] = acc;
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double acc = 0;
      for (int d = -kRadius; d <= kRadius; ++d) {
        const int yy = y + d;
        if (yy >= 0 && yy < h) acc += k[static_cast<size_t>(d + kRadius)] * tmp[static_cast<size_t>(yy * w + x)];
      }
      out[static_cast<size_t>(y * w + x)] = acc;
    }
  }
}

}  // namespace

ImageLoss image_loss(const std::vector<float>& image, const std::vector<float>& target, int width, int height, double lambda_ssim,
                     std::vector<float>* grad) {
  const size_t pixels = static_cast<size_t>(width) * static_cast<size_t>(height);
  const double count = 3.0 * static_cast<double>(pixels);
  ImageLoss out;
  if (grad) grad->assign(3 * pixels, 0.0f);
  for (size_t i = 0; i < 3 * pixels; ++i) {
    const double d = static_cast<double>(image[i]) - static_cast<double>(target[i]);
    out.l1 += std::abs(d);
    out.mse += d * d;
    if (grad) (*grad)[i] = static_cast<float>((1 - lambda_ssim) * (d > 0 ? 1.0 : (d < 0 ? -1.0 : 0.0)) / count);
  }
  out.l1 /= count;
  out.mse /= count;
  double ssim_sum = 0;
  if (lambda_ssim > 0) {
    constexpr double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
    std::vector<double> x(pixels), y(pixels), xx(pixels), yy(pixels), xy(pixels);
    std::vector<double> mx, my, exx, eyy, exy, g1(pixels), g2(pixels), g3(pixels), b1, b2, b3;
    for (int c = 0; c < 3; ++c) {
      for (size_t p = 0; p < pixels; ++p) {
        x[p] = image[3 * p + static_cast<size_t>(c)];
        y[p] = target[3 * p + static_cast<size_t>(c)];
        xx[p] = x[p] * x[p];
        yy[p] = y[p] * y[p];
        xy[p] = x[p] * y[p];
      }
      blur(x, mx, width, height);
      blur(y, my, width, height);
      blur(xx, exx, width, height);
      blur(yy, eyy, width, height);
      blur(xy, exy, width, height);
      for (size_t p = 0; p < pixels; ++p) {
        const double vx = exx[p] - mx[p] * mx[p], vy = eyy[p] - my[p] * my[p], cxy = exy[p] - mx[p] * my[p];
        const double n1 = 2 * mx[p] * my[p] + c1, n2 = 2 * cxy + c2;
        const double d1 = mx[p] * mx[p] + my[p] * my[p] + c1, d2 = vx + vy + c2;
        const double s = n1 * n2 / (d1 * d2);
        ssim_sum += s;
        if (!grad) continue;
        const double ds = -lambda_ssim / count;  // d(λ · (1 − mean S)) / dS_p
        const double ds_dvx = -s / d2, ds_dcxy = 2 * n1 / (d1 * d2);
        const double ds_dmx = 2 * my[p] * n2 / (d1 * d2) - s * 2 * mx[p] / d1 + ds_dvx * (-2 * mx[p]) + ds_dcxy * (-my[p]);
        g1[p] = ds * ds_dmx;
        g2[p] = ds * ds_dvx;
        g3[p] = ds * ds_dcxy;
      }
      if (!grad) continue;
      blur(g1, b1, width, height);
      blur(g2, b2, width, height);
      blur(g3, b3, width, height);
      for (size_t p = 0; p < pixels; ++p) {
        (*grad)[3 * p + static_cast<size_t>(c)] += static_cast<float>(b1[p] + 2 * x[p] * b2[p] + y[p] * b3[p]);
      }
    }
    out.dssim = 1 - ssim_sum / count;
  }
  out.total = (1 - lambda_ssim) * out.l1 + lambda_ssim * out.dssim;
  return out;
}

}  // namespace splatcast::train
