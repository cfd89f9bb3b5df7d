// The procedural demo avatar: valid, deterministic, and visibly pose-dependent.
#include <gtest/gtest.h>

#include <cmath>

#include "core/test_support.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/skeleton.h"

namespace splatcast::core {
namespace {

DemoAvatarOptions medium() {
  DemoAvatarOptions o;
  o.num_gaussians = 20000;
  o.num_components = 64;
  o.num_nodes = 1000;
  o.kept_per_attribute = 2000;
  return o;
}

const Model& medium_model() {
  static const Model m = [] {
    auto data = make_demo_avatar(medium());
    if (!data) std::abort();
    auto bytes = serialize_model(*data);
    if (!bytes) std::abort();
    return *ModelReader::parse(*bytes);
  }();
  return m;
}

TEST(DemoAvatar, CountsAndStructure) {
  const Model& m = medium_model();
  EXPECT_EQ(m.counts().num_gaussians, 20000u);
  EXPECT_EQ(m.counts().num_components, 64u);
  EXPECT_EQ(m.counts().num_nodes, 1000u);
  EXPECT_EQ(m.counts().kept_rotation, 2000u);
  EXPECT_EQ(m.counts().kept_color, 2000u);
  ASSERT_TRUE(m.default_camera().has_value());
  // Every component is used, and only head components see the expression.
  std::vector<int> used(64, 0);
  for (uint16_t c : m.tensors().component) used[c] = 1;
  for (int u : used) EXPECT_EQ(u, 1);
  int expression_components = 0;
  for (uint8_t u : m.tensors().uses_expression) expression_components += u;
  EXPECT_GT(expression_components, 0);
  EXPECT_LT(expression_components, 16);
}

TEST(DemoAvatar, DeterministicForASeed) {
  DemoAvatarOptions o = medium();
  o.num_gaussians = 4000, o.num_components = 16, o.num_nodes = 200, o.kept_per_attribute = 400;
  auto a = serialize_model(*make_demo_avatar(o));
  auto b = serialize_model(*make_demo_avatar(o));
  o.seed = 8;
  auto c = serialize_model(*make_demo_avatar(o));
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(*a, *b);
  EXPECT_NE(*a, *c);
}

TEST(DemoAvatar, RejectsBadOptions) {
  DemoAvatarOptions o;
  o.num_gaussians = 10;
  EXPECT_FALSE(make_demo_avatar(o).ok());
  o = medium();
  o.num_nodes = 0;
  EXPECT_FALSE(make_demo_avatar(o).ok());
}

// Mean luminance of decoded Gaussians whose canonical position lies within `radius` of `joint`.
double luminance_near(const Model& m, const PoseParams& pose, int joint, double radius) {
  Decoder d(m);
  GaussianCloud c;
  d.decode(pose, c);
  const ModelData data = to_model_data(m);
  const Vec3d centre(data.joint_rest[3 * static_cast<size_t>(joint)], data.joint_rest[3 * static_cast<size_t>(joint) + 1],
                     data.joint_rest[3 * static_cast<size_t>(joint) + 2]);
  double sum = 0;
  int n = 0;
  for (size_t k = 0; k < c.size(); ++k) {
    const Vec3d x(data.position[3 * k], data.position[3 * k + 1], data.position[3 * k + 2]);
    if ((x - centre).norm() > radius) continue;
    sum += 0.2126 * c.color[3 * k] + 0.7152 * c.color[3 * k + 1] + 0.0722 * c.color[3 * k + 2];
    ++n;
  }
  EXPECT_GT(n, 20);
  return sum / n;
}

TEST(DemoAvatar, FoldsDarkenWhenJointsBend) {
  const Model& m = medium_model();
  PoseParams bent = rest_pose();
  bent[kBodyPose + 3 * (18 - 1) + 1] = -2.0f;  // left elbow about Y
  bent[kBodyPose + 3 * (4 - 1)] = 1.6f;        // left knee about X
  const double elbow_rest = luminance_near(m, rest_pose(), 18, 0.06), elbow_bent = luminance_near(m, bent, 18, 0.06);
  const double knee_rest = luminance_near(m, rest_pose(), 4, 0.07), knee_bent = luminance_near(m, bent, 4, 0.07);
  EXPECT_LT(elbow_bent, 0.9 * elbow_rest);
  EXPECT_LT(knee_bent, 0.9 * knee_rest);
  // The other elbow does not change.
  EXPECT_NEAR(luminance_near(m, bent, 19, 0.06), luminance_near(m, rest_pose(), 19, 0.06), 1e-3);
}

TEST(DemoAvatar, ExpressionMovesOnlyTheHead) {
  const Model& m = medium_model();
  Decoder d(m);
  GaussianCloud rest, open;
  d.decode(rest_pose(), rest);
  PoseParams p = rest_pose();
  p[kExpression] = 2.0f;
  d.decode(p, open);
  const ModelData data = to_model_data(m);
  double head_change = 0, body_change = 0;
  for (size_t k = 0; k < rest.size(); ++k) {
    double change = 0;
    for (size_t a = 0; a < 3; ++a) {
      change += std::fabs(open.color[3 * k + a] - rest.color[3 * k + a]) + std::fabs(open.mean[3 * k + a] - rest.mean[3 * k + a]);
    }
    (data.position[3 * k + 1] > 1.45f ? head_change : body_change) = std::max(data.position[3 * k + 1] > 1.45f ? head_change : body_change, change);
  }
  EXPECT_GT(head_change, 0.02);
  EXPECT_EQ(body_change, 0.0);
}

}  // namespace
}  // namespace splatcast::core
