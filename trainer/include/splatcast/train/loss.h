// Image losses of DESIGN.md §8 with their gradients: L1 and D-SSIM (1 − SSIM, 11×11 Gaussian
// window, σ 1.5, K1 0.01, K2 0.03, zero padding), per channel, averaged over pixels.
#pragma once

#include <vector>

namespace splatcast::train {

struct ImageLoss {
  double l1 = 0, dssim = 0, total = 0, mse = 0;
};

/// Loss of `image` against `target` (both [H, W, 3]); writes dL/dimage into `grad` (sized) when
/// non-null. total = (1 − λ) L1 + λ D-SSIM.
ImageLoss image_loss(const std::vector<float>& image, const std::vector<float>& target, int width, int height, double lambda_ssim,
                     std::vector<float>* grad);

}  // namespace splatcast::train
