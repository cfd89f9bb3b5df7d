// Differentiable §5 rasterizer: forward as core/src/rasterizer.cpp (same float operations, same
// order), backward by the chain rule through blending, the conic, the 2D covariance, the
// projection Jacobian and the camera transform.
#include "splatcast/train/diff_raster.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "splatcast/core/rasterizer.h"

namespace splatcast::train {
namespace {

constexpr int kTile = core::kTileSize;

// Per splat 2D gradients gathered over pixels: mean_x, mean_y, conic a, b, c, opacity, r, g, b.
constexpr int kAcc = 9;

}  // namespace

template <class T>
bool DiffRasterizer<T>::project(const Cloud<T>& cloud, size_t i, Splat& out) const {
  const core::Camera& camera = camera_;
  const T opacity = cloud.opacity[i];
  if (!(opacity >= T(core::kMinAlpha))) return false;
  T r[9], t[3];
  for (size_t k = 0; k < 9; ++k) r[k] = static_cast<T>(camera.rotation[k]);
  for (size_t k = 0; k < 3; ++k) t[k] = static_cast<T>(camera.translation[k]);
  const T* m = &cloud.mean[3 * i];
  const T x = r[0] * m[0] + r[1] * m[1] + r[2] * m[2] + t[0];
  const T y = r[3] * m[0] + r[4] * m[1] + r[5] * m[2] + t[1];
  const T z = r[6] * m[0] + r[7] * m[1] + r[8] * m[2] + t[2];
  if (!(z >= T(core::kNearPlane))) return false;
  const T fx = static_cast<T>(camera.fx), fy = static_cast<T>(camera.fy);
  const T lim_x = T(core::kFrustumClamp) * T(0.5) * static_cast<T>(camera.width) / fx;
  const T lim_y = T(core::kFrustumClamp) * T(0.5) * static_cast<T>(camera.height) / fy;
  const T rx = x / z, ry = y / z;
  const T tx = std::clamp(rx, -lim_x, lim_x);
  const T ty = std::clamp(ry, -lim_y, lim_y);
  const T j00 = fx / z, j02 = -fx * tx / z, j11 = fy / z, j12 = -fy * ty / z;
  for (int c = 0; c < 3; ++c) {
    out.tm[c] = j00 * r[c] + j02 * r[6 + c];
    out.tm[3 + c] = j11 * r[3 + c] + j12 * r[6 + c];
  }
  const T* s = &cloud.cov[6 * i];
  const T sigma[9] = {s[0], s[1], s[2], s[1], s[3], s[4], s[2], s[4], s[5]};
  T ts[6];
  for (int row = 0; row < 2; ++row) {
    for (int c = 0; c < 3; ++c) {
      ts[3 * row + c] = out.tm[3 * row] * sigma[c] + out.tm[3 * row + 1] * sigma[3 + c] + out.tm[3 * row + 2] * sigma[6 + c];
    }
  }
  const T* tm = out.tm;
  const T a = ts[0] * tm[0] + ts[1] * tm[1] + ts[2] * tm[2] + T(core::kCovarianceBlur);
  const T b = ts[0] * tm[3] + ts[1] * tm[4] + ts[2] * tm[5];
  const T c = ts[3] * tm[3] + ts[4] * tm[4] + ts[5] * tm[5] + T(core::kCovarianceBlur);
  const T det = a * c - b * b;
  if (!(det > T(0))) return false;
  const T mid = T(0.5) * (a + c);
  const T lambda_max = mid + std::sqrt(std::max(mid * mid - det, T(0)));
  const T radius = std::ceil(T(3) * std::sqrt(lambda_max));
  const T mx = fx * x / z + static_cast<T>(camera.cx);
  const T my = fy * y / z + static_cast<T>(camera.cy);
  const T fu0 = std::ceil(mx - radius - T(0.5)), fu1 = std::floor(mx + radius - T(0.5));
  const T fv0 = std::ceil(my - radius - T(0.5)), fv1 = std::floor(my + radius - T(0.5));
  if (!(fu1 >= T(0) && fv1 >= T(0) && fu0 <= static_cast<T>(camera.width - 1) && fv0 <= static_cast<T>(camera.height - 1))) return false;
  out.mean_x = mx;
  out.mean_y = my;
  out.conic[0] = c / det;
  out.conic[1] = -b / det;
  out.conic[2] = a / det;
  out.depth = z;
  out.opacity = opacity;
  for (int k = 0; k < 3; ++k) out.color[k] = cloud.color[3 * i + static_cast<size_t>(k)];
  out.cam[0] = x;
  out.cam[1] = y;
  out.cam[2] = z;
  out.sigma2d[0] = a;
  out.sigma2d[1] = b;
  out.sigma2d[2] = c;
  for (int k = 0; k < 6; ++k) out.sigma[k] = s[k];
  out.clamp_x = tx != rx;
  out.clamp_y = ty != ry;
  out.u0 = static_cast<int32_t>(std::max(fu0, T(0)));
  out.u1 = static_cast<int32_t>(std::min(fu1, static_cast<T>(camera.width - 1)));
  out.v0 = static_cast<int32_t>(std::max(fv0, T(0)));
  out.v1 = static_cast<int32_t>(std::min(fv1, static_cast<T>(camera.height - 1)));
  out.index = static_cast<uint32_t>(i);
  return true;
}

template <class T>
void DiffRasterizer<T>::forward(const Cloud<T>& cloud, const core::Camera& camera, const std::array<T, 3>& background,
                                std::vector<T>& image) {
  camera_ = camera;
  background_ = background;
  num_gaussians_ = cloud.size();
  const size_t n = cloud.size();
  std::vector<Splat> projected(n);
  std::vector<uint8_t> visible(n);
  core::run_parallel(pool_, n, 4096, [&](size_t b, size_t e) {
    for (size_t i = b; i < e; ++i) visible[i] = project(cloud, i, projected[i]) ? 1 : 0;
  });
  splats_.clear();
  for (size_t i = 0; i < n; ++i) {
    if (visible[i]) splats_.push_back(projected[i]);
  }
  // Blending order: camera depth, ties by index (already ascending, so a stable sort keeps them).
  std::stable_sort(splats_.begin(), splats_.end(), [](const Splat& a, const Splat& b) { return a.depth < b.depth; });

  const int tiles_x = (camera.width + kTile - 1) / kTile, tiles_y = (camera.height + kTile - 1) / kTile;
  const size_t num_tiles = static_cast<size_t>(tiles_x) * static_cast<size_t>(tiles_y);
  tile_offsets_.assign(num_tiles + 1, 0);
  for (const Splat& sp : splats_) {
    for (int ty = sp.v0 / kTile; ty <= sp.v1 / kTile; ++ty) {
      for (int tx = sp.u0 / kTile; tx <= sp.u1 / kTile; ++tx) ++tile_offsets_[static_cast<size_t>(ty * tiles_x + tx) + 1];
    }
  }
  for (size_t t = 0; t < num_tiles; ++t) tile_offsets_[t + 1] += tile_offsets_[t];
  tile_lists_.resize(tile_offsets_[num_tiles]);
  std::vector<uint32_t> fill(tile_offsets_.begin(), tile_offsets_.end() - 1);
  for (size_t s = 0; s < splats_.size(); ++s) {
    const Splat& sp = splats_[s];
    for (int ty = sp.v0 / kTile; ty <= sp.v1 / kTile; ++ty) {
      for (int tx = sp.u0 / kTile; tx <= sp.u1 / kTile; ++tx) tile_lists_[fill[static_cast<size_t>(ty * tiles_x + tx)]++] = static_cast<uint32_t>(s);
    }
  }
  const size_t pixels = static_cast<size_t>(camera.width) * static_cast<size_t>(camera.height);
  image.assign(3 * pixels, T(0));
  final_t_.assign(pixels, T(1));
  last_.assign(pixels, 0);
  core::run_parallel(pool_, num_tiles, 1, [&](size_t begin, size_t end) {
    for (size_t tile = begin; tile < end; ++tile) {
      const int tx = static_cast<int>(tile % static_cast<size_t>(tiles_x)), ty = static_cast<int>(tile / static_cast<size_t>(tiles_x));
      const uint32_t* list = tile_lists_.data() + tile_offsets_[tile];
      const uint32_t count = tile_offsets_[tile + 1] - tile_offsets_[tile];
      for (int v = ty * kTile; v < std::min(camera.height, (ty + 1) * kTile); ++v) {
        for (int u = tx * kTile; u < std::min(camera.width, (tx + 1) * kTile); ++u) {
          const T px = static_cast<T>(u) + T(0.5), py = static_cast<T>(v) + T(0.5);
          T cr = 0, cg = 0, cb = 0, transmittance = 1;
          uint32_t g = 0;
          for (; g < count; ++g) {
            const Splat& sp = splats_[list[g]];
            if (u < sp.u0 || u > sp.u1 || v < sp.v0 || v > sp.v1) continue;
            const T dx = px - sp.mean_x, dy = py - sp.mean_y;
            const T power = T(-0.5) * (sp.conic[0] * dx * dx + sp.conic[2] * dy * dy) - sp.conic[1] * dx * dy;
            const T alpha = std::min(T(core::kMaxAlpha), sp.opacity * std::exp(power));
            if (alpha < T(core::kMinAlpha)) continue;
            const T next = transmittance * (T(1) - alpha);
            if (next < T(core::kMinTransmittance)) break;
            const T weight = transmittance * alpha;
            cr += weight * sp.color[0];
            cg += weight * sp.color[1];
            cb += weight * sp.color[2];
            transmittance = next;
          }
          const size_t p = static_cast<size_t>(v) * static_cast<size_t>(camera.width) + static_cast<size_t>(u);
          image[3 * p] = cr + transmittance * background[0];
          image[3 * p + 1] = cg + transmittance * background[1];
          image[3 * p + 2] = cb + transmittance * background[2];
          final_t_[p] = transmittance;
          last_[p] = g;
        }
      }
    }
  });
}

template <class T>
void DiffRasterizer<T>::backward(const std::vector<T>& grad_image, Cloud<T>& grad) {
  const core::Camera& camera = camera_;
  if (grad.size() != num_gaussians_) grad.resize(num_gaussians_);
  const int tiles_x = (camera.width + kTile - 1) / kTile, tiles_y = (camera.height + kTile - 1) / kTile;
  const size_t num_tiles = static_cast<size_t>(tiles_x) * static_cast<size_t>(tiles_y);
  // Pixels are independent; splats are shared: each worker sums into its own accumulator.
  const size_t workers = pool_ ? pool_->num_threads() : 1;
  std::vector<std::vector<T>> acc(workers, std::vector<T>(kAcc * splats_.size(), T(0)));
  core::run_parallel(pool_, workers, 1, [&](size_t wb, size_t we) {
    for (size_t w = wb; w < we; ++w) {
      T* a = acc[w].data();
      for (size_t tile = w; tile < num_tiles; tile += workers) {
        const int tx = static_cast<int>(tile % static_cast<size_t>(tiles_x)), ty = static_cast<int>(tile / static_cast<size_t>(tiles_x));
        const uint32_t* list = tile_lists_.data() + tile_offsets_[tile];
        for (int v = ty * kTile; v < std::min(camera.height, (ty + 1) * kTile); ++v) {
          for (int u = tx * kTile; u < std::min(camera.width, (tx + 1) * kTile); ++u) {
            const size_t p = static_cast<size_t>(v) * static_cast<size_t>(camera.width) + static_cast<size_t>(u);
            const T g[3] = {grad_image[3 * p], grad_image[3 * p + 1], grad_image[3 * p + 2]};
            if (g[0] == T(0) && g[1] == T(0) && g[2] == T(0)) continue;
            const T px = static_cast<T>(u) + T(0.5), py = static_cast<T>(v) + T(0.5);
            T transmittance = final_t_[p];
            // S = what lies behind the current splat: later splats' colour plus the background.
            T behind[3] = {transmittance * background_[0], transmittance * background_[1], transmittance * background_[2]};
            for (uint32_t k = last_[p]; k-- > 0;) {
              const uint32_t s = list[k];
              const Splat& sp = splats_[s];
              if (u < sp.u0 || u > sp.u1 || v < sp.v0 || v > sp.v1) continue;
              const T dx = px - sp.mean_x, dy = py - sp.mean_y;
              const T power = T(-0.5) * (sp.conic[0] * dx * dx + sp.conic[2] * dy * dy) - sp.conic[1] * dx * dy;
              const T gauss = std::exp(power);
              const T raw = sp.opacity * gauss;
              const T alpha = std::min(T(core::kMaxAlpha), raw);
              if (alpha < T(core::kMinAlpha)) continue;
              const T t_i = transmittance / (T(1) - alpha);  // transmittance in front of this splat
              const T weight = t_i * alpha;
              T d_alpha = 0;
              T* as = a + kAcc * s;
              for (int ch = 0; ch < 3; ++ch) {
                as[6 + ch] += g[ch] * weight;
                d_alpha += g[ch] * (t_i * sp.color[ch] - behind[ch] / (T(1) - alpha));
                behind[ch] += weight * sp.color[ch];
              }
              transmittance = t_i;
              if (raw >= T(core::kMaxAlpha)) continue;  // clamped: α does not move with o or the falloff
              as[5] += d_alpha * gauss;
              const T d_power = d_alpha * raw;
              as[0] += d_power * (sp.conic[0] * dx + sp.conic[1] * dy);
              as[1] += d_power * (sp.conic[1] * dx + sp.conic[2] * dy);
              as[2] += d_power * T(-0.5) * dx * dx;
              as[3] += d_power * -dx * dy;
              as[4] += d_power * T(-0.5) * dy * dy;
            }
          }
        }
      }
    }
  });
  for (size_t w = 1; w < workers; ++w) {
    for (size_t k = 0; k < acc[0].size(); ++k) acc[0][k] += acc[w][k];
  }
  // 2D → 3D, per splat (each splat is one Gaussian: no races).
  T r[9];
  for (size_t k = 0; k < 9; ++k) r[k] = static_cast<T>(camera.rotation[k]);
  const T fx = static_cast<T>(camera.fx), fy = static_cast<T>(camera.fy);
  core::run_parallel(pool_, splats_.size(), 2048, [&](size_t b, size_t e) {
    for (size_t s = b; s < e; ++s) {
      const Splat& sp = splats_[s];
      const T* as = acc[0].data() + kAcc * s;
      const size_t i = sp.index;
      for (int ch = 0; ch < 3; ++ch) grad.color[3 * i + static_cast<size_t>(ch)] += as[6 + ch];
      grad.opacity[i] += as[5];
      // Conic K = Σ'⁻¹: dL/dΣ' = −K G K with G the symmetric gradient of K (b counted twice).
      const T ka = sp.conic[0], kb = sp.conic[1], kc = sp.conic[2];
      const T ga = as[2], gb = as[3] * T(0.5), gc = as[4];
      // K G
      const T m00 = ka * ga + kb * gb, m01 = ka * gb + kb * gc, m10 = kb * ga + kc * gb, m11 = kb * gb + kc * gc;
      // −(K G) K
      const T dA = -(m00 * ka + m01 * kb);
      const T dB = -(m00 * kb + m01 * kc) - (m10 * ka + m11 * kb);  // B appears at (0,1) and (1,0)
      const T dC = -(m10 * kb + m11 * kc);
      const T* t0 = sp.tm;
      const T* t1 = sp.tm + 3;
      // Σ (full) from the cloud is not stored: recompute Σ T0, Σ T1 from the gradient needs Σ.
      // dL/dΣ_ij = dA T0i T0j + dB T0i T1j + dC T1i T1j (full 3x3); unique entries sum (i,j), (j,i).
      T* gcov = &grad.cov[6 * i];
      auto full = [&](int p, int q) { return dA * t0[p] * t0[q] + dB * t0[p] * t1[q] + dC * t1[p] * t1[q]; };
      gcov[0] += full(0, 0);
      gcov[1] += full(0, 1) + full(1, 0);
      gcov[2] += full(0, 2) + full(2, 0);
      gcov[3] += full(1, 1);
      gcov[4] += full(1, 2) + full(2, 1);
      gcov[5] += full(2, 2);
      // dL/dT rows: A = T0 Σ T0ᵀ, B = T0 Σ T1ᵀ, C = T1 Σ T1ᵀ.
      const T* c6 = sp.sigma;
      const T sig[9] = {c6[0], c6[1], c6[2], c6[1], c6[3], c6[4], c6[2], c6[4], c6[5]};
      T st0[3], st1[3];
      for (int p = 0; p < 3; ++p) {
        st0[p] = sig[3 * p] * t0[0] + sig[3 * p + 1] * t0[1] + sig[3 * p + 2] * t0[2];
        st1[p] = sig[3 * p] * t1[0] + sig[3 * p + 1] * t1[1] + sig[3 * p + 2] * t1[2];
      }
      T gt0[3], gt1[3];
      for (int p = 0; p < 3; ++p) {
        gt0[p] = T(2) * dA * st0[p] + dB * st1[p];
        gt1[p] = dB * st0[p] + T(2) * dC * st1[p];
      }
      // T0 = j00 R0 + j02 R2, T1 = j11 R1 + j12 R2.
      const T gj00 = gt0[0] * r[0] + gt0[1] * r[1] + gt0[2] * r[2];
      const T gj02 = gt0[0] * r[6] + gt0[1] * r[7] + gt0[2] * r[8];
      const T gj11 = gt1[0] * r[3] + gt1[1] * r[4] + gt1[2] * r[5];
      const T gj12 = gt1[0] * r[6] + gt1[1] * r[7] + gt1[2] * r[8];
      const T x = sp.cam[0], y = sp.cam[1], z = sp.cam[2];
      const T lim_x = T(core::kFrustumClamp) * T(0.5) * static_cast<T>(camera.width) / fx;
      const T lim_y = T(core::kFrustumClamp) * T(0.5) * static_cast<T>(camera.height) / fy;
      const T tx = std::clamp(x / z, -lim_x, lim_x), ty = std::clamp(y / z, -lim_y, lim_y);
      const T z2 = z * z;
      T gx = 0, gy = 0, gz = 0;
      gz += gj00 * (-fx / z2) + gj11 * (-fy / z2);
      const T gtx = gj02 * (-fx / z), gty = gj12 * (-fy / z);
      gz += gj02 * (fx * tx / z2) + gj12 * (fy * ty / z2);
      if (!sp.clamp_x) {
        gx += gtx / z;
        gz += gtx * (-x / z2);
      }
      if (!sp.clamp_y) {
        gy += gty / z;
        gz += gty * (-y / z2);
      }
      // The projected mean: mx = fx x / z + cx, my = fy y / z + cy.
      gx += as[0] * fx / z;
      gy += as[1] * fy / z;
      gz += as[0] * (-fx * x / z2) + as[1] * (-fy * y / z2);
      // Camera: p = R μ + t, so dμ = Rᵀ dp.
      T* gm = &grad.mean[3 * i];
      gm[0] += r[0] * gx + r[3] * gy + r[6] * gz;
      gm[1] += r[1] * gx + r[4] * gy + r[7] * gz;
      gm[2] += r[2] * gx + r[5] * gy + r[8] * gz;
    }
  });
}

template class DiffRasterizer<float>;
template class DiffRasterizer<double>;

}  // namespace splatcast::train
