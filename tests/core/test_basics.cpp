// f16 conversion, SHA-256, cameras, pose validation and the thread pool.
#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <string>

#include "splatcast/core/camera.h"
#include "splatcast/core/half.h"
#include "splatcast/core/pose.h"
#include "splatcast/core/sha256.h"
#include "splatcast/core/thread_pool.h"

namespace splatcast::core {
namespace {

TEST(Half, ExactValuesAndRounding) {
  EXPECT_EQ(float_to_half(0.0f), 0x0000);
  EXPECT_EQ(float_to_half(-0.0f), 0x8000);
  EXPECT_EQ(float_to_half(1.0f), 0x3c00);
  EXPECT_EQ(float_to_half(-2.0f), 0xc000);
  EXPECT_EQ(float_to_half(65504.0f), 0x7bff);
  EXPECT_EQ(float_to_half(1e6f), 0x7c00);  // overflow to +inf
  EXPECT_EQ(float_to_half(5.9604645e-8f), 0x0001);  // smallest subnormal
  // 1 + 2^-11 is halfway between 1 and the next f16: ties to even (down to 1).
  EXPECT_EQ(float_to_half(1.0f + 0.00048828125f), 0x3c00);
  // 1 + 3·2^-11 is halfway between 1+2^-10 (odd) and 1+2^-9 (even): rounds up.
  EXPECT_EQ(float_to_half(1.0f + 3 * 0.00048828125f), 0x3c02);
  EXPECT_TRUE(std::isnan(half_to_float(float_to_half(std::numeric_limits<float>::quiet_NaN()))));
  EXPECT_FALSE(half_is_finite(0x7c00));
  EXPECT_TRUE(half_is_finite(0x7bff));
}

TEST(Half, ArithmeticDecodeMatchesTheTableForEveryPattern) {
  const float* table = detail::half_table();
  std::vector<uint16_t> all(65536);
  for (uint32_t bits = 0; bits < 65536; ++bits) all[bits] = static_cast<uint16_t>(bits);
  std::vector<float> batch(65536);
  halves_to_floats(all.data(), batch.data(), all.size());
  for (uint32_t bits = 0; bits < 65536; ++bits) {
    const float a = half_to_float(static_cast<uint16_t>(bits)), b = table[bits];
    if (std::isnan(b)) {
      ASSERT_TRUE(std::isnan(a)) << bits;
      ASSERT_TRUE(std::isnan(batch[bits])) << bits;
    } else {
      ASSERT_EQ(std::bit_cast<uint32_t>(a), std::bit_cast<uint32_t>(b)) << bits;
      ASSERT_EQ(std::bit_cast<uint32_t>(batch[bits]), std::bit_cast<uint32_t>(b)) << bits;
    }
  }
}

TEST(Half, EveryFiniteHalfRoundTrips) {
  for (uint32_t bits = 0; bits < 65536; ++bits) {
    const auto h = static_cast<uint16_t>(bits);
    if (!half_is_finite(h)) continue;
    ASSERT_EQ(float_to_half(half_to_float(h)), h) << bits;
  }
}

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(Sha256::hex({}), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  const std::string abc = "abc";
  EXPECT_EQ(Sha256::hex(std::as_bytes(std::span(abc))), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::string two_blocks = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
  EXPECT_EQ(Sha256::hex(std::as_bytes(std::span(two_blocks))),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // Incremental updates across block boundaries give the same digest.
  std::string million(1000000, 'a');
  Sha256 h;
  for (size_t i = 0; i < million.size(); i += 777) h.update(million.data() + i, std::min<size_t>(777, million.size() - i));
  const auto d = h.finish();
  EXPECT_EQ(d[0], 0xcd);
  EXPECT_EQ(d[31], 0xd0);
}

TEST(Camera, JsonRoundTripAndErrors) {
  const Camera c = Camera::orbit({0, 0.9, 0}, 30, 10, 3, 320, 240, 45);
  auto back = camera_from_json(camera_to_json(c));
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->width, 320);
  EXPECT_NEAR(back->fx, c.fx, 1e-9);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(back->rotation[static_cast<size_t>(i)], c.rotation[static_cast<size_t>(i)], 1e-12);
  EXPECT_FALSE(camera_from_json("{").ok());
  EXPECT_FALSE(camera_from_json(R"({"width":0,"height":10,"fx":1,"fy":1,"cx":0,"cy":0,"world_to_camera":[1,0,0,0,0,1,0,0,0,0,1,0]})").ok());
  auto skew = camera_from_json(R"({"width":10,"height":10,"fx":1,"fy":1,"cx":0,"cy":0,"world_to_camera":[2,0,0,0,0,1,0,0,0,0,1,0]})");
  EXPECT_FALSE(skew.ok());
  auto ok = camera_from_json(R"({"width":10,"height":10,"fx":1,"fy":1,"cx":5,"cy":5,"world_to_camera":[[1,0,0,0],[0,1,0,0],[0,0,1,2],[0,0,0,1]]})");
  ASSERT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(ok->translation[2], 2.0);
}

TEST(Camera, OrbitLooksAtTheTarget) {
  const Camera c = Camera::orbit({0, 1, 0}, 0, 0, 3, 100, 100, 40);
  // The target projects to the image centre, 3 m in front; azimuth 0 sits on +Z.
  const double z = c.rotation[6] * 0 + c.rotation[7] * 1 + c.rotation[8] * 0 + c.translation[2];
  const double x = c.rotation[0] * 0 + c.rotation[1] * 1 + c.rotation[2] * 0 + c.translation[0];
  EXPECT_NEAR(z, 3.0, 1e-9);
  EXPECT_NEAR(x, 0.0, 1e-9);
  EXPECT_NEAR(c.rotation[8], -1.0, 1e-9);  // camera +z is world -Z
}

TEST(Pose, Validation) {
  PoseParams p = rest_pose();
  EXPECT_TRUE(validate_pose(p).ok());
  p[10] = std::numeric_limits<float>::quiet_NaN();
  auto s = validate_pose(p);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("pose[10]"), std::string::npos);
  p = rest_pose();
  p[kExpression] = 11;
  EXPECT_FALSE(validate_pose(p).ok());
  p = rest_pose();
  p[6] = 7;
  EXPECT_FALSE(validate_pose(p).ok());
  EXPECT_FALSE(validate_pose(std::span<const float>(p.data(), 78)).ok());
}

TEST(ThreadPool, CoversEveryIndexOnce) {
  ThreadPool pool(4);
  std::vector<std::atomic<int>> hits(10007);
  for (int round = 0; round < 3; ++round) {
    pool.parallel_for(hits.size(), 64, [&](size_t b, size_t e) {
      for (size_t i = b; i < e; ++i) hits[i].fetch_add(1);
    });
  }
  for (const auto& h : hits) ASSERT_EQ(h.load(), 3);
  pool.parallel_for(0, 1, [&](size_t, size_t) { FAIL(); });
}

}  // namespace
}  // namespace splatcast::core
