// The reference decoder (DESIGN.md §4) against an independent double-precision evaluation of the
// equations, its pruned/dense equivalence, determinism and output ranges.
#include <gtest/gtest.h>

#include <cmath>

#include "core/test_support.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/skeleton.h"

namespace splatcast::core {
namespace {

PoseParams test_pose() {
  auto seq = procedural_motion("walk", 1.0, 30.0);
  PoseParams p = seq->frames[7];
  p[0] = 0.3f, p[2] = -0.2f;
  p[kExpression] = 0.8f;
  p[kExpression + 3] = -0.5f;
  return p;
}

// Straight from the equations, in double, for Gaussian k.
struct Reference {
  std::array<double, 3> mean;
  std::array<double, 6> cov;
  std::array<double, 3> color;
};

Reference reference_gaussian(const ModelData& m, const PoseParams& pose, size_t k) {
  const size_t B = m.feature_size, H = m.hidden_size;
  auto features = [&](size_t c) {
    std::vector<double> e(B);
    std::vector<double> hidden(H);
    for (size_t h = 0; h < H; ++h) {
      double acc = m.mlp_b0[c * H + h];
      for (size_t i = 0; i < kThetaSize; ++i) {
        const double theta = i < 63 ? pose[6 + i] : (m.uses_expression[c] ? pose[6 + i] : 0.0);
        acc += m.mlp_w0[(c * H + h) * kThetaSize + i] * theta;
      }
      hidden[h] = std::max(acc, 0.0);
    }
    for (size_t b = 0; b < B; ++b) {
      double acc = m.mlp_b1[c * B + b];
      for (size_t h = 0; h < H; ++h) acc += m.mlp_w1[(c * B + b) * H + h] * hidden[h];
      e[b] = acc;
    }
    return e;
  };
  auto row_delta = [&](const std::vector<uint32_t>& index, const std::vector<float>& rows, size_t width,
                       const std::vector<double>& e) {
    std::vector<double> d(width, 0.0);
    const auto it = std::lower_bound(index.begin(), index.end(), static_cast<uint32_t>(k));
    if (it == index.end() || *it != k) return d;
    const size_t r = static_cast<size_t>(it - index.begin());
    for (size_t b = 0; b < B; ++b) {
      for (size_t a = 0; a < width; ++a) d[a] += e[b] * rows[(r * B + b) * width + a];
    }
    return d;
  };
  const std::vector<double> e = features(m.component[k]);
  Vec3d x(m.position[3 * k], m.position[3 * k + 1], m.position[3 * k + 2]);
  for (size_t j = 0; j < 3; ++j) {
    const size_t n = m.node_index[3 * k + j];
    const std::vector<double> en = features(m.node_component[n]);
    for (size_t a = 0; a < 3; ++a) {
      double dx = 0;
      for (size_t b = 0; b < B; ++b) dx += en[b] * m.bs_node[(n * B + b) * 3 + a];
      x[static_cast<Eigen::Index>(a)] += m.node_weight[3 * k + j] * dx;
    }
  }
  const auto dq = row_delta(m.bs_rotation_index, m.bs_rotation, 4, e);
  const auto ds = row_delta(m.bs_scale_index, m.bs_scale, 3, e);
  const auto dc = row_delta(m.bs_color_index, m.bs_color, 3, e);
  Eigen::Quaterniond q(m.rotation[4 * k] + dq[0], m.rotation[4 * k + 1] + dq[1], m.rotation[4 * k + 2] + dq[2],
                       m.rotation[4 * k + 3] + dq[3]);
  q.normalize();
  const Vec3d s(std::exp(m.log_scale[3 * k] + ds[0]), std::exp(m.log_scale[3 * k + 1] + ds[1]),
                std::exp(m.log_scale[3 * k + 2] + ds[2]));
  std::vector<Affine34> skin(kNumJoints);
  forward_kinematics(pose, m.parents, m.joint_rest, skin);
  Mat34d a = Mat34d::Zero();
  for (size_t j = 0; j < 4; ++j) {
    const auto& t = skin[m.skin_joint[4 * k + j]];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) a(r, c) += m.skin_weight[4 * k + j] * t[static_cast<size_t>(4 * r + c)];
    }
  }
  const Mat3d l = a.leftCols<3>();
  const Vec3d mu = l * x + a.col(3);
  const Mat3d rs = q.toRotationMatrix() * s.asDiagonal();
  const Mat3d cov = l * rs * rs.transpose() * l.transpose();
  Reference out;
  out.mean = {mu.x(), mu.y(), mu.z()};
  out.cov = {cov(0, 0), cov(0, 1), cov(0, 2), cov(1, 1), cov(1, 2), cov(2, 2)};
  for (size_t c = 0; c < 3; ++c) out.color[c] = std::max(m.color[3 * k + c] + dc[c], 0.0);
  return out;
}

TEST(Decoder, MatchesTheEquationsInDouble) {
  const Model& model = test::small_demo_model();
  const ModelData data = to_model_data(model);
  Decoder decoder(model);
  GaussianCloud cloud;
  const PoseParams pose = test_pose();
  decoder.decode(pose, cloud);
  ASSERT_EQ(cloud.size(), model.counts().num_gaussians);
  size_t kept_checked = 0;
  for (size_t k = 0; k < cloud.size(); k += 37) {
    const Reference r = reference_gaussian(data, pose, k);
    for (size_t a = 0; a < 3; ++a) EXPECT_NEAR(cloud.mean[3 * k + a], r.mean[a], 2e-5) << "mean " << k;
    for (size_t a = 0; a < 6; ++a) EXPECT_NEAR(cloud.cov[6 * k + a], r.cov[a], 1e-6 + 1e-4 * std::fabs(r.cov[a])) << "cov " << k;
    for (size_t a = 0; a < 3; ++a) EXPECT_NEAR(cloud.color[3 * k + a], r.color[a], 2e-5) << "color " << k;
    EXPECT_EQ(cloud.opacity[k], data.opacity[k]);
    kept_checked += std::binary_search(data.bs_color_index.begin(), data.bs_color_index.end(), static_cast<uint32_t>(k));
  }
  EXPECT_GT(kept_checked, 0u);  // the sample covers Gaussians with blendshape rows
}

TEST(Decoder, PrunedEqualsItsDenseTwin) {
  const Model& pruned = test::small_demo_model();
  const ModelData dense_data = densified(to_model_data(pruned));
  EXPECT_EQ(dense_data.bs_rotation_index.size(), pruned.counts().num_gaussians);
  auto bytes = serialize_model(dense_data);
  ASSERT_TRUE(bytes.ok()) << bytes.message();
  auto dense = ModelReader::parse(*bytes);
  ASSERT_TRUE(dense.ok()) << dense.message();
  Decoder a(pruned), b(*dense);
  GaussianCloud ca, cb;
  for (const PoseParams& pose : {rest_pose(), test_pose()}) {
    a.decode(pose, ca);
    b.decode(pose, cb);
    EXPECT_EQ(ca.mean, cb.mean);
    EXPECT_EQ(ca.cov, cb.cov);
    EXPECT_EQ(ca.color, cb.color);
    EXPECT_EQ(ca.opacity, cb.opacity);
  }
}

TEST(Decoder, DeterministicAcrossThreadCounts) {
  const Model& model = test::small_demo_model();
  ThreadPool pool(3);
  Decoder one(model, nullptr), many(model, &pool);
  GaussianCloud a, b;
  one.decode(test_pose(), a);
  many.decode(test_pose(), b);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.cov, b.cov);
  EXPECT_EQ(a.color, b.color);
}

TEST(Decoder, OutputsAreFiniteAndInRange) {
  const Model& model = test::small_demo_model();
  Decoder decoder(model);
  GaussianCloud c;
  auto squat = procedural_motion("squat", 2.0, 10.0);
  for (const PoseParams& pose : squat->frames) {
    decoder.decode(pose, c);
    for (size_t k = 0; k < c.size(); ++k) {
      const float* s = &c.cov[6 * k];
      ASSERT_TRUE(std::isfinite(c.mean[3 * k]) && std::isfinite(c.mean[3 * k + 1]) && std::isfinite(c.mean[3 * k + 2]));
      ASSERT_GE(s[0], 0.0f);
      ASSERT_GE(s[3], 0.0f);
      ASSERT_GE(s[5], 0.0f);
      ASSERT_LE(s[1] * s[1], s[0] * s[3] * 1.001f + 1e-12f);  // PSD 2x2 minors
      for (int a = 0; a < 3; ++a) ASSERT_GE(c.color[3 * k + static_cast<size_t>(a)], 0.0f);
      ASSERT_GE(c.opacity[k], 0.0f);
      ASSERT_LE(c.opacity[k], 1.0f);
      ASSERT_LT(c.mean[3 * k + 1], 3.0f);  // the body stays human-sized
    }
  }
}

TEST(Decoder, RestPoseLeavesPositionsAtTheirCanonicalPlace) {
  const Model& model = test::small_demo_model();
  const ModelData data = to_model_data(model);
  Decoder decoder(model);
  decoder.compute_features(rest_pose());
  GaussianCloud c;
  decoder.decode(rest_pose(), c);
  // Every A_j is the identity at rest, so the decoded mean is (Σ skin weights) · (position + node
  // corrective); the f16 weights sum to 1 only within their rounding.
  for (size_t k = 0; k < c.size(); k += 101) {
    double wsum = 0;
    for (size_t j = 0; j < 4; ++j) wsum += data.skin_weight[4 * k + j];
    for (size_t a = 0; a < 3; ++a) {
      double dx = 0;
      for (size_t j = 0; j < 3; ++j) dx += data.node_weight[3 * k + j] * decoder.node_offsets()[4 * data.node_index[3 * k + j] + a];
      EXPECT_NEAR(c.mean[3 * k + a], wsum * (data.position[3 * k + a] + dx), 2e-6);
    }
  }
}

}  // namespace
}  // namespace splatcast::core
