// Decoder: one pass per stage of DESIGN.md §4, each parallel over its own items.
#include "splatcast/core/decoder.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "splatcast/core/half.h"

namespace splatcast::core {
namespace {

constexpr size_t kGaussianGrain = 4096;
constexpr size_t kNodeGrain = 1024;
constexpr size_t kComponentGrain = 16;

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

void run(ThreadPool* pool, size_t count, size_t grain, const std::function<void(size_t, size_t)>& fn) {
  if (pool) {
    pool->parallel_for(count, grain, fn);
  } else {
    fn(0, count);
  }
}

// First position in an ascending kept list at or after Gaussian `k`.
size_t kept_cursor(std::span<const uint32_t> index, size_t k) {
  return static_cast<size_t>(std::lower_bound(index.begin(), index.end(), static_cast<uint32_t>(k)) - index.begin());
}

}  // namespace

Decoder::Decoder(const Model& model, ThreadPool* pool)
    : model_(model),
      pool_(pool),
      features_(size_t{model.counts().num_components} * model.counts().feature_size),
      node_delta_(size_t{model.counts().num_nodes} * 3),
      skin_(model.counts().num_joints) {}

void Decoder::decode_features(std::span<const float> pose) {
  const ModelTensors& t = model_.tensors();
  const size_t B = model_.counts().feature_size, H = model_.counts().hidden_size;
  float theta_full[kThetaSize];
  for (size_t i = 0; i < kThetaSize; ++i) theta_full[i] = pose[static_cast<size_t>(kBodyPose) + i];
  run(pool_, model_.counts().num_components, kComponentGrain, [&](size_t begin, size_t end) {
    float hidden[256];
    float theta[kThetaSize];
    for (size_t c = begin; c < end; ++c) {
      const bool expression = t.uses_expression[c] != 0;
      for (size_t i = 0; i < kThetaSize; ++i) theta[i] = (i < 63 || expression) ? theta_full[i] : 0.0f;
      const uint16_t* w0 = t.mlp_w0.data() + c * H * kThetaSize;
      for (size_t h = 0; h < H; ++h) {
        float acc = 0.0f;
        for (size_t i = 0; i < kThetaSize; ++i) acc += half_to_float(w0[h * kThetaSize + i]) * theta[i];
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
  run(pool_, model_.counts().num_nodes, kNodeGrain, [&](size_t begin, size_t end) {
    for (size_t n = begin; n < end; ++n) {
      const float* e = features_.data() + size_t{t.node_component[n]} * B;
      const uint16_t* row = t.bs_node.data() + n * B * 3;
      float d[3] = {0, 0, 0};
      for (size_t b = 0; b < B; ++b) {
        for (size_t a = 0; a < 3; ++a) d[a] += e[b] * half_to_float(row[3 * b + a]);
      }
      for (size_t a = 0; a < 3; ++a) node_delta_[3 * n + a] = d[a];
    }
  });
}

void Decoder::decode_gaussians(size_t begin, size_t end, GaussianCloud& out) const {
  const ModelTensors& t = model_.tensors();
  const size_t B = model_.counts().feature_size;
  size_t cr = kept_cursor(t.bs_rotation_index, begin);
  size_t cs = kept_cursor(t.bs_scale_index, begin);
  size_t cc = kept_cursor(t.bs_color_index, begin);
  for (size_t k = begin; k < end; ++k) {
    const float* e = features_.data() + size_t{t.component[k]} * B;

    // Position: x' = x̄ + Σ_j w_kj δx_node
    float dx[3] = {0, 0, 0};
    for (size_t j = 0; j < 3; ++j) {
      const float w = half_to_float(t.node_weight[3 * k + j]);
      const float* nd = node_delta_.data() + size_t{t.node_of(k, j)} * 3;
      for (size_t a = 0; a < 3; ++a) dx[a] += w * nd[a];
    }
    float x[3];
    for (size_t a = 0; a < 3; ++a) x[a] = half_to_float(t.position[3 * k + a]) + dx[a];

    // Rotation, scale, colour correctives for Gaussians in the kept sets.
    float dq[4] = {0, 0, 0, 0}, ds[3] = {0, 0, 0}, dc[3] = {0, 0, 0};
    if (cr < t.bs_rotation_index.size() && t.bs_rotation_index[cr] == k) {
      const uint16_t* row = t.bs_rotation.data() + cr * B * 4;
      for (size_t b = 0; b < B; ++b) {
        for (size_t a = 0; a < 4; ++a) dq[a] += e[b] * half_to_float(row[4 * b + a]);
      }
      ++cr;
    }
    if (cs < t.bs_scale_index.size() && t.bs_scale_index[cs] == k) {
      const uint16_t* row = t.bs_scale.data() + cs * B * 3;
      for (size_t b = 0; b < B; ++b) {
        for (size_t a = 0; a < 3; ++a) ds[a] += e[b] * half_to_float(row[3 * b + a]);
      }
      ++cs;
    }
    if (cc < t.bs_color_index.size() && t.bs_color_index[cc] == k) {
      const uint16_t* row = t.bs_color.data() + cc * B * 3;
      for (size_t b = 0; b < B; ++b) {
        for (size_t a = 0; a < 3; ++a) dc[a] += e[b] * half_to_float(row[3 * b + a]);
      }
      ++cc;
    }
    float q[4];
    for (size_t a = 0; a < 4; ++a) q[a] = half_to_float(t.rotation[4 * k + a]) + dq[a];
    const float qn = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (qn < 1e-12f) {
      q[0] = 1;
      q[1] = q[2] = q[3] = 0;
    } else {
      for (float& v : q) v /= qn;
    }
    float s[3];
    for (size_t a = 0; a < 3; ++a) s[a] = std::exp(half_to_float(t.log_scale[3 * k + a]) + ds[a]);
    for (size_t a = 0; a < 3; ++a) out.color[3 * k + a] = std::max(half_to_float(t.color[3 * k + a]) + dc[a], 0.0f);
    out.opacity[k] = half_to_float(t.opacity[k]);

    // Linear blend skinning: A_k = Σ_m w_km A_joint(km).
    float a[12] = {0};
    for (size_t m = 0; m < 4; ++m) {
      const float w = half_to_float(t.skin_weight[4 * k + m]);
      const Affine34& aj = skin_[t.skin_joint[4 * k + m]];
      for (size_t i = 0; i < 12; ++i) a[i] += w * aj[i];
    }
    for (size_t r = 0; r < 3; ++r) {
      out.mean[3 * k + r] = a[4 * r] * x[0] + a[4 * r + 1] * x[1] + a[4 * r + 2] * x[2] + a[4 * r + 3];
    }
    const float l[9] = {a[0], a[1], a[2], a[4], a[5], a[6], a[8], a[9], a[10]};
    covariance_from_rotation_scale(q, s, l, &out.cov[6 * k]);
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
  run(pool_, model_.counts().num_gaussians, kGaussianGrain,
      [&](size_t begin, size_t end) { decode_gaussians(begin, end, out); });
  if (timings) {
    timings->total_ms = elapsed_ms(start);
    timings->features_ms = features_ms;
    timings->nodes_ms = nodes_ms;
    timings->gaussians_ms = timings->total_ms - features_ms - nodes_ms;
  }
}

}  // namespace splatcast::core
