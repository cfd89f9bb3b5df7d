// GaussianCloud: world-space Gaussians ready to rasterize (decoder output, or a static PLY scene).
#pragma once

#include <cstddef>
#include <vector>

namespace splatcast::core {

struct GaussianCloud {
  std::vector<float> mean;     // [N, 3] metres, world
  std::vector<float> cov;      // [N, 6] m², world covariance (xx, xy, xz, yy, yz, zz)
  std::vector<float> color;    // [N, 3] linear RGB, >= 0 (not clamped above; the pixel is)
  std::vector<float> opacity;  // [N] in [0, 1]

  size_t size() const { return opacity.size(); }
  void resize(size_t n) {
    mean.resize(3 * n);
    cov.resize(6 * n);
    color.resize(3 * n);
    opacity.resize(n);
  }
  /// Adds `other`'s Gaussians after these (a room's avatars as one scene).
  void append(const GaussianCloud& other) {
    mean.insert(mean.end(), other.mean.begin(), other.mean.end());
    cov.insert(cov.end(), other.cov.begin(), other.cov.end());
    color.insert(color.end(), other.color.begin(), other.color.end());
    opacity.insert(opacity.end(), other.opacity.begin(), other.opacity.end());
  }
};

/// Σ = R(q) diag(s)² R(q)ᵀ for a unit quaternion q = (w, x, y, z) and linear scales s, optionally
/// transformed by a 3x3 linear map L (row-major; nullptr for identity): Σ = L R S² Rᵀ Lᵀ.
/// Writes the six unique entries (xx, xy, xz, yy, yz, zz).
inline void covariance_from_rotation_scale(const float q[4], const float s[3], const float* l, float out[6]) {
  const float w = q[0], x = q[1], y = q[2], z = q[3];
  const float r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                      2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                      2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
  float m[9];  // M = L R diag(s)
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const float lr = l ? l[3 * i] * r[j] + l[3 * i + 1] * r[3 + j] + l[3 * i + 2] * r[6 + j] : r[3 * i + j];
      m[3 * i + j] = lr * s[j];
    }
  }
  auto dot = [&](int a, int b) { return m[3 * a] * m[3 * b] + m[3 * a + 1] * m[3 * b + 1] + m[3 * a + 2] * m[3 * b + 2]; };
  out[0] = dot(0, 0);
  out[1] = dot(0, 1);
  out[2] = dot(0, 2);
  out[3] = dot(1, 1);
  out[4] = dot(1, 2);
  out[5] = dot(2, 2);
}

}  // namespace splatcast::core
