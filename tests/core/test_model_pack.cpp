// The packed model file (docs/model-packing.md): what it keeps of a model, how readers take it,
// and what it refuses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "core/test_support.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/image.h"
#include "splatcast/core/model_pack.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/rasterizer.h"
#include "splatcast/core/sha256.h"
#include "splatcast/model.pb.h"

namespace splatcast::core {
namespace {

const std::vector<std::byte>& packed_demo() {
  static const std::vector<std::byte> bytes = [] {
    auto p = pack_model(test::small_demo());
    EXPECT_TRUE(p) << p.message();
    return p ? *p : std::vector<std::byte>{};
  }();
  return bytes;
}

float max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  float m = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

TEST(ModelPack, ReadersTakeItAsTheModelItCameFromWithinTheQuantisationSteps) {
  const std::vector<std::byte>& packed = packed_demo();
  const Model& original = test::small_demo_model();
  ASSERT_TRUE(is_packed_model(packed));
  EXPECT_LT(packed.size(), original.file_bytes().size() / 2);
  auto model = ModelReader::parse(packed);
  ASSERT_TRUE(model) << model.message();
  EXPECT_TRUE(model->packed());
  EXPECT_FALSE(original.packed());
  // Its name on the wire is the packed file's; its layout is a §6 file that reads by itself.
  EXPECT_EQ(model->content_id(), Sha256::hex(packed));
  EXPECT_EQ(model->file_bytes().size(), packed.size());
  auto layout = ModelReader::parse(model->layout_bytes());
  ASSERT_TRUE(layout) << layout.message();
  EXPECT_EQ(layout->counts().num_gaussians, original.counts().num_gaussians);
  EXPECT_EQ(model->name(), original.name());
  EXPECT_EQ(model->manifest().provenance().generator(), original.manifest().provenance().generator());

  const ModelData a = to_model_data(original), b = to_model_data(*model);
  EXPECT_EQ(a.component, b.component);
  EXPECT_EQ(a.skin_joint, b.skin_joint);
  EXPECT_EQ(a.node_index, b.node_index);
  EXPECT_EQ(a.bs_rotation_index, b.bs_rotation_index);
  EXPECT_EQ(a.joint_rest, b.joint_rest);
  // Bounds of each quantiser (plus f16 rounding of the result): positions at 11/11/10 bits of a
  // component's box, 8 bits elsewhere.
  EXPECT_LT(max_abs_diff(a.position, b.position), 0.002f);
  EXPECT_LT(max_abs_diff(a.rotation, b.rotation), 0.004f);
  EXPECT_LT(max_abs_diff(a.skin_weight, b.skin_weight), 0.006f);
  EXPECT_LT(max_abs_diff(a.node_weight, b.node_weight), 0.006f);
  EXPECT_LT(max_abs_diff(a.opacity, b.opacity), 0.003f);
  // Renders: the packed model against its f16 file, at the paper's bar for "nothing visible".
  Decoder da(original), db(*model);
  Rasterizer r;
  auto walk = procedural_motion("walk", 1.0, 30.0);
  ASSERT_TRUE(walk);
  for (size_t f : {size_t{0}, size_t{12}}) {
    GaussianCloud ca, cb;
    da.decode(walk->frames[f], ca);
    db.decode(walk->frames[f], cb);
    const Camera cam = Camera::orbit({0, 0.9, 0}, 30, 5, 3.2, 160, 160, 40.0);
    ImageF ia, ib;
    r.render(ca, cam, {}, ia);
    r.render(cb, cam, {}, ib);
    EXPECT_GE(psnr(to_rgb8(ia), to_rgb8(ib)), 45.0) << "frame " << f;
  }
}

TEST(ModelPack, TheSameModelPacksToTheSameBytes) {
  // Its content id must survive a re-pack (make run packs its avatars at every start), metrics and all.
  ModelData d = test::small_demo();
  for (int i = 0; i < 12; ++i) d.metrics["metric_" + std::to_string(i)] = i;
  auto a = pack_model(d), b = pack_model(d);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, *b);
}

TEST(ModelPack, WithoutDeflateTheSameValues) {
  PackOptions raw;
  raw.deflate = false;
  auto plain = pack_model(test::small_demo(), raw);
  ASSERT_TRUE(plain);
  EXPECT_GT(plain->size(), packed_demo().size());
  auto a = ModelReader::parse(*plain), b = ModelReader::parse(packed_demo());
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->layout_bytes().size(), b->layout_bytes().size());
  EXPECT_EQ(std::memcmp(a->layout_bytes().data(), b->layout_bytes().data(), a->layout_bytes().size()), 0);
}

TEST(ModelPack, DamageIsRefusedByName) {
  const std::vector<std::byte>& good = packed_demo();
  auto refused = [&](std::vector<std::byte> bytes, const char* field, const ModelReadOptions& options = {}) {
    auto m = ModelReader::parse(bytes, options);
    ASSERT_FALSE(m) << field;
    EXPECT_NE(m.message().find(field), std::string::npos) << m.message();
  };
  auto with_u32 = [&](size_t at, uint32_t v) {
    std::vector<std::byte> b = good;
    for (int i = 0; i < 4; ++i) b[at + static_cast<size_t>(i)] = static_cast<std::byte>((v >> (8 * i)) & 0xff);
    return b;
  };
  auto read_u32 = [&](size_t at) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(good[at + static_cast<size_t>(i)]) << (8 * i);
    return v;
  };
  refused(std::vector<std::byte>(good.begin(), good.begin() + 20), "truncated");
  refused(with_u32(8, 2), "version");
  refused(with_u32(12, 2u << 20), "manifest_length");
  refused(with_u32(16, read_u32(16) + 4), "inflate to exactly");
  refused(with_u32(20, 1), "data_length");  // 4 GiB past the cap
  refused(with_u32(24, 2), "flags");
  refused(with_u32(28, 1), "flags");
  std::vector<std::byte> tail = good;
  tail.push_back(std::byte{0});
  refused(tail, "inflate to exactly");
  ModelReadOptions small;
  small.max_file_bytes = good.size() + 16;
  refused(good, "data_length", small);  // the inflated data is over the cap
  // A packed model whose components do not add up to N (its data re-packed without deflate).
  ModelData d = test::small_demo();
  PackOptions raw;
  raw.deflate = false;
  auto plain = pack_model(d, raw);
  ASSERT_TRUE(plain);
  // component_count is the first tensor; its offset is 0 in the data region, after the manifest.
  const size_t region = kPackedHeaderBytes + [&] {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>((*plain)[12 + static_cast<size_t>(i)]) << (8 * i);
    return v;
  }();
  std::vector<std::byte> bad_counts = *plain;
  bad_counts[region] = static_cast<std::byte>(static_cast<uint8_t>(bad_counts[region]) + 1);
  refused(bad_counts, "component_count");
  // Unsorted Gaussians cannot be packed.
  std::swap(d.component.front(), d.component.back());
  auto unsorted = pack_model(d);
  ASSERT_FALSE(unsorted);
  EXPECT_NE(unsorted.message().find("sorted"), std::string::npos) << unsorted.message();
  // Any byte flipped: refused or read, never a crash (the fuzzer goes further).
  std::mt19937 rng(3);
  for (int n = 0; n < 300; ++n) {
    std::vector<std::byte> b = *plain;
    b[rng() % b.size()] = static_cast<std::byte>(rng());
    (void)ModelReader::parse(b);
  }
}

}  // namespace
}  // namespace splatcast::core
