// INRIA PLY import/export on the real third-party files and on malformed variants.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include "core/test_support.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/image.h"
#include "splatcast/core/ply.h"
#include "splatcast/core/rasterizer.h"

namespace splatcast::core {
namespace {

std::vector<std::byte> bytes_of(const std::string& s) {
  std::vector<std::byte> b(s.size());
  if (!s.empty()) std::memcpy(b.data(), s.data(), s.size());
  return b;
}

std::string minimal_header(int n, const std::string& extra = "") {
  std::string h = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(n) + "\n";
  for (const char* p : {"x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0", "scale_1", "scale_2", "rot_0",
                        "rot_1", "rot_2", "rot_3"}) {
    h += std::string("property float ") + p + "\n";
  }
  return h + extra + "end_header\n";
}

TEST(Ply, ImportsTheInriaDonut) {
  auto scene = read_inria_ply(test::shared_data("donut_inria.ply"));
  ASSERT_TRUE(scene.ok()) << scene.message();
  EXPECT_EQ(scene->size(), 45624u);
  EXPECT_EQ(scene->sh_degree, 0);
  // Rotations are stored unnormalised; activation normalises them.
  double max_norm_error = 0;
  for (size_t k = 0; k < scene->size(); ++k) {
    const float* q = &scene->rotation[4 * k];
    max_norm_error = std::max(max_norm_error, std::fabs(std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) - 1.0));
  }
  EXPECT_GT(max_norm_error, 0.01);
  const GaussianCloud cloud = scene_to_cloud(*scene);
  for (size_t k = 0; k < cloud.size(); ++k) {
    ASSERT_GT(cloud.opacity[k], 0.0f);
    ASSERT_LT(cloud.opacity[k], 1.0f);
    ASSERT_GE(cloud.cov[6 * k], 0.0f);
  }
  EXPECT_NEAR(cloud.color[0], std::max(0.5f + kShC0 * scene->f_dc[0], 0.0f), 1e-7);
  // It renders: from 0.5 m the donut covers a good part of the frame.
  const Camera cam = Camera::look_at({0.0, 0.3, 0.4}, {0.0, 0.0, 0.05}, 128, 128, 45);
  Rasterizer r;
  ImageF im;
  RasterTimings t;
  r.render(cloud, cam, {}, im, &t);
  EXPECT_GT(t.visible, 10000u);
  size_t covered = 0;
  for (size_t i = 0; i < im.rgb.size(); i += 3) covered += im.rgb[i] + im.rgb[i + 1] + im.rgb[i + 2] < 2.7f;
  EXPECT_GT(covered, 128u * 128u / 10);
}

TEST(Ply, RejectsPlayCanvasCompressedWithAClearMessage) {
  auto scene = read_inria_ply(test::shared_data("playcanvas_test_compressed64.ply"));
  ASSERT_FALSE(scene.ok());
  EXPECT_NE(scene.message().find("PlayCanvas"), std::string::npos) << scene.message();
}

TEST(Ply, LamDcIsRgbFlag) {
  PlyReadOptions rgb;
  rgb.dc_is_rgb = true;
  auto as_rgb = read_inria_ply(test::shared_data("lam_head_gaussians.ply"), rgb);
  auto as_sh = read_inria_ply(test::shared_data("lam_head_gaussians.ply"));
  ASSERT_TRUE(as_rgb.ok()) << as_rgb.message();
  ASSERT_TRUE(as_sh.ok());
  EXPECT_EQ(as_rgb->size(), 20018u);
  const GaussianCloud a = scene_to_cloud(*as_rgb), b = scene_to_cloud(*as_sh);
  EXPECT_NEAR(a.color[0], std::max(as_rgb->f_dc[0], 0.0f), 1e-7);
  EXPECT_NEAR(b.color[0], 0.5f + kShC0 * as_sh->f_dc[0], 1e-6);
  // The file's values are RGB in [0, 1].
  for (float v : as_rgb->f_dc) ASSERT_TRUE(v >= -0.01f && v <= 1.01f) << v;
}

TEST(Ply, WriteReadRoundTrip) {
  auto scene = read_inria_ply(test::shared_data("donut_inria.ply"));
  ASSERT_TRUE(scene.ok());
  auto back = parse_inria_ply(serialize_inria_ply(*scene));
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->position, scene->position);
  EXPECT_EQ(back->rotation, scene->rotation);
  EXPECT_EQ(back->opacity, scene->opacity);
  EXPECT_EQ(back->f_dc, scene->f_dc);
}

TEST(Ply, SceneToModelRendersLikeTheScene) {
  auto scene = read_inria_ply(test::shared_data("donut_inria.ply"));
  ASSERT_TRUE(scene.ok());
  auto data = model_from_scene(*scene, "donut");
  ASSERT_TRUE(data.ok()) << data.message();
  auto bytes = serialize_model(*data);
  ASSERT_TRUE(bytes.ok()) << bytes.message();
  auto model = ModelReader::parse(*bytes);
  ASSERT_TRUE(model.ok()) << model.message();
  GaussianCloud decoded;
  Decoder(*model).decode(rest_pose(), decoded);
  const Camera cam = Camera::look_at({0.0, 0.3, 0.4}, {0.0, 0.0, 0.05}, 128, 128, 45);
  Rasterizer r;
  ImageF a, b;
  r.render(scene_to_cloud(*scene), cam, {}, a);
  r.render(decoded, cam, {}, b);
  EXPECT_GT(psnr(to_rgb8(a), to_rgb8(b)), 35.0);  // f16 export only
}

TEST(Ply, ModelCanonicalExportReadsBack) {
  const PlyScene s = scene_from_model(test::small_demo());
  auto back = parse_inria_ply(serialize_inria_ply(s));
  ASSERT_TRUE(back.ok()) << back.message();
  const GaussianCloud c = scene_to_cloud(*back);
  for (size_t k = 0; k < c.size(); k += 97) {
    EXPECT_NEAR(c.opacity[k], test::small_demo().opacity[k], 1e-5);
    EXPECT_NEAR(c.color[3 * k], std::max(test::small_demo().color[3 * k], 0.0f), 1e-5);
  }
}

TEST(PlyMalformed, Errors) {
  struct Case {
    std::string bytes, fragment;
  };
  const std::string rec(56, '\0');
  std::string nan_rec = rec;
  const float nan = std::nanf("");
  std::memcpy(nan_rec.data() + 4, &nan, 4);
  const std::vector<Case> cases = {
      {"", "not a PLY"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nend_header\n", "ASCII"},
      {"ply\nformat binary_big_endian 1.0\nend_header\n", "big-endian"},
      {"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n", "end_header"},
      {"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nend_header\n" + std::string(4, '\0'), "'y' is missing"},
      {minimal_header(2) + rec, "truncated"},
      {minimal_header(1) + nan_rec, "vertex 0 property 'y'"},
      {minimal_header(0), "0 records"},
      {"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty list uchar int idx\nend_header\n", "list property"},
      {"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float128 x\nend_header\n", "unknown property type"},
      {"ply\nformat binary_little_endian 1.0\nelement vertex 99999999999\nend_header\n", "limit"},
      {"ply\nformat binary_little_endian 1.0\nbogus\nend_header\n", "unknown keyword"},
      {minimal_header(1, "property float f_rest_0\nproperty float f_rest_1\n") + rec + std::string(8, '\0'), "whole SH degree"},
      {"ply\nelement vertex 1\nend_header\n", "no format"},
  };
  for (const Case& c : cases) {
    auto s = parse_inria_ply(bytes_of(c.bytes));
    ASSERT_FALSE(s.ok()) << c.fragment;
    EXPECT_NE(s.message().find(c.fragment), std::string::npos) << "'" << s.message() << "' lacks '" << c.fragment << "'";
  }
  // A well-formed minimal file parses.
  std::string one = minimal_header(1) + rec;
  EXPECT_TRUE(parse_inria_ply(bytes_of(one)).ok());
}

}  // namespace
}  // namespace splatcast::core
