// The .sca reader against valid files and a catalogue of malformed ones (DESIGN.md §6): every
// case must be refused with an error that names the field.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>

#include "core/test_support.h"
#include "splatcast/core/half.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/sha256.h"
#include "splatcast/model.pb.h"

namespace splatcast::core {
namespace {

using Bytes = std::vector<std::byte>;

uint32_t manifest_length(const Bytes& b) {
  uint32_t l;
  std::memcpy(&l, b.data() + 12, 4);
  return l;
}

proto::ModelManifest manifest_of(const Bytes& b) {
  proto::ModelManifest m;
  EXPECT_TRUE(m.ParseFromArray(b.data() + 16, static_cast<int>(manifest_length(b))));
  return m;
}

// Rebuilds a file from `b` with a modified manifest: tensor bytes are carried over and every offset
// is moved by the same multiple of 256 so the layout stays valid apart from what `edit` broke.
Bytes with_manifest(const Bytes& b, const std::function<void(proto::ModelManifest&)>& edit) {
  proto::ModelManifest original = manifest_of(b);
  std::vector<Bytes> tensors;
  std::vector<uint64_t> old_offsets;
  for (const auto& t : original.tensors()) {
    old_offsets.push_back(t.offset());
    const uint64_t len = std::min<uint64_t>(t.byte_length(), b.size() - std::min<uint64_t>(t.offset(), b.size()));
    tensors.emplace_back(b.begin() + static_cast<std::ptrdiff_t>(t.offset()),
                         b.begin() + static_cast<std::ptrdiff_t>(t.offset() + len));
  }
  const uint64_t old_base = old_offsets.empty() ? 0 : old_offsets[0];
  proto::ModelManifest m = original;
  edit(m);
  // The edit may set offsets itself; shift only those it left alone.
  std::vector<bool> keep(static_cast<size_t>(m.tensors_size()), false);
  for (int i = 0; i < m.tensors_size() && i < original.tensors_size(); ++i) {
    keep[static_cast<size_t>(i)] = m.tensors(i).offset() == original.tensors(i).offset();
  }
  std::string text;
  uint64_t delta = 0;
  for (int iter = 0; iter < 4; ++iter) {
    proto::ModelManifest shifted = m;
    for (int i = 0; i < shifted.tensors_size(); ++i) {
      if (keep[static_cast<size_t>(i)]) shifted.mutable_tensors(i)->set_offset(shifted.tensors(i).offset() + delta);
    }
    text = shifted.SerializeAsString();
    const uint64_t base = align_tensor_offset(16 + text.size());
    if (base == old_base + delta) break;
    delta = base - old_base;
  }
  proto::ModelManifest final_manifest;
  final_manifest.ParseFromString(text);
  std::vector<uint64_t> offsets;
  std::vector<Bytes> used;
  for (int i = 0; i < final_manifest.tensors_size(); ++i) {
    offsets.push_back(final_manifest.tensors(i).offset());
    used.push_back(i < static_cast<int>(tensors.size()) ? tensors[static_cast<size_t>(i)] : Bytes{});
  }
  std::span<const std::byte> mb(reinterpret_cast<const std::byte*>(text.data()), text.size());
  return assemble_model_bytes(mb, used, offsets);
}

proto::TensorInfo* tensor(proto::ModelManifest& m, const std::string& name) {
  for (auto& t : *m.mutable_tensors()) {
    if (t.name() == name) return &t;
  }
  ADD_FAILURE() << "no tensor " << name;
  return m.mutable_tensors(0);
}

uint64_t offset_of(const Bytes& b, const std::string& name) {
  const proto::ModelManifest m = manifest_of(b);
  for (const auto& t : m.tensors()) {
    if (t.name() == name) return t.offset();
  }
  ADD_FAILURE() << "no tensor " << name;
  return 0;
}

template <typename T>
void poke(Bytes& b, const std::string& name, size_t element, T value) {
  std::memcpy(b.data() + offset_of(b, name) + element * sizeof(T), &value, sizeof(T));
}

template <typename T>
T peek(const Bytes& b, const std::string& name, size_t element) {
  T v;
  std::memcpy(&v, b.data() + offset_of(b, name) + element * sizeof(T), sizeof(T));
  return v;
}

void expect_refused(const Bytes& b, const std::string& fragment, const ModelReadOptions& options = {}) {
  auto m = ModelReader::parse(b, options);
  ASSERT_FALSE(m.ok()) << "accepted a file that should fail with '" << fragment << "'";
  EXPECT_NE(m.message().find(fragment), std::string::npos) << "error '" << m.message() << "' does not name '" << fragment << "'";
  // Every refusal has a kind and names its field, which the message starts with.
  EXPECT_TRUE(m.code() == core::ErrorCode::kInvalidData || m.code() == core::ErrorCode::kLimit) << core::error_code_name(m.code());
  EXPECT_FALSE(m.error().field.empty()) << m.message();
  EXPECT_EQ(m.message().rfind(m.error().field, 0), 0u) << "field '" << m.error().field << "' of '" << m.message() << "'";
}

const Bytes& good() { return test::small_demo_bytes(); }

TEST(ModelFile, RoundTripKeepsEveryTensor) {
  auto m = ModelReader::parse(good());
  ASSERT_TRUE(m.ok()) << m.message();
  EXPECT_EQ(m->counts().num_gaussians, 3000u);
  EXPECT_EQ(m->counts().num_components, 16u);
  EXPECT_EQ(m->tensor_table().size(), 24u);
  EXPECT_EQ(m->content_id(), Sha256::hex(good()));
  const ModelData back = to_model_data(*m);
  const ModelData& src = test::small_demo();
  ASSERT_EQ(back.position.size(), src.position.size());
  for (size_t i = 0; i < src.position.size(); ++i) EXPECT_EQ(back.position[i], round_to_half(src.position[i]));
  EXPECT_EQ(back.component, src.component);
  EXPECT_EQ(back.bs_color_index, src.bs_color_index);
  EXPECT_EQ(back.joint_rest, src.joint_rest);
  // Serializing the dequantized data again gives the same bytes (f16 is a fixed point of the writer).
  auto again = serialize_model(back);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, good());
}

TEST(ModelFile, TensorsAreAlignedAndViewsAreZeroCopy) {
  const Model& m = test::small_demo_model();
  for (const TensorEntry& e : m.tensor_table()) EXPECT_EQ(e.offset % 256, 0u) << e.name;
  const auto* base = reinterpret_cast<const uint8_t*>(m.file_bytes().data());
  EXPECT_EQ(reinterpret_cast<const uint8_t*>(m.tensors().position.data()), base + m.tensor_table()[0].offset);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(base) % 256, 0u);
}

TEST(ModelFile, OpenMapsTheFileAndWriteIsAtomic) {
  const auto dir = test::temp_dir("model");
  const auto path = dir / "m.sca";
  ASSERT_TRUE(write_model_file(test::small_demo(), path).ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "m.sca.tmp"));
  auto m = ModelReader::open(path);
  ASSERT_TRUE(m.ok()) << m.message();
  EXPECT_EQ(m->content_id(), Sha256::hex(good()));
  auto missing = ModelReader::open(dir / "missing.sca");
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("missing.sca"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(ModelFile, WriterRefusesInconsistentData) {
  ModelData d = test::small_demo();
  d.opacity.pop_back();
  EXPECT_FALSE(serialize_model(d).ok());
  d = test::small_demo();
  d.skin_weight[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(serialize_model(d).ok());
}

// ---- header --------------------------------------------------------------------------------------

TEST(ModelFileMalformed, BadMagic) {
  Bytes b = good();
  b[3] = std::byte{'X'};
  expect_refused(b, "magic");
}

TEST(ModelFileMalformed, BadVersion) {
  Bytes b = good();
  b[8] = std::byte{2};
  expect_refused(b, "version");
}

TEST(ModelFileMalformed, ManifestLengthAboveLimit) {
  Bytes b = good();
  const uint32_t l = (1u << 20) + 1;
  std::memcpy(b.data() + 12, &l, 4);
  expect_refused(b, "manifest_length");
}

TEST(ModelFileMalformed, ManifestLengthBeyondFile) {
  Bytes b(good().begin(), good().begin() + 4096);
  const uint32_t l = 100000;
  std::memcpy(b.data() + 12, &l, 4);
  expect_refused(b, "manifest_length");
}

TEST(ModelFileMalformed, GarbageManifest) {
  Bytes b = good();
  for (size_t i = 16; i < 40; ++i) b[i] = std::byte{0xff};
  expect_refused(b, "manifest");
}

TEST(ModelFileMalformed, TruncatedAtEverySection) {
  const Bytes& g = good();
  std::vector<size_t> cuts = {0, 7, 8, 11, 12, 15, 16, 17, 16 + manifest_length(g) / 2, 16 + manifest_length(g)};
  const proto::ModelManifest manifest = manifest_of(g);
  for (const auto& t : manifest.tensors()) {
    cuts.push_back(t.offset());
    cuts.push_back(t.offset() + t.byte_length() / 2);
  }
  cuts.push_back(g.size() - 1);
  for (size_t cut : cuts) {
    Bytes b(g.begin(), g.begin() + static_cast<std::ptrdiff_t>(cut));
    auto m = ModelReader::parse(b);
    EXPECT_FALSE(m.ok()) << "accepted a file cut at " << cut;
    if (!m.ok()) {
      EXPECT_FALSE(m.message().empty());
    }
  }
}

TEST(ModelFileMalformed, TrailingBytes) {
  Bytes b = good();
  b.push_back(std::byte{0});
  expect_refused(b, "trailing");
}

TEST(ModelFileMalformed, FileAboveTheCap) {
  ModelReadOptions o;
  o.max_file_bytes = good().size() - 1;
  expect_refused(good(), "exceeds the limit", o);
}

TEST(ModelFileMalformed, NonZeroPadding) {
  Bytes b = good();
  const uint64_t pos_end = offset_of(b, "opacity") + 3000 * 2;  // opacity ends unaligned (6000 bytes)
  b[pos_end] = std::byte{1};
  expect_refused(b, "padding");
}

// ---- manifest ------------------------------------------------------------------------------------

TEST(ModelFileMalformed, CountOutOfRange) {
  expect_refused(with_manifest(good(), [](auto& m) { m.mutable_counts()->set_num_gaussians(0); }), "num_gaussians");
  expect_refused(with_manifest(good(), [](auto& m) { m.mutable_counts()->set_hidden_size(100000); }), "hidden_size");
}

TEST(ModelFileMalformed, WrongJointCount) {
  expect_refused(with_manifest(good(), [](auto& m) { m.mutable_counts()->set_num_joints(54); }), "num_joints");
}

TEST(ModelFileMalformed, ParentAfterChild) {
  expect_refused(with_manifest(good(), [](auto& m) { m.set_parents(5, 7); }), "parents[5]");
}

TEST(ModelFileMalformed, UnsupportedActivation) {
  expect_refused(with_manifest(good(), [](auto& m) { m.set_activation(proto::ACTIVATION_UNSPECIFIED); }), "activation");
}

TEST(ModelFileMalformed, WrongDtype) {
  expect_refused(with_manifest(good(), [](auto& m) { tensor(m, "position")->set_dtype(proto::DTYPE_F32); }), "position");
  expect_refused(with_manifest(good(), [](auto& m) { tensor(m, "component")->set_dtype(static_cast<proto::DType>(9)); }), "component");
}

TEST(ModelFileMalformed, ShapeDisagreesWithCounts) {
  expect_refused(with_manifest(good(), [](auto& m) {
    auto* t = tensor(m, "rotation");
    t->set_shape(1, 3);
    t->set_byte_length(3000 * 3 * 2);
  }), "rotation");
}

TEST(ModelFileMalformed, ShapeProductOverflows) {
  expect_refused(with_manifest(good(), [](auto& m) {
    auto* t = tensor(m, "log_scale");
    t->set_shape(0, 1ull << 40);
    t->set_shape(1, 1ull << 40);
  }), "overflows");
  expect_refused(with_manifest(good(), [](auto& m) {
    auto* t = tensor(m, "color");
    t->set_shape(0, 1ull << 62);
    t->set_shape(1, 3);
  }), "overflows");
}

TEST(ModelFileMalformed, RankTooHigh) {
  expect_refused(with_manifest(good(), [](auto& m) {
    for (int i = 0; i < 9; ++i) tensor(m, "opacity")->add_shape(1);
  }), "rank");
}

TEST(ModelFileMalformed, ByteLengthMismatch) {
  expect_refused(with_manifest(good(), [](auto& m) { tensor(m, "opacity")->set_byte_length(5998); }), "byte_length");
}

TEST(ModelFileMalformed, MisalignedOffset) {
  expect_refused(with_manifest(good(), [](auto& m) { tensor(m, "color")->set_offset(tensor(m, "color")->offset() + 8); }), "aligned");
}

TEST(ModelFileMalformed, OverlappingOffsets) {
  expect_refused(with_manifest(good(), [](auto& m) { tensor(m, "rotation")->set_offset(tensor(m, "position")->offset()); }), "overlaps");
}

TEST(ModelFileMalformed, OffsetOutOfBounds) {
  // The last tensor's bytes are listed but the file stops 256 bytes short of them.
  Bytes b(good().begin(), good().end() - 256);
  expect_refused(b, "joint_rest");
  expect_refused(b, "past the end");
}

TEST(ModelFileMalformed, MissingTensor) {
  expect_refused(with_manifest(good(), [](auto& m) { m.mutable_tensors()->RemoveLast(); }), "joint_rest");
}

TEST(ModelFileMalformed, UnknownOrDuplicateTensor) {
  expect_refused(with_manifest(good(), [](auto& m) { tensor(m, "mlp_b1")->set_name("mlp_b2"); }), "mlp_b2");
  expect_refused(with_manifest(good(), [](auto& m) { tensor(m, "mlp_b1")->set_name("mlp_b0"); }), "listed twice");
}

TEST(ModelFileMalformed, TooManyTensors) {
  expect_refused(with_manifest(good(), [](auto& m) {
    for (int i = 0; i < 64; ++i) *m.add_tensors() = m.tensors(0);
  }), "tensors");
}

TEST(ModelFileMalformed, BadDefaultCamera) {
  expect_refused(with_manifest(good(), [](auto& m) { m.mutable_default_camera()->add_world_to_camera(1.0); }), "default_camera");
  expect_refused(with_manifest(good(), [](auto& m) { m.mutable_default_camera()->set_fx(-5); }), "default_camera");
}

// ---- contents ------------------------------------------------------------------------------------

TEST(ModelFileMalformed, ErrorKindsAndFields) {
  ModelReadOptions o;
  o.max_file_bytes = good().size() - 1;
  auto capped = ModelReader::parse(good(), o);
  ASSERT_FALSE(capped);
  EXPECT_EQ(capped.code(), core::ErrorCode::kLimit);
  EXPECT_EQ(capped.error().field, "file");
  Bytes b = good();
  poke<uint16_t>(b, "skin_weight", 17, 0x7e00);
  auto nan = ModelReader::parse(b);
  ASSERT_FALSE(nan);
  EXPECT_EQ(nan.code(), core::ErrorCode::kInvalidData);
  EXPECT_EQ(nan.error().field, "tensor 'skin_weight'");
  auto missing = ModelReader::open("/nonexistent/avatar.sca");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.code(), core::ErrorCode::kNotFound) << missing.message();
}

TEST(ModelFileMalformed, NanWeight) {
  Bytes b = good();
  poke<uint16_t>(b, "skin_weight", 17, 0x7e00);
  expect_refused(b, "skin_weight");
}

TEST(ModelFileMalformed, InfinitePosition) {
  Bytes b = good();
  poke<uint16_t>(b, "position", 5, 0x7c00);
  expect_refused(b, "position");
}

TEST(ModelFileMalformed, WeightsDoNotSumToOne) {
  Bytes b = good();
  poke<uint16_t>(b, "node_weight", 0, float_to_half(0.9f));
  poke<uint16_t>(b, "node_weight", 1, float_to_half(0.9f));
  expect_refused(b, "node_weight");
}

TEST(ModelFileMalformed, NegativeWeight) {
  Bytes b = good();
  poke<uint16_t>(b, "skin_weight", 2, float_to_half(-0.5f));
  expect_refused(b, "skin_weight");
}

TEST(ModelFileMalformed, OpacityAboveOne) {
  Bytes b = good();
  poke<uint16_t>(b, "opacity", 100, float_to_half(1.5f));
  expect_refused(b, "opacity");
}

TEST(ModelFileMalformed, ComponentsNotAscending) {
  Bytes b = good();
  poke<uint16_t>(b, "component", 2999, 0);
  expect_refused(b, "component");
}

TEST(ModelFileMalformed, ComponentOutOfRange) {
  Bytes b = good();
  poke<uint16_t>(b, "component", 2999, 16);
  expect_refused(b, "component");
}

TEST(ModelFileMalformed, SkinJointOutOfRange) {
  Bytes b = good();
  poke<uint8_t>(b, "skin_joint", 40, 55);
  expect_refused(b, "skin_joint");
}

TEST(ModelFileMalformed, NodeIndexOutOfRange) {
  Bytes b = good();
  poke<uint16_t>(b, "node_index", 9, 150);
  expect_refused(b, "node_index");
}

TEST(ModelFileMalformed, KeptListNotAscending) {
  Bytes b = good();
  poke<uint32_t>(b, "bs_rotation_index", 11, peek<uint32_t>(b, "bs_rotation_index", 10));
  expect_refused(b, "bs_rotation_index");
}

TEST(ModelFileMalformed, KeptIndexBeyondN) {
  Bytes b = good();
  poke<uint32_t>(b, "bs_scale_index", 299, 3000);
  expect_refused(b, "bs_scale_index");
}

TEST(ModelFileMalformed, UsesExpressionNotBoolean) {
  Bytes b = good();
  poke<uint8_t>(b, "uses_expression", 3, 2);
  expect_refused(b, "uses_expression");
}

TEST(ModelFileMalformed, NodeComponentOutOfRange) {
  Bytes b = good();
  poke<uint16_t>(b, "node_component", 7, 16);
  expect_refused(b, "node_component");
}

TEST(ModelFileMalformed, NanBlendshape) {
  Bytes b = good();
  poke<uint16_t>(b, "bs_color", 33, 0x7c01);
  expect_refused(b, "bs_color");
}

TEST(ModelFileMalformed, NonFiniteRestJoint) {
  Bytes b = good();
  poke<float>(b, "joint_rest", 4, std::numeric_limits<float>::infinity());
  expect_refused(b, "joint_rest");
}

// ---- plausibility (docs/decisions.md, "Plausible models") -------------------------------------

TEST(ModelFileImplausible, GaussiansKilometresWide) {
  Bytes b = good();
  poke<uint16_t>(b, "log_scale", 7, float_to_half(15.0f));
  expect_refused(b, "tensor 'log_scale': element 7 is 15 log metres, outside the plausible range [-64, 5]");
}

TEST(ModelFileImplausible, SkeletonOutOfThisWorld) {
  Bytes b = good();
  poke<float>(b, "joint_rest", 4, 1e30f);
  expect_refused(b, "tensor 'joint_rest': element 4 is 1e+30 metres");
  b = good();
  poke<float>(b, "joint_rest", 5, -1e30f);
  expect_refused(b, "joint_rest");
}

TEST(ModelFileImplausible, VanishingFocalLength) {
  expect_refused(with_manifest(good(), [](auto& m) { m.mutable_default_camera()->set_fx(1e-300); }),
                 "default_camera: camera: focal lengths fx=1e-300");
  expect_refused(with_manifest(good(), [](auto& m) { m.mutable_default_camera()->set_cy(1e12); }), "principal point");
  expect_refused(with_manifest(good(), [](auto& m) { m.mutable_default_camera()->set_world_to_camera(3, 1e9); }), "translation");
}

TEST(ModelFileImplausible, EveryRangeIsEnforcedAtItsBounds) {
  for (const PlausibleRange& range : kPlausibleRanges) {
    if (std::string_view(range.tensor) == "joint_rest") continue;  // f32, covered above
    for (const float v : {range.lo, range.hi}) {
      Bytes b = good();
      poke<uint16_t>(b, range.tensor, 0, float_to_half(v));
      auto m = ModelReader::parse(b);
      if (std::string_view(range.tensor) == "rotation" || std::string_view(range.tensor).substr(0, 3) == "mlp" ||
          std::string_view(range.tensor).substr(0, 3) == "bs_") {
        // On the bound is plausible (values that only feed the decoder).
        EXPECT_TRUE(m.ok()) << range.tensor << " = " << v << ": " << (m ? "" : m.message());
      }
      Bytes beyond = good();
      poke<uint16_t>(beyond, range.tensor, 0, float_to_half(v < 0 ? 2 * v - 1 : 2 * v + 1));
      expect_refused(beyond, fmt::format("tensor '{}': element 0", range.tensor));
    }
  }
}

// Every single-byte corruption of the header and manifest is refused or accepted cleanly.
TEST(ModelFileMalformed, ByteFlipsNeverCrash) {
  const Bytes& g = good();
  const size_t end = 16 + manifest_length(g);
  for (size_t i = 0; i < end; i += 3) {
    Bytes b = g;
    b[i] ^= std::byte{0x5a};
    auto m = ModelReader::parse(b);
    if (!m.ok()) {
      EXPECT_FALSE(m.message().empty());
    }
  }
}

}  // namespace
}  // namespace splatcast::core
