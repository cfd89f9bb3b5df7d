// DESIGN §4 forward on f32 parameters and its backward. Parallel over Gaussians (each writes its
// own parameter gradients); the shared features and node deltas are summed per worker.
#include "splatcast/train/diff_decoder.h"

#include <algorithm>
#include <cmath>

#include "splatcast/core/pose.h"

namespace splatcast::train {

void Params::index_rows() {
  const size_t n = model.num_gaussians();
  auto fill = [&](const std::vector<uint32_t>& kept, std::vector<uint32_t>& rows) {
    rows.assign(n, kNoRow);
    for (size_t r = 0; r < kept.size(); ++r) rows[kept[r]] = static_cast<uint32_t>(r);
  };
  fill(model.bs_rotation_index, row_rotation);
  fill(model.bs_scale_index, row_scale);
  fill(model.bs_color_index, row_color);
}

void blend_skinning(const core::ModelData& model, std::span<const core::Affine34> skin, size_t k, float out[12]) {
  std::fill(out, out + 12, 0.0f);
  for (size_t m = 0; m < 4; ++m) {
    const float w = model.skin_weight[4 * k + m];
    const auto& s = skin[model.skin_joint[4 * k + m]];
    for (size_t i = 0; i < 12; ++i) out[i] += w * s[i];
  }
}

void Grads::zero_like(const Params& p) {
#define SPLATCAST_ZERO(name, group) name.assign(trained(p, p.model.name).size(), 0.0f);
  SPLATCAST_TRAINED_TENSORS(SPLATCAST_ZERO)
#undef SPLATCAST_ZERO
}

void DiffDecoder::forward(const Params& params, std::span<const float> pose, Cloud<float>& cloud) {
  const core::ModelData& m = params.model;
  const size_t n = m.num_gaussians(), G = m.num_components, B = m.feature_size, H = m.hidden_size, Ns = m.num_nodes;
  constexpr size_t kTheta = 73;
  theta_.assign(pose.begin() + core::kBodyPose, pose.begin() + core::kBodyPose + kTheta);
  pre_.assign(G * H, 0.0f);
  features_.assign(G * B, 0.0f);
  core::run_parallel(pool_, G, 8, [&](size_t b, size_t e) {
    std::vector<float> hidden(H);
    for (size_t c = b; c < e; ++c) {
      const bool expression = m.uses_expression[c] != 0;
      for (size_t h = 0; h < H; ++h) {
        const float* row = &m.mlp_w0[(c * H + h) * kTheta];
        float acc = 0;
        for (size_t i = 0; i < kTheta; ++i) acc += row[i] * ((i < 63 || expression) ? theta_[i] : 0.0f);
        pre_[c * H + h] = acc + m.mlp_b0[c * H + h];
        hidden[h] = std::max(pre_[c * H + h], 0.0f);
      }
      for (size_t f = 0; f < B; ++f) {
        float acc = 0;
        for (size_t h = 0; h < H; ++h) acc += m.mlp_w1[(c * B + f) * H + h] * hidden[h];
        features_[c * B + f] = acc + m.mlp_b1[c * B + f];
      }
    }
  });
  node_delta_.assign(Ns * 3, 0.0f);
  core::run_parallel(pool_, Ns, 512, [&](size_t b, size_t e) {
    for (size_t nd = b; nd < e; ++nd) {
      const float* feat = &features_[m.node_component[nd] * B];
      for (size_t f = 0; f < B; ++f) {
        for (int a = 0; a < 3; ++a) node_delta_[3 * nd + static_cast<size_t>(a)] += feat[f] * m.bs_node[(nd * B + f) * 3 + static_cast<size_t>(a)];
      }
    }
  });
  skin_.resize(m.num_joints());
  core::forward_kinematics(pose, m.parents, m.joint_rest, skin_);
  blend_.resize(12 * n);
  x_.resize(3 * n);
  q_raw_.resize(4 * n);
  q_.resize(4 * n);
  log_s_.resize(3 * n);
  c_raw_.resize(3 * n);
  corr_.dq.assign(4 * n, 0.0f);
  corr_.dlog_s.assign(3 * n, 0.0f);
  corr_.dc.assign(3 * n, 0.0f);
  cloud.resize(n);
  core::run_parallel(pool_, n, 2048, [&](size_t b, size_t e) {
    for (size_t k = b; k < e; ++k) {
      const float* feat = &features_[m.component[k] * B];
      float* x = &x_[3 * k];
      for (int a = 0; a < 3; ++a) x[a] = m.position[3 * k + static_cast<size_t>(a)];
      for (int j = 0; j < 3; ++j) {
        const float w = m.node_weight[3 * k + static_cast<size_t>(j)];
        const float* d = &node_delta_[3 * m.node_index[3 * k + static_cast<size_t>(j)]];
        for (int a = 0; a < 3; ++a) x[a] += w * d[a];
      }
      float* dq = &corr_.dq[4 * k];
      float* ds = &corr_.dlog_s[3 * k];
      float* dc = &corr_.dc[3 * k];
      if (const uint32_t r = params.row_rotation[k]; r != Params::kNoRow) {
        for (size_t f = 0; f < B; ++f) {
          for (int a = 0; a < 4; ++a) dq[a] += feat[f] * m.bs_rotation[(r * B + f) * 4 + static_cast<size_t>(a)];
        }
      }
      if (const uint32_t r = params.row_scale[k]; r != Params::kNoRow) {
        for (size_t f = 0; f < B; ++f) {
          for (int a = 0; a < 3; ++a) ds[a] += feat[f] * m.bs_scale[(r * B + f) * 3 + static_cast<size_t>(a)];
        }
      }
      if (const uint32_t r = params.row_color[k]; r != Params::kNoRow) {
        for (size_t f = 0; f < B; ++f) {
          for (int a = 0; a < 3; ++a) dc[a] += feat[f] * m.bs_color[(r * B + f) * 3 + static_cast<size_t>(a)];
        }
      }
      for (int a = 0; a < 4; ++a) q_raw_[4 * k + static_cast<size_t>(a)] = m.rotation[4 * k + static_cast<size_t>(a)] + dq[a];
      normalize_quat(&q_raw_[4 * k], &q_[4 * k]);
      for (int a = 0; a < 3; ++a) {
        log_s_[3 * k + static_cast<size_t>(a)] = m.log_scale[3 * k + static_cast<size_t>(a)] + ds[a];
        c_raw_[3 * k + static_cast<size_t>(a)] = m.color[3 * k + static_cast<size_t>(a)] + dc[a];
        cloud.color[3 * k + static_cast<size_t>(a)] = std::max(c_raw_[3 * k + static_cast<size_t>(a)], 0.0f);
      }
      float* A = &blend_[12 * k];
      blend_skinning(m, skin_, k, A);
      for (int r = 0; r < 3; ++r) cloud.mean[3 * k + static_cast<size_t>(r)] = A[4 * r] * x[0] + A[4 * r + 1] * x[1] + A[4 * r + 2] * x[2] + A[4 * r + 3];
      const float L[9] = {A[0], A[1], A[2], A[4], A[5], A[6], A[8], A[9], A[10]};
      covariance_forward(&q_[4 * k], &log_s_[3 * k], L, &cloud.cov[6 * k]);
      cloud.opacity[k] = 1.0f / (1.0f + std::exp(-params.opacity_logit[k]));
    }
  });
}

void DiffDecoder::backward(const Params& params, const Cloud<float>& dcloud, Grads& grad, const Correctives* dcorr, std::span<float> dskin) {
  const core::ModelData& m = params.model;
  const size_t n = m.num_gaussians(), G = m.num_components, B = m.feature_size, H = m.hidden_size, Ns = m.num_nodes;
  constexpr size_t kTheta = 73;
  const size_t workers = pool_ ? pool_->num_threads() : 1;
  std::vector<std::vector<float>> dfeat(workers, std::vector<float>(G * B, 0.0f));
  std::vector<std::vector<float>> dnode(workers, std::vector<float>(Ns * 3, 0.0f));
  const bool want_skin = !dskin.empty();
  std::vector<std::vector<float>> dsk(want_skin ? workers : 0, std::vector<float>(dskin.size(), 0.0f));
  core::run_parallel(pool_, workers, 1, [&](size_t wb, size_t we) {
    for (size_t w = wb; w < we; ++w) {
      float* df_all = dfeat[w].data();
      float* dn_all = dnode[w].data();
      float* dsk_all = want_skin ? dsk[w].data() : nullptr;
      const size_t begin = n * w / workers, end = n * (w + 1) / workers;
      for (size_t k = begin; k < end; ++k) {
        const float* A = &blend_[12 * k];
        const float L[9] = {A[0], A[1], A[2], A[4], A[5], A[6], A[8], A[9], A[10]};
        const float* dmu = &dcloud.mean[3 * k];
        // μ = L x' + t: dx' = Lᵀ dμ.
        float dx[3];
        for (int a = 0; a < 3; ++a) dx[a] = L[a] * dmu[0] + L[3 + a] * dmu[1] + L[6 + a] * dmu[2];
        float dqn[4] = {0, 0, 0, 0}, dls[3] = {0, 0, 0}, dL[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
        covariance_backward(&q_[4 * k], &log_s_[3 * k], L, &dcloud.cov[6 * k], dqn, dls, want_skin ? dL : static_cast<float*>(nullptr));
        if (want_skin) {
          // μ = A [x'; 1] and Σ through L: dA = [dL + dμ x'ᵀ | dμ], spread over the blended joints.
          const float* x = &x_[3 * k];
          float dA[12];
          for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) dA[4 * r + c] = dL[3 * r + c] + dmu[r] * x[c];
            dA[4 * r + 3] = dmu[r];
          }
          for (size_t i = 0; i < 4; ++i) {
            const float wgt = m.skin_weight[4 * k + i];
            if (wgt == 0.0f) continue;
            float* d = dsk_all + 12 * static_cast<size_t>(m.skin_joint[4 * k + i]);
            for (int a = 0; a < 12; ++a) d[a] += wgt * dA[a];
          }
        }
        float dqr[4] = {0, 0, 0, 0};
        normalize_quat_backward(&q_raw_[4 * k], dqn, dqr);
        float dcol[3];
        for (int a = 0; a < 3; ++a) dcol[a] = c_raw_[3 * k + static_cast<size_t>(a)] > 0 ? dcloud.color[3 * k + static_cast<size_t>(a)] : 0.0f;
        // Extra gradients on the correctives themselves (the stage-1 constraint).
        float ddq[4] = {dqr[0], dqr[1], dqr[2], dqr[3]}, dds[3] = {dls[0], dls[1], dls[2]}, ddc[3] = {dcol[0], dcol[1], dcol[2]};
        if (dcorr) {
          for (int a = 0; a < 4; ++a) ddq[a] += dcorr->dq[4 * k + static_cast<size_t>(a)];
          for (int a = 0; a < 3; ++a) {
            dds[a] += dcorr->dlog_s[3 * k + static_cast<size_t>(a)];
            ddc[a] += dcorr->dc[3 * k + static_cast<size_t>(a)];
          }
        }
        // Base parameters.
        for (int a = 0; a < 3; ++a) {
          grad.position[3 * k + static_cast<size_t>(a)] += dx[a];
          grad.log_scale[3 * k + static_cast<size_t>(a)] += dls[a];
          grad.color[3 * k + static_cast<size_t>(a)] += dcol[a];
        }
        for (int a = 0; a < 4; ++a) grad.rotation[4 * k + static_cast<size_t>(a)] += dqr[a];
        const float o = dcloud.opacity.empty() ? 0.0f : dcloud.opacity[k];
        const float sig = 1.0f / (1.0f + std::exp(-params.opacity_logit[k]));
        grad.opacity[k] += o * sig * (1.0f - sig);
        // Blendshapes: δa = Σ_b e[b] BS[r, b, :].
        const size_t c = m.component[k];
        const float* feat = &features_[c * B];
        float* df = df_all + c * B;
        auto blend = [&](uint32_t r, const std::vector<float>& bs, std::vector<float>& gbs, const float* d, int dims) {
          if (r == Params::kNoRow) return;
          for (size_t f = 0; f < B; ++f) {
            const size_t o2 = (r * B + f) * static_cast<size_t>(dims);
            for (int a = 0; a < dims; ++a) {
              gbs[o2 + static_cast<size_t>(a)] += feat[f] * d[a];
              df[f] += bs[o2 + static_cast<size_t>(a)] * d[a];
            }
          }
        };
        blend(params.row_rotation[k], m.bs_rotation, grad.bs_rotation, ddq, 4);
        blend(params.row_scale[k], m.bs_scale, grad.bs_scale, dds, 3);
        blend(params.row_color[k], m.bs_color, grad.bs_color, ddc, 3);
        // Position corrective from three nodes.
        for (int j = 0; j < 3; ++j) {
          const float nw = m.node_weight[3 * k + static_cast<size_t>(j)];
          float* dn = dn_all + 3 * m.node_index[3 * k + static_cast<size_t>(j)];
          for (int a = 0; a < 3; ++a) dn[a] += nw * dx[a];
        }
      }
    }
  });
  for (size_t w = 1; w < workers; ++w) {
    for (size_t i = 0; i < G * B; ++i) dfeat[0][i] += dfeat[w][i];
    for (size_t i = 0; i < Ns * 3; ++i) dnode[0][i] += dnode[w][i];
  }
  for (size_t w = 0; w < dsk.size(); ++w) {
    for (size_t i = 0; i < dskin.size(); ++i) dskin[i] += dsk[w][i];
  }
  std::vector<float>& df = dfeat[0];
  // Nodes: δx_n = Σ_b e_c(n)[b] BS_node[n, b, :] (serial over nodes: they share features).
  for (size_t nd = 0; nd < Ns; ++nd) {
    const size_t c = m.node_component[nd];
    const float* d = &dnode[0][3 * nd];
    for (size_t f = 0; f < B; ++f) {
      const size_t o = (nd * B + f) * 3;
      for (int a = 0; a < 3; ++a) {
        grad.bs_node[o + static_cast<size_t>(a)] += features_[c * B + f] * d[a];
        df[c * B + f] += m.bs_node[o + static_cast<size_t>(a)] * d[a];
      }
    }
  }
  // MLPs, per component.
  core::run_parallel(pool_, G, 8, [&](size_t b, size_t e) {
    std::vector<float> dh(H);
    for (size_t c = b; c < e; ++c) {
      const bool expression = m.uses_expression[c] != 0;
      std::fill(dh.begin(), dh.end(), 0.0f);
      for (size_t f = 0; f < B; ++f) {
        const float g = df[c * B + f];
        if (g == 0.0f) continue;
        grad.mlp_b1[c * B + f] += g;
        for (size_t h = 0; h < H; ++h) {
          grad.mlp_w1[(c * B + f) * H + h] += g * std::max(pre_[c * H + h], 0.0f);
          dh[h] += g * m.mlp_w1[(c * B + f) * H + h];
        }
      }
      for (size_t h = 0; h < H; ++h) {
        if (!(pre_[c * H + h] > 0.0f) || dh[h] == 0.0f) continue;
        grad.mlp_b0[c * H + h] += dh[h];
        float* row = &grad.mlp_w0[(c * H + h) * kTheta];
        for (size_t i = 0; i < kTheta; ++i) row[i] += dh[h] * ((i < 63 || expression) ? theta_[i] : 0.0f);
      }
    }
  });
}

void pose_gradient(std::span<const float> pose, std::span<const int32_t> parents, std::span<const float> joint_rest,
                   std::span<const float> dskin, std::span<float, kRefinedPoseParams> dpose) {
  const size_t J = std::min<size_t>(parents.size(), dskin.size() / 12);
  std::vector<core::Affine34> skin(parents.size());
  std::vector<core::Mat34d> global(parents.size());
  std::vector<float> p(pose.begin(), pose.end());
  // L(pose) = Σ_j <dskin_j, A_j(pose)>, A_j = [G_L | G_t - G_L J_j] from the double-precision frames.
  auto objective = [&]() {
    core::forward_kinematics(p, parents, joint_rest, skin, global);
    double l = 0;
    for (size_t j = 0; j < J; ++j) {
      const core::Vec3d rest(joint_rest[3 * j], joint_rest[3 * j + 1], joint_rest[3 * j + 2]);
      const core::Vec3d t = global[j].col(3) - global[j].leftCols<3>() * rest;
      const float* d = &dskin[12 * j];
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) l += static_cast<double>(d[4 * r + c]) * global[j](r, c);
        l += static_cast<double>(d[4 * r + 3]) * t(r);
      }
    }
    return l;
  };
  for (size_t i = 0; i < kRefinedPoseParams; ++i) {
    const float keep = p[i];
    const float up = keep + 1e-3f, down = keep - 1e-3f;
    p[i] = up;
    const double lu = objective();
    p[i] = down;
    const double ld = objective();
    p[i] = keep;
    dpose[i] = static_cast<float>((lu - ld) / (static_cast<double>(up) - static_cast<double>(down)));
  }
}

}  // namespace splatcast::train
