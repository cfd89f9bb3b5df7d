// The trainer's differentiable rasterizer: the forward pass of DESIGN.md §5 op for op as the CPU
// reference (core::Rasterizer) does it — so a float instance renders the same image — and a
// hand-written backward pass from dL/d(pixel) to world means, covariances, colours and
// opacities. Templated on the scalar: float for training, double for gradient checks.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "splatcast/core/camera.h"
#include "splatcast/core/thread_pool.h"

namespace splatcast::train {

/// World-space Gaussians, as core::GaussianCloud but in scalar T.
template <class T>
struct Cloud {
  std::vector<T> mean;     // [N, 3]
  std::vector<T> cov;      // [N, 6] xx, xy, xz, yy, yz, zz
  std::vector<T> color;    // [N, 3]
  std::vector<T> opacity;  // [N]

  size_t size() const { return opacity.size(); }
  void resize(size_t n) {
    mean.assign(3 * n, T(0));
    cov.assign(6 * n, T(0));
    color.assign(3 * n, T(0));
    opacity.assign(n, T(0));
  }
};

template <class T>
class DiffRasterizer {
 public:
  /// `pool` nullptr runs on the calling thread.
  explicit DiffRasterizer(core::ThreadPool* pool = nullptr) : pool_(pool) {}

  /// Renders `cloud` into `image` ([H, W, 3], unclamped: C + T·background) and keeps what the
  /// backward pass needs.
  void forward(const Cloud<T>& cloud, const core::Camera& camera, const std::array<T, 3>& background, std::vector<T>& image);

  /// Given dL/d(image) of the last forward, adds dL/d(mean, cov, color, opacity) into `grad`
  /// (resized and zeroed first when its size differs from the cloud's).
  void backward(const std::vector<T>& grad_image, Cloud<T>& grad);

  size_t visible() const { return splats_.size(); }

  /// Per projected Gaussian: what forward computed and backward differentiates.
  struct Splat {
    T mean_x, mean_y;
    T conic[3];
    T depth, opacity;
    T color[3];
    T cam[3];        // camera-space mean
    T tm[6];         // T = J R_c (2x3)
    T sigma2d[3];    // Σ' = (A, B, C) with the blur
    T sigma[6];      // the world covariance it was projected from
    bool clamp_x, clamp_y;
    int32_t u0, u1, v0, v1;
    uint32_t index;
  };

 private:
  bool project(const Cloud<T>& cloud, size_t i, Splat& out) const;

  core::ThreadPool* pool_;
  core::Camera camera_;
  std::array<T, 3> background_{};
  size_t num_gaussians_ = 0;
  std::vector<Splat> splats_;             // visible, in blending order (depth, then index)
  std::vector<uint32_t> tile_offsets_;    // [tiles + 1]
  std::vector<uint32_t> tile_lists_;      // indices into splats_
  std::vector<T> final_t_;                // [H, W] transmittance after the last blended splat
  std::vector<uint32_t> last_;            // [H, W] tile-list position after the last one blended
};

extern template class DiffRasterizer<float>;
extern template class DiffRasterizer<double>;

/// Σ = M Mᵀ, M = L R(q) diag(exp(log_s)) (q = (w, x, y, z) used as given; L row-major 3x3 or
/// nullptr for identity): forward into cov[6] and backward from dL/dcov[6] into dq, dlog_s and dL
/// (dl may be nullptr). Accumulates into the outputs.
template <class T>
void covariance_forward(const T q[4], const T log_s[3], const T* l, T cov[6]);
template <class T>
void covariance_backward(const T q[4], const T log_s[3], const T* l, const T dcov[6], T dq[4], T dlog_s[3], T* dl);

/// q / |q| (identity below |q|² < 1e-24, as the decoder) and its backward.
template <class T>
void normalize_quat(const T q[4], T out[4]);
template <class T>
void normalize_quat_backward(const T q[4], const T dout[4], T dq[4]);

}  // namespace splatcast::train
