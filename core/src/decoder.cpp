// Decoder: one pass per stage of DESIGN.md §4, each parallel over its own items.
#include "splatcast/core/decoder.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>

#include "splatcast/core/half.h"

namespace splatcast::core {
namespace {

constexpr size_t kGaussianGrain = 4096;
constexpr size_t kMaxBlendshapeRow = 64 * 4;  // B ≤ 64 (the loader refuses more) times 4 values
constexpr size_t kNodeGrain = 1024;
constexpr size_t kComponentGrain = 16;

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}


// First position in an ascending kept list at or after Gaussian `k`.
size_t kept_cursor(std::span<const uint32_t> index, size_t k) {
  return static_cast<size_t>(std::lower_bound(index.begin(), index.end(), static_cast<uint32_t>(k)) - index.begin());
}

// e^x for the 4-aligned prefix of v covering n values (v must hold that many): 2^k · p(r) with
// k = round(x / ln 2), r = x − k ln 2 (two-part ln 2), p the degree-6 Taylor polynomial (|r| ≤ 0.35,
// truncation ≈ 1e-7 relative). Within ~2 ulp of std::exp; inputs are clamped to [−87, 88].
void exp_in_place(float* v, size_t n) {
#if defined(__SSE2__)
  const __m128 lo = _mm_set1_ps(-87.0f), hi = _mm_set1_ps(88.0f), log2e = _mm_set1_ps(1.44269504088896341f);
  const __m128 ln2_hi = _mm_set1_ps(0.693359375f), ln2_lo = _mm_set1_ps(-2.12194440e-4f);
  const __m128 c2 = _mm_set1_ps(1.0f / 2), c3 = _mm_set1_ps(1.0f / 6), c4 = _mm_set1_ps(1.0f / 24);
  const __m128 c5 = _mm_set1_ps(1.0f / 120), c6 = _mm_set1_ps(1.0f / 720), one = _mm_set1_ps(1.0f);
  for (size_t i = 0; i < n; i += 4) {
    const __m128 x = _mm_min_ps(_mm_max_ps(_mm_load_ps(v + i), lo), hi);
    const __m128i k = _mm_cvtps_epi32(_mm_mul_ps(x, log2e));  // round to nearest
    const __m128 kf = _mm_cvtepi32_ps(k);
    const __m128 r = _mm_sub_ps(_mm_sub_ps(x, _mm_mul_ps(kf, ln2_hi)), _mm_mul_ps(kf, ln2_lo));
    __m128 p = _mm_add_ps(c5, _mm_mul_ps(r, c6));
    p = _mm_add_ps(c4, _mm_mul_ps(r, p));
    p = _mm_add_ps(c3, _mm_mul_ps(r, p));
    p = _mm_add_ps(c2, _mm_mul_ps(r, p));
    p = _mm_add_ps(one, _mm_mul_ps(r, p));
    p = _mm_add_ps(one, _mm_mul_ps(r, p));
    const __m128 scale = _mm_castsi128_ps(_mm_slli_epi32(_mm_add_epi32(k, _mm_set1_epi32(127)), 23));
    _mm_store_ps(v + i, _mm_mul_ps(p, scale));
  }
#else
  for (size_t i = 0; i < n; ++i) v[i] = std::exp(v[i]);
#endif
}

}  // namespace

Decoder::Decoder(const Model& model, ThreadPool* pool)
    : model_(model),
      pool_(pool),
      features_(size_t{model.counts().num_components} * model.counts().feature_size),
      node_delta_(size_t{model.counts().num_nodes} * 4, 0.0f),
      skin_(model.counts().num_joints) {}

void Decoder::decode_features(std::span<const float> pose) {
  const ModelTensors& t = model_.tensors();
  const size_t B = model_.counts().feature_size, H = model_.counts().hidden_size;
  float theta_full[kThetaSize];
  for (size_t i = 0; i < kThetaSize; ++i) theta_full[i] = pose[static_cast<size_t>(kBodyPose) + i];
  run_parallel(pool_, model_.counts().num_components, kComponentGrain, [&](size_t begin, size_t end) {
    float hidden[256];
    float theta[kThetaSize];
    float row[kThetaSize];
    for (size_t c = begin; c < end; ++c) {
      const bool expression = t.uses_expression[c] != 0;
      for (size_t i = 0; i < kThetaSize; ++i) theta[i] = (i < 63 || expression) ? theta_full[i] : 0.0f;
      const uint16_t* w0 = t.mlp_w0.data() + c * H * kThetaSize;
      for (size_t h = 0; h < H; ++h) {
        halves_to_floats(w0 + h * kThetaSize, row, kThetaSize);
        float acc = 0.0f;
        for (size_t i = 0; i < kThetaSize; ++i) acc += row[i] * theta[i];
        hidden[h] = std::max(acc + half_to_float(t.mlp_b0[c * H + h]), 0.0f);
      }
      const uint16_t* w1 = t.mlp_w1.data() + c * B * H;
      for (size_t b = 0; b < B; ++b) {
        float acc = 0.0f;
        for (size_t h = 0; h < H; ++h) acc += half_to_float(w1[b * H + h]) * hidden[h];
        features_[c * B + b] = acc + half_to_float(t.mlp_b1[c * B + b]);
      }
    }
  });
}

void Decoder::decode_nodes() {
  const ModelTensors& t = model_.tensors();
  const size_t B = model_.counts().feature_size;
  run_parallel(pool_, model_.counts().num_nodes, kNodeGrain, [&](size_t begin, size_t end) {
    for (size_t n = begin; n < end; ++n) {
      const float* e = features_.data() + size_t{t.node_component[n]} * B;
      float row[kMaxBlendshapeRow];
      halves_to_floats(t.bs_node.data() + n * B * 3, row, B * 3);
      float d[3] = {0, 0, 0};
      for (size_t b = 0; b < B; ++b) {
        for (size_t a = 0; a < 3; ++a) d[a] += e[b] * row[3 * b + a];
      }
      for (size_t a = 0; a < 3; ++a) node_delta_[4 * n + a] = d[a];
    }
  });
}

// Gaussians are decoded in blocks: a scalar pass gathers each Gaussian's f16 inputs, node and
// blendshape correctives and blended skinning transform into structure-of-arrays scratch, then
// element-wise passes (which the compiler vectorizes) normalise, exponentiate, and build the world
// covariance L R S² Rᵀ Lᵀ and mean, and a last pass scatters them to the cloud.
void Decoder::decode_gaussians(size_t begin, size_t end, GaussianCloud& out) const {
  constexpr size_t kBlock = 32;
  const ModelTensors& t = model_.tensors();
  const size_t B = model_.counts().feature_size;
  size_t cr = kept_cursor(t.bs_rotation_index, begin);
  size_t cs = kept_cursor(t.bs_scale_index, begin);
  size_t cc = kept_cursor(t.bs_color_index, begin);
  alignas(64) float x[3][kBlock], q[4][kBlock], l[9][kBlock], tr[3][kBlock];
  alignas(64) float sc[3][kBlock] = {};  // zeroed: exp_in_place may read the lanes past n
  alignas(64) float mean[3][kBlock], cov[6][kBlock];
  alignas(64) float f_pos[3 * kBlock], f_rot[4 * kBlock], f_ls[3 * kBlock], f_col[3 * kBlock], f_sw[4 * kBlock],
      f_nw[3 * kBlock];
  alignas(64) float f_row[kMaxBlendshapeRow];
  for (size_t base = begin; base < end; base += kBlock) {
    const size_t n = std::min(kBlock, end - base);
    // f16 inputs of the block, converted in bulk (vectorized).
    halves_to_floats(t.position.data() + 3 * base, f_pos, 3 * n);
    halves_to_floats(t.rotation.data() + 4 * base, f_rot, 4 * n);
    halves_to_floats(t.log_scale.data() + 3 * base, f_ls, 3 * n);
    halves_to_floats(t.color.data() + 3 * base, f_col, 3 * n);
    halves_to_floats(t.opacity.data() + base, out.opacity.data() + base, n);
    halves_to_floats(t.skin_weight.data() + 4 * base, f_sw, 4 * n);
    halves_to_floats(t.node_weight.data() + 3 * base, f_nw, 3 * n);
    for (size_t i = 0; i < n; ++i) {
      const size_t k = base + i;
      const float* e = features_.data() + size_t{t.component[k]} * B;
      // Position: x' = x̄ + Σ_j w_kj δx_node
      alignas(16) float dx[4] = {0, 0, 0, 0};
#if defined(__SSE2__)
      {
        // Nodes are padded to four floats: one load each (the same sums as the loop below).
        const float* n0 = node_delta_.data() + size_t{t.node_of(k, 0)} * 4;
        const float* n1 = node_delta_.data() + size_t{t.node_of(k, 1)} * 4;
        const float* n2 = node_delta_.data() + size_t{t.node_of(k, 2)} * 4;
        __m128 acc = _mm_mul_ps(_mm_set1_ps(f_nw[3 * i]), _mm_loadu_ps(n0));
        acc = _mm_add_ps(acc, _mm_mul_ps(_mm_set1_ps(f_nw[3 * i + 1]), _mm_loadu_ps(n1)));
        acc = _mm_add_ps(acc, _mm_mul_ps(_mm_set1_ps(f_nw[3 * i + 2]), _mm_loadu_ps(n2)));
        _mm_store_ps(dx, acc);
      }
#else
      for (size_t j = 0; j < 3; ++j) {
        const float w = f_nw[3 * i + j];
        const float* nd = node_delta_.data() + size_t{t.node_of(k, j)} * 4;
        for (size_t a = 0; a < 3; ++a) dx[a] += w * nd[a];
      }
#endif
      for (size_t a = 0; a < 3; ++a) x[a][i] = f_pos[3 * i + a] + dx[a];
      // Rotation, scale, colour correctives for Gaussians in the kept sets.
      float dq[4] = {0, 0, 0, 0}, ds[3] = {0, 0, 0}, dc[3] = {0, 0, 0};
      if (cr < t.bs_rotation_index.size() && t.bs_rotation_index[cr] == k) {
        halves_to_floats(t.bs_rotation.data() + cr * B * 4, f_row, B * 4);
        for (size_t b = 0; b < B; ++b) {
          for (size_t a = 0; a < 4; ++a) dq[a] += e[b] * f_row[4 * b + a];
        }
        ++cr;
      }
      if (cs < t.bs_scale_index.size() && t.bs_scale_index[cs] == k) {
        halves_to_floats(t.bs_scale.data() + cs * B * 3, f_row, B * 3);
        for (size_t b = 0; b < B; ++b) {
          for (size_t a = 0; a < 3; ++a) ds[a] += e[b] * f_row[3 * b + a];
        }
        ++cs;
      }
      if (cc < t.bs_color_index.size() && t.bs_color_index[cc] == k) {
        halves_to_floats(t.bs_color.data() + cc * B * 3, f_row, B * 3);
        for (size_t b = 0; b < B; ++b) {
          for (size_t a = 0; a < 3; ++a) dc[a] += e[b] * f_row[3 * b + a];
        }
        ++cc;
      }
      for (size_t a = 0; a < 4; ++a) q[a][i] = f_rot[4 * i + a] + dq[a];
      for (size_t a = 0; a < 3; ++a) sc[a][i] = f_ls[3 * i + a] + ds[a];
      for (size_t a = 0; a < 3; ++a) out.color[3 * k + a] = std::max(f_col[3 * i + a] + dc[a], 0.0f);
      // Linear blend skinning: A_k = Σ_m w_km A_joint(km).
      alignas(16) float a[12];
#if defined(__SSE2__)
      // The three rows [L | t] of each A_j are one 4-wide register each (same sums as the loop below).
      __m128 r0 = _mm_setzero_ps(), r1 = _mm_setzero_ps(), r2 = _mm_setzero_ps();
      for (size_t m = 0; m < 4; ++m) {
        const __m128 w = _mm_set1_ps(f_sw[4 * i + m]);
        const float* aj = skin_[t.skin_joint[4 * k + m]].data();
        r0 = _mm_add_ps(r0, _mm_mul_ps(w, _mm_loadu_ps(aj)));
        r1 = _mm_add_ps(r1, _mm_mul_ps(w, _mm_loadu_ps(aj + 4)));
        r2 = _mm_add_ps(r2, _mm_mul_ps(w, _mm_loadu_ps(aj + 8)));
      }
      _mm_store_ps(a, r0);
      _mm_store_ps(a + 4, r1);
      _mm_store_ps(a + 8, r2);
#else
      std::fill_n(a, 12, 0.0f);
      for (size_t m = 0; m < 4; ++m) {
        const float w = f_sw[4 * i + m];
        const Affine34& aj = skin_[t.skin_joint[4 * k + m]];
        for (size_t c = 0; c < 12; ++c) a[c] += w * aj[c];
      }
#endif
      for (size_t r = 0; r < 3; ++r) {
        for (size_t c = 0; c < 3; ++c) l[3 * r + c][i] = a[4 * r + c];
        tr[r][i] = a[4 * r + 3];
      }
    }
    for (size_t i = 0; i < n; ++i) {
      const float n2 = q[0][i] * q[0][i] + q[1][i] * q[1][i] + q[2][i] * q[2][i] + q[3][i] * q[3][i];
      const bool degenerate = n2 < 1e-24f;  // |q| < 1e-12: identity
      const float inv = 1.0f / std::sqrt(degenerate ? 1.0f : n2);
      q[0][i] = degenerate ? 1.0f : q[0][i] * inv;
      for (size_t c = 1; c < 4; ++c) q[c][i] = degenerate ? 0.0f : q[c][i] * inv;
    }
    for (size_t c = 0; c < 3; ++c) exp_in_place(sc[c], n);
    for (size_t i = 0; i < n; ++i) {
      const float w = q[0][i], qx = q[1][i], qy = q[2][i], qz = q[3][i];
      const float r[9] = {1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - w * qz),      2 * (qx * qz + w * qy),
                          2 * (qx * qy + w * qz),      1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - w * qx),
                          2 * (qx * qz - w * qy),      2 * (qy * qz + w * qx),      1 - 2 * (qx * qx + qy * qy)};
      float m[9];  // M = L R diag(s)
      for (size_t rr = 0; rr < 3; ++rr) {
        for (size_t c = 0; c < 3; ++c) {
          m[3 * rr + c] = (l[3 * rr][i] * r[c] + l[3 * rr + 1][i] * r[3 + c] + l[3 * rr + 2][i] * r[6 + c]) * sc[c][i];
        }
      }
      cov[0][i] = m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
      cov[1][i] = m[0] * m[3] + m[1] * m[4] + m[2] * m[5];
      cov[2][i] = m[0] * m[6] + m[1] * m[7] + m[2] * m[8];
      cov[3][i] = m[3] * m[3] + m[4] * m[4] + m[5] * m[5];
      cov[4][i] = m[3] * m[6] + m[4] * m[7] + m[5] * m[8];
      cov[5][i] = m[6] * m[6] + m[7] * m[7] + m[8] * m[8];
      for (size_t rr = 0; rr < 3; ++rr) {
        mean[rr][i] = l[3 * rr][i] * x[0][i] + l[3 * rr + 1][i] * x[1][i] + l[3 * rr + 2][i] * x[2][i] + tr[rr][i];
      }
    }
    float* om = out.mean.data() + 3 * base;
    float* oc = out.cov.data() + 6 * base;
    for (size_t i = 0; i < n; ++i) {
      for (size_t c = 0; c < 3; ++c) om[3 * i + c] = mean[c][i];
      for (size_t c = 0; c < 6; ++c) oc[6 * i + c] = cov[c][i];
    }
  }
}

void Decoder::decode(std::span<const float> pose, GaussianCloud& out, DecodeTimings* timings) {
  const auto start = std::chrono::steady_clock::now();
  out.resize(model_.counts().num_gaussians);
  forward_kinematics(pose, model_.parents(), model_.tensors().joint_rest, skin_);
  decode_features(pose);
  const double features_ms = elapsed_ms(start);
  decode_nodes();
  const double nodes_ms = elapsed_ms(start) - features_ms;
  run_parallel(pool_, model_.counts().num_gaussians, kGaussianGrain,
      [&](size_t begin, size_t end) { decode_gaussians(begin, end, out); });
  if (timings) {
    timings->total_ms = elapsed_ms(start);
    timings->features_ms = features_ms;
    timings->nodes_ms = nodes_ms;
    timings->gaussians_ms = timings->total_ms - features_ms - nodes_ms;
  }
}

}  // namespace splatcast::core
