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

// The same model packed as one level in the model's own order: its expansion keeps every index.
const std::vector<std::byte>& packed_in_order() {
  static const std::vector<std::byte> bytes = [] {
    PackOptions in_order;
    in_order.levels = 1;
    in_order.importance_order = false;
    auto p = pack_model(test::small_demo(), in_order);
    EXPECT_TRUE(p) << p.message();
    return p ? *p : std::vector<std::byte>{};
  }();
  return bytes;
}

double render_psnr(const Model& a, const Model& b, const PoseParams& pose, const Camera& cam) {
  Decoder da(a), db(b);
  Rasterizer r;
  GaussianCloud ca, cb;
  da.decode(pose, ca);
  db.decode(pose, cb);
  ImageF ia, ib;
  r.render(ca, cam, {}, ia);
  r.render(cb, cam, {}, ib);
  return psnr(to_rgb8(ia), to_rgb8(ib));
}

float max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  float m = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

TEST(ModelPack, ReadersTakeItAsTheModelItCameFromWithinTheQuantisationSteps) {
  const std::vector<std::byte>& packed = packed_in_order();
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
  auto walk = procedural_motion("walk", 1.0, 30.0);
  ASSERT_TRUE(walk);
  const Camera cam = Camera::orbit({0, 0.9, 0}, 30, 5, 3.2, 160, 160, 40.0);
  for (size_t f : {size_t{0}, size_t{12}}) EXPECT_GE(render_psnr(original, *model, walk->frames[f], cam), 45.0) << "frame " << f;
}

TEST(ModelPack, TheImportanceOrderOnlyReordersGaussiansWithinTheirComponents) {
  auto progressive = ModelReader::parse(packed_demo()), in_order = ModelReader::parse(packed_in_order());
  ASSERT_TRUE(progressive && in_order);
  const ModelData a = to_model_data(*progressive), b = to_model_data(*in_order);
  EXPECT_EQ(a.component, b.component);
  EXPECT_EQ(a.bs_rotation_index.size(), b.bs_rotation_index.size());
  // The same Gaussians (each one's values and blendshape row), in another order.
  auto gaussians = [](const ModelData& m) {
    std::vector<std::vector<float>> out(m.num_gaussians());
    for (size_t k = 0; k < out.size(); ++k) {
      out[k] = {static_cast<float>(m.component[k]), m.position[3 * k], m.position[3 * k + 1], m.position[3 * k + 2], m.opacity[k],
                m.color[3 * k], m.log_scale[3 * k], m.rotation[4 * k], m.skin_weight[4 * k], static_cast<float>(m.node_index[3 * k])};
    }
    for (size_t r = 0; r < m.bs_rotation_index.size(); ++r) {
      auto& g = out[m.bs_rotation_index[r]];
      g.insert(g.end(), m.bs_rotation.begin() + static_cast<std::ptrdiff_t>(r * m.feature_size * 4),
               m.bs_rotation.begin() + static_cast<std::ptrdiff_t>((r + 1) * m.feature_size * 4));
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  EXPECT_EQ(gaussians(a), gaussians(b));
  EXPECT_NE(a.position, b.position);  // reordered: the most important first in each component
  auto walk = procedural_motion("walk", 1.0, 30.0);
  ASSERT_TRUE(walk);
  EXPECT_GE(render_psnr(*progressive, *in_order, walk->frames[5], Camera::orbit({0, 0.9, 0}, -20, 5, 3.2, 160, 160, 40.0)), 60.0);
}

TEST(ModelPack, EveryPrefixWithTheHeadPreviewsTheModelInItsFinalLayout) {
  const std::vector<std::byte>& packed = packed_demo();
  auto full = ModelReader::parse(packed);
  ASSERT_TRUE(full) << full.message();
  auto layout = packed_layout(packed);
  ASSERT_TRUE(layout) << layout.message();
  ASSERT_EQ(layout->parts.size(), 5u);  // the head and four levels
  EXPECT_EQ(layout->file_bytes, packed.size());
  auto short_of_head = ModelReader::preview(std::span(packed).first(layout->parts[0].end - 1));
  ASSERT_FALSE(short_of_head);
  EXPECT_NE(short_of_head.message().find("prefix"), std::string::npos) << short_of_head.message();

  auto walk = procedural_motion("walk", 1.0, 30.0);
  ASSERT_TRUE(walk);
  const Camera cam = Camera::orbit({0, 0.9, 0}, 30, 5, 3.2, 160, 160, 40.0);
  const uint64_t n = full->counts().num_gaussians;
  double last_psnr = 0;
  for (size_t p = 0; p < layout->parts.size(); ++p) {
    // A prefix ending anywhere inside the next part gives the levels before it.
    for (uint64_t end : {layout->parts[p].end, p + 1 < layout->parts.size() ? layout->parts[p + 1].end - 1 : packed.size()}) {
      auto preview = ModelReader::preview(std::span(packed).first(end));
      ASSERT_TRUE(preview) << "part " << p << ": " << preview.message();
      EXPECT_EQ(preview->levels, 4u);
      EXPECT_EQ(preview->levels_present, p);
      EXPECT_EQ(preview->complete, p == 4);
      EXPECT_TRUE(preview->model.content_id().empty());
      // The complete model's layout: what a GPU uploaded for a preview is refined in place.
      ASSERT_EQ(preview->model.layout_bytes().size(), full->layout_bytes().size());
      ASSERT_EQ(preview->model.tensor_table().size(), full->tensor_table().size());
      for (size_t t = 0; t < full->tensor_table().size(); ++t) EXPECT_EQ(preview->model.tensor_table()[t].offset, full->tensor_table()[t].offset);
      // Each level holds as many Gaussians as all before it; the rest are invisible.
      EXPECT_EQ(preview->gaussians_present, p == 0 ? 0 : (n + (uint64_t{1} << (4 - p)) - 1) >> (4 - p));
      const ModelData d = to_model_data(preview->model);
      EXPECT_EQ(static_cast<uint64_t>(std::count_if(d.opacity.begin(), d.opacity.end(), [](float o) { return o > 0; })) <= preview->gaussians_present, true);
    }
    auto preview = ModelReader::preview(std::span(packed).first(layout->parts[p].end));
    ASSERT_TRUE(preview);
    if (p == 4) {
      EXPECT_EQ(std::memcmp(preview->model.layout_bytes().data(), full->layout_bytes().data(), full->layout_bytes().size()), 0);
    } else if (p >= 1) {
      // Coarse but posed, and better with every level.
      const double q = render_psnr(*full, preview->model, walk->frames[10], cam);
      EXPECT_GT(q, last_psnr) << "level " << p;
      std::printf("levels 1-%zu of 4 (%llu of %llu Gaussians): %.2f dB against the whole model\n", p,
                  static_cast<unsigned long long>(preview->gaussians_present), static_cast<unsigned long long>(n), q);
      last_psnr = q;
    }
  }
  EXPECT_GE(last_psnr, 20.0);
}

TEST(ModelPack, TheFirstLevelInImportanceOrderLooksMoreLikeTheModelThanInFileOrder) {
  PackOptions in_file_order;
  in_file_order.importance_order = false;
  auto plain = pack_model(test::small_demo(), in_file_order);
  ASSERT_TRUE(plain);
  auto full = ModelReader::parse(packed_demo());
  ASSERT_TRUE(full);
  auto walk = procedural_motion("walk", 1.0, 30.0);
  ASSERT_TRUE(walk);
  const Camera cam = Camera::orbit({0, 0.9, 0}, 30, 5, 3.2, 160, 160, 40.0);
  auto first_level = [&](const std::vector<std::byte>& file) {
    auto layout = packed_layout(file);
    EXPECT_TRUE(layout);
    auto preview = ModelReader::preview(std::span(file).first(layout->parts[1].end));
    EXPECT_TRUE(preview) << preview.message();
    return render_psnr(*full, preview->model, walk->frames[10], cam);
  };
  const double important = first_level(packed_demo()), file_order = first_level(*plain);
  EXPECT_GT(important, file_order + 1.0) << important << " dB against " << file_order;
}

TEST(ModelPack, MoreLevelsThanGaussiansLeaveEmptyLevelsThatStillRead) {
  // 15 levels of a 3000-Gaussian model: the first ones hold a Gaussian or none.
  PackOptions many;
  many.levels = 15;
  for (bool deflate : {true, false}) {
    many.deflate = deflate;
    auto bytes = pack_model(test::small_demo(), many);
    ASSERT_TRUE(bytes) << bytes.message();
    auto model = ModelReader::parse(*bytes);
    ASSERT_TRUE(model) << model.message();
    EXPECT_EQ(model->counts().num_gaussians, test::small_demo_model().counts().num_gaussians);
    auto layout = packed_layout(*bytes);
    ASSERT_TRUE(layout);
    EXPECT_EQ(layout->parts.size(), 16u);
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
  refused(std::vector<std::byte>(good.begin(), good.begin() + 40), "part table");
  refused(with_u32(8, 1), "retired");
  refused(with_u32(8, 3), "version");
  refused(with_u32(12, 2u << 20), "manifest_length");
  refused(with_u32(16, read_u32(16) + 4), "data_length");
  refused(with_u32(20, 1), "data_length");  // 4 GiB past the cap
  refused(with_u32(24, 2), "flags");
  refused(with_u32(28, 1), "parts");
  refused(with_u32(28, 17), "parts");
  refused(with_u32(32 + 16 * 2 + 8, read_u32(32 + 16 * 2 + 8) + 4), "parts[");  // a level's data: the sum no longer matches
  refused(with_u32(32 + 16 * 2, read_u32(32 + 16 * 2) + 1), "bytes");      // a level's stored length: the file ends early
  refused(std::vector<std::byte>(good.begin(), good.end() - 1), "parts end");
  std::vector<std::byte> tail = good;
  tail.push_back(std::byte{0});
  refused(tail, "parts end");
  ModelReadOptions small;
  small.max_file_bytes = good.size() + 16;
  refused(good, "data_length", small);  // the inflated data is over the cap
  // A packed model whose levels do not add up to N (its data re-packed without deflate).
  ModelData d = test::small_demo();
  PackOptions raw;
  raw.deflate = false;
  auto plain = pack_model(d, raw);
  ASSERT_TRUE(plain);
  // level_count is the head's first tensor, at offset 0 of the head, after the table and manifest.
  const size_t head = kPackedHeaderBytes + 16 * 5 + [&] {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>((*plain)[12 + static_cast<size_t>(i)]) << (8 * i);
    return v;
  }();
  std::vector<std::byte> bad_counts = *plain;
  bad_counts[head] = static_cast<std::byte>(static_cast<uint8_t>(bad_counts[head]) + 1);
  refused(bad_counts, "level_count");
  PackOptions too_many;
  too_many.levels = 16;
  EXPECT_FALSE(pack_model(d, too_many));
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
