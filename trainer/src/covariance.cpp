// Σ = L R(q) diag(exp(log_s))² R(q)ᵀ Lᵀ and its backward, and quaternion normalisation (DESIGN
// §4 step 3 and 5), in the arithmetic order of core::covariance_from_rotation_scale.
#include <cmath>

#include "splatcast/train/diff_raster.h"

namespace splatcast::train {
namespace {

template <class T>
void rotation_of(const T q[4], T r[9]) {
  const T w = q[0], x = q[1], y = q[2], z = q[3];
  r[0] = 1 - 2 * (y * y + z * z);
  r[1] = 2 * (x * y - w * z);
  r[2] = 2 * (x * z + w * y);
  r[3] = 2 * (x * y + w * z);
  r[4] = 1 - 2 * (x * x + z * z);
  r[5] = 2 * (y * z - w * x);
  r[6] = 2 * (x * z - w * y);
  r[7] = 2 * (y * z + w * x);
  r[8] = 1 - 2 * (x * x + y * y);
}

// N = L R (or R), M = N diag(s).
template <class T>
void m_of(const T q[4], const T log_s[3], const T* l, T r[9], T n[9], T s[3], T m[9]) {
  rotation_of(q, r);
  for (int j = 0; j < 3; ++j) s[j] = std::exp(log_s[j]);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      n[3 * i + j] = l ? l[3 * i] * r[j] + l[3 * i + 1] * r[3 + j] + l[3 * i + 2] * r[6 + j] : r[3 * i + j];
      m[3 * i + j] = n[3 * i + j] * s[j];
    }
  }
}

}  // namespace

template <class T>
void covariance_forward(const T q[4], const T log_s[3], const T* l, T cov[6]) {
  T r[9], n[9], s[3], m[9];
  m_of(q, log_s, l, r, n, s, m);
  auto dot = [&](int a, int b) { return m[3 * a] * m[3 * b] + m[3 * a + 1] * m[3 * b + 1] + m[3 * a + 2] * m[3 * b + 2]; };
  cov[0] = dot(0, 0);
  cov[1] = dot(0, 1);
  cov[2] = dot(0, 2);
  cov[3] = dot(1, 1);
  cov[4] = dot(1, 2);
  cov[5] = dot(2, 2);
}

template <class T>
void covariance_backward(const T q[4], const T log_s[3], const T* l, const T dcov[6], T dq[4], T dlog_s[3], T* dl) {
  T r[9], n[9], s[3], m[9];
  m_of(q, log_s, l, r, n, s, m);
  // Full symmetric gradient of Σ (each off-diagonal unique entry stands for two).
  const T g[9] = {dcov[0], dcov[1] / 2, dcov[2] / 2, dcov[1] / 2, dcov[3], dcov[4] / 2, dcov[2] / 2, dcov[4] / 2, dcov[5]};
  // Σ = M Mᵀ: dM = (G + Gᵀ) M = 2 G M.
  T dm[9];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) dm[3 * i + j] = 2 * (g[3 * i] * m[j] + g[3 * i + 1] * m[3 + j] + g[3 * i + 2] * m[6 + j]);
  }
  T dn[9];
  for (int j = 0; j < 3; ++j) {
    T ds = 0;
    for (int i = 0; i < 3; ++i) {
      ds += dm[3 * i + j] * n[3 * i + j];
      dn[3 * i + j] = dm[3 * i + j] * s[j];
    }
    dlog_s[j] += ds * s[j];
  }
  T dr[9];
  if (l) {
    // N = L R: dR = Lᵀ dN, dL = dN Rᵀ.
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        dr[3 * i + j] = l[i] * dn[j] + l[3 + i] * dn[3 + j] + l[6 + i] * dn[6 + j];
        if (dl) dl[3 * i + j] += dn[3 * i] * r[3 * j] + dn[3 * i + 1] * r[3 * j + 1] + dn[3 * i + 2] * r[3 * j + 2];
      }
    }
  } else {
    for (int k = 0; k < 9; ++k) dr[k] = dn[k];
  }
  const T w = q[0], x = q[1], y = q[2], z = q[3];
  dq[0] += 2 * (-z * dr[1] + y * dr[2] + z * dr[3] - x * dr[5] - y * dr[6] + x * dr[7]);
  dq[1] += 2 * (y * dr[1] + z * dr[2] + y * dr[3] - 2 * x * dr[4] - w * dr[5] + z * dr[6] + w * dr[7] - 2 * x * dr[8]);
  dq[2] += 2 * (-2 * y * dr[0] + x * dr[1] + w * dr[2] + x * dr[3] + z * dr[5] - w * dr[6] + z * dr[7] - 2 * y * dr[8]);
  dq[3] += 2 * (-2 * z * dr[0] - w * dr[1] + x * dr[2] + w * dr[3] - 2 * z * dr[4] + y * dr[5] + x * dr[6] + y * dr[7]);
}

template <class T>
void normalize_quat(const T q[4], T out[4]) {
  const T n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  if (n2 < T(1e-24)) {
    out[0] = 1;
    out[1] = out[2] = out[3] = 0;
    return;
  }
  const T inv = T(1) / std::sqrt(n2);
  for (int k = 0; k < 4; ++k) out[k] = q[k] * inv;
}

template <class T>
void normalize_quat_backward(const T q[4], const T dout[4], T dq[4]) {
  const T n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  if (n2 < T(1e-24)) return;
  const T inv = T(1) / std::sqrt(n2);
  T u[4], d = 0;
  for (int k = 0; k < 4; ++k) {
    u[k] = q[k] * inv;
    d += u[k] * dout[k];
  }
  for (int k = 0; k < 4; ++k) dq[k] += (dout[k] - u[k] * d) * inv;
}

#define SPLATCAST_INSTANTIATE(T)                                                                            \
  template void covariance_forward<T>(const T[4], const T[3], const T*, T[6]);                              \
  template void covariance_backward<T>(const T[4], const T[3], const T*, const T[6], T[4], T[3], T*);      \
  template void normalize_quat<T>(const T[4], T[4]);                                                        \
  template void normalize_quat_backward<T>(const T[4], const T[4], T[4]);
SPLATCAST_INSTANTIATE(float)
SPLATCAST_INSTANTIATE(double)
#undef SPLATCAST_INSTANTIATE

}  // namespace splatcast::train
