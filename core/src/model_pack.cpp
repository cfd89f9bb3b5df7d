// The packed model file (docs/model-packing.md): quantisation, the container, and its reader.
#include "splatcast/core/model_pack.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "splatcast/core/half.h"
#include "splatcast/model.pb.h"

namespace splatcast::core {
namespace {

// The shape of a packed tensor, in the model's counts.
enum class Dim { kN, kG, kB, kH, kNs, kJ, kKr, kKs, kKc };
struct PackedSpec {
  const char* name;
  DType dtype;
  std::array<int64_t, 3> shape;  // a Dim (as a negative code) or a literal size; 0 ends the shape
};
constexpr int64_t d(Dim x) { return -1 - static_cast<int64_t>(x); }
constexpr int64_t N = d(Dim::kN), G = d(Dim::kG), B = d(Dim::kB), H = d(Dim::kH), NS = d(Dim::kNs), J = d(Dim::kJ),
                  KR = d(Dim::kKr), KS = d(Dim::kKs), KC = d(Dim::kKc);

// In file order. node_index is u16, or u32 with more than 65536 nodes (as in §6).
constexpr PackedSpec kPacked[] = {
    {"component_count", DType::kU32, {G, 0, 0}},
    {"position_q", DType::kU32, {N, 0, 0}},
    {"position_box", DType::kF32, {G, 6, 0}},
    {"rotation_q", DType::kU32, {N, 0, 0}},
    {"rotation_norm_q", DType::kU8, {N, 0, 0}},
    {"rotation_norm_range", DType::kF32, {G, 2, 0}},
    {"log_scale_q", DType::kU8, {N, 3, 0}},
    {"log_scale_range", DType::kF32, {G, 6, 0}},
    {"color_q", DType::kU8, {N, 3, 0}},
    {"color_range", DType::kF32, {G, 6, 0}},
    {"opacity_q", DType::kU8, {N, 0, 0}},
    {"opacity_range", DType::kF32, {G, 2, 0}},
    {"skin_joint", DType::kU8, {N, 4, 0}},
    {"skin_weight_q", DType::kU8, {N, 3, 0}},
    {"node_index", DType::kU16, {N, 3, 0}},
    {"node_weight_q", DType::kU8, {N, 2, 0}},
    {"uses_expression", DType::kU8, {G, 0, 0}},
    {"mlp_w0_q", DType::kU8, {G, H, 73}},
    {"mlp_w0_scale", DType::kF32, {G, H, 0}},
    {"mlp_b0", DType::kF32, {G, H, 0}},
    {"mlp_w1_q", DType::kU8, {G, B, H}},
    {"mlp_w1_scale", DType::kF32, {G, B, 0}},
    {"mlp_b1", DType::kF32, {G, B, 0}},
    {"bs_rotation_index", DType::kU32, {KR, 0, 0}},
    {"bs_rotation_q", DType::kU8, {KR, B, 4}},
    {"bs_rotation_scale", DType::kF32, {KR, 0, 0}},
    {"bs_scale_index", DType::kU32, {KS, 0, 0}},
    {"bs_scale_q", DType::kU8, {KS, B, 3}},
    {"bs_scale_scale", DType::kF32, {KS, 0, 0}},
    {"bs_color_index", DType::kU32, {KC, 0, 0}},
    {"bs_color_q", DType::kU8, {KC, B, 3}},
    {"bs_color_scale", DType::kF32, {KC, 0, 0}},
    {"node_component", DType::kU16, {NS, 0, 0}},
    {"bs_node_q", DType::kU8, {NS, B, 3}},
    {"bs_node_scale", DType::kF32, {NS, 0, 0}},
    {"joint_rest", DType::kF32, {J, 3, 0}},
};
constexpr size_t kNumPacked = std::size(kPacked);

uint64_t count_of(Dim x, const proto::ModelCounts& c) {
  switch (x) {
    case Dim::kN: return c.num_gaussians();
    case Dim::kG: return c.num_components();
    case Dim::kB: return c.feature_size();
    case Dim::kH: return c.hidden_size();
    case Dim::kNs: return c.num_nodes();
    case Dim::kJ: return c.num_joints();
    case Dim::kKr: return c.kept_rotation();
    case Dim::kKs: return c.kept_scale();
    case Dim::kKc: return c.kept_color();
  }
  return 0;
}

std::vector<uint64_t> shape_of(const PackedSpec& spec, const proto::ModelCounts& c) {
  std::vector<uint64_t> shape;
  for (int64_t s : spec.shape) {
    if (s == 0) break;
    shape.push_back(s < 0 ? count_of(static_cast<Dim>(-1 - s), c) : static_cast<uint64_t>(s));
  }
  return shape;
}

// Quantisers. Affine: [lo, hi] onto 0..levels; symmetric: ±scale·127 onto 1..255 around 128, so
// that a zero (the MLPs' pruned inputs) stays exactly zero.
uint32_t affine_q(float x, float lo, float hi, uint32_t levels) {
  if (!(hi > lo)) return 0;
  const double t = std::nearbyint((static_cast<double>(x) - lo) / (static_cast<double>(hi) - lo) * levels);
  return static_cast<uint32_t>(std::clamp(t, 0.0, static_cast<double>(levels)));
}
float affine_value(uint32_t q, float lo, float hi, uint32_t levels) {
  return hi > lo ? static_cast<float>(lo + (static_cast<double>(hi) - lo) * q / levels) : lo;
}
uint8_t symmetric_q(float x, float scale) {
  if (!(scale > 0)) return 128;
  return static_cast<uint8_t>(std::clamp(std::nearbyint(static_cast<double>(x) / scale), -127.0, 127.0) + 128);
}
float symmetric_value(uint8_t q, float scale) { return static_cast<float>((static_cast<int>(q) - 128) * static_cast<double>(scale)); }

// Rows of `width` values, one scale each.
void quantise_rows(const std::vector<float>& values, size_t width, std::vector<uint8_t>& q, std::vector<float>& scales) {
  const size_t rows = width ? values.size() / width : 0;
  q.resize(values.size());
  scales.resize(rows);
  for (size_t r = 0; r < rows; ++r) {
    float m = 0;
    for (size_t i = 0; i < width; ++i) m = std::max(m, std::fabs(values[r * width + i]));
    scales[r] = m / 127.0f;
    for (size_t i = 0; i < width; ++i) q[r * width + i] = symmetric_q(values[r * width + i], scales[r]);
  }
}
void dequantise_rows(std::span<const uint8_t> q, std::span<const float> scales, size_t width, std::vector<float>& out) {
  out.resize(q.size());
  for (size_t i = 0; i < q.size(); ++i) out[i] = symmetric_value(q[i], scales[i / width]);
}

// Per component, per channel: [lo, hi] of `values` ([N, channels]).
std::vector<float> component_ranges(const std::vector<float>& values, size_t channels, const std::vector<uint16_t>& component,
                                    uint32_t num_components) {
  std::vector<float> r(size_t{num_components} * channels * 2);
  for (size_t i = 0; i < r.size(); i += 2) {
    r[i] = std::numeric_limits<float>::max();
    r[i + 1] = std::numeric_limits<float>::lowest();
  }
  for (size_t k = 0; k < component.size(); ++k) {
    for (size_t c = 0; c < channels; ++c) {
      float* lohi = &r[(component[k] * channels + c) * 2];
      lohi[0] = std::min(lohi[0], values[k * channels + c]);
      lohi[1] = std::max(lohi[1], values[k * channels + c]);
    }
  }
  for (size_t i = 0; i < r.size(); i += 2) {
    if (r[i] > r[i + 1]) r[i] = r[i + 1] = 0;  // a component without Gaussians
  }
  return r;
}

constexpr std::array<uint32_t, 3> kPositionLevels = {2047, 2047, 1023};  // 11, 11 and 10 bits
constexpr std::array<int, 3> kPositionShift = {0, 11, 22};
constexpr float kRotationSpan = 0.70710678f;  // the three smaller components of a unit quaternion
constexpr std::array<uint32_t, 3> kRotationLevels = {1023, 1023, 511};  // 10, 10 and 9 bits
constexpr std::array<int, 3> kRotationShift = {0, 10, 20};

uint32_t pack_rotation(const float* q) {
  const double n = std::sqrt(double{q[0]} * q[0] + double{q[1]} * q[1] + double{q[2]} * q[2] + double{q[3]} * q[3]);
  if (n < 1e-12) return 0;
  size_t largest = 0;
  for (size_t i = 1; i < 4; ++i) {
    if (std::fabs(q[i]) > std::fabs(q[largest])) largest = i;
  }
  const bool negative = q[largest] < 0;
  uint32_t bits = static_cast<uint32_t>(largest) << 29 | (negative ? 1u << 31 : 0u);
  size_t slot = 0;
  for (size_t i = 0; i < 4; ++i) {
    if (i == largest) continue;
    const auto v = static_cast<float>((negative ? -q[i] : q[i]) / n);
    bits |= affine_q(v, -kRotationSpan, kRotationSpan, kRotationLevels[slot]) << kRotationShift[slot];
    ++slot;
  }
  return bits;
}

void unpack_rotation(uint32_t bits, float norm, float* q) {
  const size_t largest = (bits >> 29) & 3;
  const bool negative = (bits >> 31) != 0;
  double sum = 0;
  std::array<float, 3> small{};
  for (size_t s = 0; s < 3; ++s) {
    const uint32_t levels = kRotationLevels[s];
    small[s] = affine_value((bits >> kRotationShift[s]) & levels, -kRotationSpan, kRotationSpan, levels);
    sum += double{small[s]} * small[s];
  }
  const auto big = static_cast<float>(std::sqrt(std::max(0.0, 1.0 - sum)));
  size_t slot = 0;
  for (size_t i = 0; i < 4; ++i) {
    const float u = i == largest ? big : small[slot++];
    q[i] = (negative ? -u : u) * norm;
  }
}

template <class T>
std::vector<std::byte> bytes_of(const std::vector<T>& v) {
  std::vector<std::byte> out(v.size() * sizeof(T));
  if (!v.empty()) std::memcpy(out.data(), v.data(), out.size());
  return out;
}

void put_u32(std::vector<std::byte>& out, size_t at, uint32_t v) {
  for (int b = 0; b < 4; ++b) out[at + static_cast<size_t>(b)] = static_cast<std::byte>((v >> (8 * b)) & 0xff);
}
uint32_t get_u32(const std::byte* p) {
  uint32_t v = 0;
  for (int b = 0; b < 4; ++b) v |= static_cast<uint32_t>(p[b]) << (8 * b);
  return v;
}

}  // namespace

bool is_packed_model(std::span<const std::byte> bytes) {
  return bytes.size() >= 8 && std::memcmp(bytes.data(), kPackedModelMagic, 8) == 0;
}

Result<std::vector<std::byte>> pack_model(const ModelData& data, const PackOptions& options) {
  if (auto check = serialize_model(data); !check) return make_error("pack: {}", check.message());
  const uint32_t n = data.num_gaussians(), g = data.num_components;
  std::vector<uint32_t> component_count(g, 0);
  for (size_t k = 0; k < n; ++k) {
    if (k > 0 && data.component[k] < data.component[k - 1]) {
      return make_error("pack: the Gaussians are not sorted by component (Gaussian {})", k);
    }
    ++component_count[data.component[k]];
  }
  std::vector<std::vector<std::byte>> blobs(kNumPacked);
  auto put = [&](const char* name, std::vector<std::byte> bytes) {
    for (size_t i = 0; i < kNumPacked; ++i) {
      if (std::strcmp(kPacked[i].name, name) == 0) blobs[i] = std::move(bytes);
    }
  };
  put("component_count", bytes_of(component_count));

  // Positions in their component's box.
  std::vector<float> box(size_t{g} * 6);
  {
    const std::vector<float> r = component_ranges(data.position, 3, data.component, g);
    for (size_t c = 0; c < g; ++c) {
      for (size_t a = 0; a < 3; ++a) {
        box[6 * c + a] = r[(c * 3 + a) * 2];
        box[6 * c + 3 + a] = r[(c * 3 + a) * 2 + 1];
      }
    }
    std::vector<uint32_t> q(n);
    for (size_t k = 0; k < n; ++k) {
      const float* b = &box[6 * size_t{data.component[k]}];
      for (size_t a = 0; a < 3; ++a) {
        q[k] |= affine_q(data.position[3 * k + a], b[a], b[3 + a], kPositionLevels[a]) << kPositionShift[a];
      }
    }
    put("position_q", bytes_of(q));
    put("position_box", bytes_of(box));
  }
  // Rotations: smallest-three of the unit quaternion, and its norm (the decoder adds blendshape
  // correctives to the stored quaternion before normalising, so its length matters).
  {
    std::vector<uint32_t> q(n);
    std::vector<float> norms(n);
    for (size_t k = 0; k < n; ++k) {
      q[k] = pack_rotation(&data.rotation[4 * k]);
      const float* r = &data.rotation[4 * k];
      norms[k] = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
    }
    const std::vector<float> range = component_ranges(norms, 1, data.component, g);
    std::vector<uint8_t> nq(n);
    for (size_t k = 0; k < n; ++k) {
      nq[k] = static_cast<uint8_t>(affine_q(norms[k], range[2 * data.component[k]], range[2 * data.component[k] + 1], 255));
    }
    put("rotation_q", bytes_of(q));
    put("rotation_norm_q", bytes_of(nq));
    put("rotation_norm_range", bytes_of(range));
  }
  // 8 bits on per-component ranges.
  auto put_ranged = [&](const char* q_name, const char* range_name, const std::vector<float>& values, size_t channels) {
    const std::vector<float> range = component_ranges(values, channels, data.component, g);
    std::vector<uint8_t> q(values.size());
    for (size_t k = 0; k < n; ++k) {
      for (size_t c = 0; c < channels; ++c) {
        const float* lohi = &range[(data.component[k] * channels + c) * 2];
        q[k * channels + c] = static_cast<uint8_t>(affine_q(values[k * channels + c], lohi[0], lohi[1], 255));
      }
    }
    put(q_name, bytes_of(q));
    put(range_name, bytes_of(range));
  };
  put_ranged("log_scale_q", "log_scale_range", data.log_scale, 3);
  put_ranged("color_q", "color_range", data.color, 3);
  put_ranged("opacity_q", "opacity_range", data.opacity, 1);
  // Weights that sum to 1: all but the first (skin) or the last (nodes) at 8 bits.
  put("skin_joint", bytes_of(data.skin_joint));
  {
    std::vector<uint8_t> sw(size_t{n} * 3), nw(size_t{n} * 2);
    // The implied weight must not come out negative: round the stored ones down until it does not.
    auto fit = [](uint8_t* q, size_t count) {
      for (;;) {
        float sum = 0;
        for (size_t m = 0; m < count; ++m) sum += affine_value(q[m], 0, 1, 255);
        if (sum <= 1.0f) return;
        *std::max_element(q, q + count) -= 1;
      }
    };
    for (size_t k = 0; k < n; ++k) {
      for (size_t m = 0; m < 3; ++m) sw[3 * k + m] = static_cast<uint8_t>(affine_q(data.skin_weight[4 * k + 1 + m], 0, 1, 255));
      for (size_t m = 0; m < 2; ++m) nw[2 * k + m] = static_cast<uint8_t>(affine_q(data.node_weight[3 * k + m], 0, 1, 255));
      fit(&sw[3 * k], 3);
      fit(&nw[2 * k], 2);
    }
    put("skin_weight_q", bytes_of(sw));
    put("node_weight_q", bytes_of(nw));
  }
  if (data.num_nodes > 65536) {
    put("node_index", bytes_of(data.node_index));
  } else {
    put("node_index", bytes_of(std::vector<uint16_t>(data.node_index.begin(), data.node_index.end())));
  }
  put("uses_expression", bytes_of(data.uses_expression));
  auto put_rows = [&](const char* q_name, const char* scale_name, const std::vector<float>& values, size_t width) {
    std::vector<uint8_t> q;
    std::vector<float> scales;
    quantise_rows(values, width, q, scales);
    put(q_name, bytes_of(q));
    put(scale_name, bytes_of(scales));
  };
  put_rows("mlp_w0_q", "mlp_w0_scale", data.mlp_w0, 73);
  put("mlp_b0", bytes_of(data.mlp_b0));
  put_rows("mlp_w1_q", "mlp_w1_scale", data.mlp_w1, data.hidden_size);
  put("mlp_b1", bytes_of(data.mlp_b1));
  put("bs_rotation_index", bytes_of(data.bs_rotation_index));
  put_rows("bs_rotation_q", "bs_rotation_scale", data.bs_rotation, size_t{data.feature_size} * 4);
  put("bs_scale_index", bytes_of(data.bs_scale_index));
  put_rows("bs_scale_q", "bs_scale_scale", data.bs_scale, size_t{data.feature_size} * 3);
  put("bs_color_index", bytes_of(data.bs_color_index));
  put_rows("bs_color_q", "bs_color_scale", data.bs_color, size_t{data.feature_size} * 3);
  put("node_component", bytes_of(data.node_component));
  put_rows("bs_node_q", "bs_node_scale", data.bs_node, size_t{data.feature_size} * 3);
  put("joint_rest", bytes_of(data.joint_rest));

  proto::ModelManifest manifest = manifest_without_tensors(data);
  std::vector<std::byte> region;
  for (size_t i = 0; i < kNumPacked; ++i) {
    const PackedSpec& spec = kPacked[i];
    auto* info = manifest.add_tensors();
    info->set_name(spec.name);
    DType dtype = spec.dtype;
    if (std::strcmp(spec.name, "node_index") == 0 && data.num_nodes > 65536) dtype = DType::kU32;
    info->set_dtype(static_cast<proto::DType>(dtype));
    uint64_t elements = 1;
    for (uint64_t dim : shape_of(spec, manifest.counts())) {
      info->add_shape(dim);
      elements *= dim;
    }
    if (elements * dtype_size(dtype) != blobs[i].size()) {
      return make_error("pack: '{}' holds {} bytes for {} elements of {}", spec.name, blobs[i].size(), elements, dtype_name(dtype));
    }
    region.resize((region.size() + 3) / 4 * 4);  // 4-byte aligned
    info->set_offset(region.size());
    info->set_byte_length(blobs[i].size());
    region.insert(region.end(), blobs[i].begin(), blobs[i].end());
  }
  // Deterministic: the same model packs to the same bytes, so its content id, and every viewer's
  // cache of it, survives a re-pack (make run packs anew).
  const std::string manifest_bytes = serialize_manifest(manifest);
  if (manifest_bytes.size() > kMaxManifestBytes) return make_error("pack: manifest of {} bytes", manifest_bytes.size());
  std::vector<std::byte> stored = region;
  if (options.deflate) {
    uLongf length = compressBound(static_cast<uLong>(region.size()));
    stored.resize(length);
    if (compress2(reinterpret_cast<Bytef*>(stored.data()), &length, reinterpret_cast<const Bytef*>(region.data()),
                  static_cast<uLong>(region.size()), options.deflate_level) != Z_OK) {
      return make_error("pack: deflate failed");
    }
    stored.resize(length);
  }
  std::vector<std::byte> file(kPackedHeaderBytes + manifest_bytes.size() + stored.size());
  std::memcpy(file.data(), kPackedModelMagic, 8);
  put_u32(file, 8, kPackedModelVersion);
  put_u32(file, 12, static_cast<uint32_t>(manifest_bytes.size()));
  put_u32(file, 16, static_cast<uint32_t>(region.size() & 0xffffffffu));
  put_u32(file, 20, static_cast<uint32_t>(uint64_t{region.size()} >> 32));
  put_u32(file, 24, options.deflate ? 1u : 0u);
  put_u32(file, 28, 0);
  std::memcpy(file.data() + kPackedHeaderBytes, manifest_bytes.data(), manifest_bytes.size());
  if (!stored.empty()) std::memcpy(file.data() + kPackedHeaderBytes + manifest_bytes.size(), stored.data(), stored.size());
  return file;
}

Result<ModelData> unpack_model(std::span<const std::byte> file, const ModelReadOptions& options) {
  if (file.size() > options.max_file_bytes) {
    return make_error(ErrorCode::kLimit, "file: {} bytes exceeds the limit of {} bytes", file.size(), options.max_file_bytes);
  }
  if (file.size() < kPackedHeaderBytes) return make_error("header: truncated ({} bytes, a packed model needs at least 32)", file.size());
  if (!is_packed_model(file)) return make_error("magic: not a packed Splatcast model (expected 'SPLATCAP')");
  const uint32_t version = get_u32(file.data() + 8);
  if (version != kPackedModelVersion) return make_error("version: packed version {} is not supported (this reader knows 1)", version);
  const uint32_t manifest_length = get_u32(file.data() + 12);
  const uint64_t data_length = get_u32(file.data() + 16) | uint64_t{get_u32(file.data() + 20)} << 32;
  const uint32_t flags = get_u32(file.data() + 24);
  if (manifest_length > kMaxManifestBytes) return make_error(ErrorCode::kLimit, "manifest_length: {} bytes exceeds the limit", manifest_length);
  if (kPackedHeaderBytes + uint64_t{manifest_length} > file.size()) return make_error("manifest_length: {} bytes run past the end", manifest_length);
  if (flags > 1 || get_u32(file.data() + 28) != 0) return make_error("flags: {} (only bit 0, deflate, is defined; the reserved word must be 0)", flags);
  if (data_length > options.max_file_bytes) {
    return make_error(ErrorCode::kLimit, "data_length: {} bytes exceeds the limit of {} bytes", data_length, options.max_file_bytes);
  }
  proto::ModelManifest manifest;
  if (!manifest.ParseFromArray(file.data() + kPackedHeaderBytes, static_cast<int>(manifest_length))) {
    return make_error("manifest: {} bytes are not a valid ModelManifest protobuf message", manifest_length);
  }
  // The data region, inflated to exactly its declared length.
  const std::span<const std::byte> stored = file.subspan(kPackedHeaderBytes + manifest_length);
  std::vector<std::byte> region;
  if (flags & 1) {
    // Deflate expands at most 1032:1: a larger claim is refused before anything is allocated.
    if (data_length > 1032 * uint64_t{stored.size()} + 64) {
      return make_error("data_length: {} bytes cannot come from a {}-byte deflate stream", data_length, stored.size());
    }
    region.resize(data_length);
    z_stream z{};
    if (inflateInit(&z) != Z_OK) return make_error("data: inflate could not start");
    z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(stored.data()));
    z.avail_in = static_cast<uInt>(std::min<size_t>(stored.size(), UINT32_MAX));
    z.next_out = reinterpret_cast<Bytef*>(region.data());
    z.avail_out = static_cast<uInt>(std::min<uint64_t>(data_length, UINT32_MAX));
    const int rc = inflate(&z, Z_FINISH);
    const uint64_t produced = z.total_out, consumed = z.total_in;
    inflateEnd(&z);
    if (rc != Z_STREAM_END || produced != data_length || consumed != stored.size()) {
      return make_error("data: the deflate stream does not inflate to exactly {} bytes ending the file (got {} from {} of {} bytes)",
                        data_length, produced, consumed, stored.size());
    }
  } else {
    if (stored.size() != data_length) return make_error("data: {} bytes after the manifest (need {})", stored.size(), data_length);
    region.assign(stored.begin(), stored.end());
  }
  // The tensor table: exactly the packed tensors, in order, shaped by the counts, in the region.
  const proto::ModelCounts& c = manifest.counts();
  if (manifest.tensors_size() != static_cast<int>(kNumPacked)) {
    return make_error("tensors: {} in the table (a packed model has {})", manifest.tensors_size(), kNumPacked);
  }
  std::array<std::span<const std::byte>, kNumPacked> views;
  for (size_t i = 0; i < kNumPacked; ++i) {
    const PackedSpec& spec = kPacked[i];
    const proto::TensorInfo& t = manifest.tensors(static_cast<int>(i));
    if (t.name() != spec.name) return make_error("tensors[{}]: '{}' where '{}' belongs", i, t.name(), spec.name);
    DType want = spec.dtype;
    if (std::strcmp(spec.name, "node_index") == 0 && c.num_nodes() > 65536) want = DType::kU32;
    if (t.dtype() != static_cast<proto::DType>(want)) return make_error("tensor '{}': dtype {} (need {})", spec.name, static_cast<int>(t.dtype()), dtype_name(want));
    const std::vector<uint64_t> shape = shape_of(spec, c);
    if (t.shape_size() != static_cast<int>(shape.size())) return make_error("tensor '{}': {} dimensions (need {})", spec.name, t.shape_size(), shape.size());
    uint64_t bytes = dtype_size(want);
    for (size_t a = 0; a < shape.size(); ++a) {
      if (t.shape(static_cast<int>(a)) != shape[a]) return make_error("tensor '{}': dimension {} is {} (the counts say {})", spec.name, a, t.shape(static_cast<int>(a)), shape[a]);
      if (shape[a] != 0 && bytes > data_length / shape[a]) return make_error("tensor '{}': larger than the data region", spec.name);
      bytes *= shape[a];
    }
    if (t.byte_length() != bytes) return make_error("tensor '{}': {} bytes (its shape needs {})", spec.name, t.byte_length(), bytes);
    if (t.offset() % 4 != 0 || t.offset() > data_length || bytes > data_length - t.offset()) {
      return make_error("tensor '{}': offset {} and {} bytes do not lie 4-aligned in the {}-byte data region", spec.name, t.offset(), bytes, data_length);
    }
    views[i] = std::span<const std::byte>(region).subspan(t.offset(), bytes);
  }
  auto find = [&](const char* name) -> std::span<const std::byte> {
    for (size_t i = 0; i < kNumPacked; ++i) {
      if (std::strcmp(kPacked[i].name, name) == 0) return views[i];
    }
    return {};
  };
  auto as = [&](const char* name, auto tag) {
    using T = decltype(tag);
    const auto bytes = find(name);
    std::vector<T> v(bytes.size() / sizeof(T));
    if (!v.empty()) std::memcpy(v.data(), bytes.data(), bytes.size());
    return v;
  };
  auto finite = [&](const char* name, const std::vector<float>& v, bool nonnegative) -> Status {
    for (size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i]) || (nonnegative && v[i] < 0)) return make_error("tensor '{}'[{}]: {} is not a {}finite number", name, i, v[i], nonnegative ? "non-negative " : "");
    }
    return ok_status();
  };

  ModelData d;
  d.name = manifest.name();
  d.num_components = c.num_components();
  d.feature_size = c.feature_size();
  d.hidden_size = c.hidden_size();
  d.num_nodes = c.num_nodes();
  d.parents.assign(manifest.parents().begin(), manifest.parents().end());
  if (manifest.has_default_camera()) {
    auto cam = camera_from_proto(manifest.default_camera());
    if (!cam) return cam.error();
    d.default_camera = *cam;
  }
  const auto& prov = manifest.provenance();
  d.generator = prov.generator();
  d.training_set = prov.training_set();
  d.seed = prov.seed();
  d.notes = prov.notes();
  for (const auto& [k, v] : prov.metrics()) d.metrics[k] = v;

  const uint64_t n = c.num_gaussians(), g = c.num_components();
  const auto counts = as("component_count", uint32_t{});
  uint64_t total = 0;
  d.component.reserve(n);
  for (size_t comp = 0; comp < g; ++comp) {
    total += counts[comp];
    if (total > n) return make_error("tensor 'component_count': components hold more than the {} Gaussians", n);
    d.component.insert(d.component.end(), counts[comp], static_cast<uint16_t>(comp));
  }
  if (total != n) return make_error("tensor 'component_count': components hold {} of the {} Gaussians", total, n);
  if (g > 65536) return make_error("counts: {} components (component indices are u16)", g);

  const auto box = as("position_box", float{});
  if (auto s = finite("position_box", box, false); !s) return s.error();
  const auto pq = as("position_q", uint32_t{});
  d.position.resize(n * 3);
  for (size_t k = 0; k < n; ++k) {
    const float* b = &box[6 * size_t{d.component[k]}];
    for (size_t a = 0; a < 3; ++a) {
      d.position[3 * k + a] = affine_value((pq[k] >> kPositionShift[a]) & kPositionLevels[a], b[a], b[3 + a], kPositionLevels[a]);
    }
  }
  auto ranged = [&](const char* q_name, const char* range_name, size_t channels, std::vector<float>& out) -> Status {
    const auto range = as(range_name, float{});
    if (auto s = finite(range_name, range, false); !s) return s;
    const auto q = as(q_name, uint8_t{});
    out.resize(q.size());
    for (size_t k = 0; k < n; ++k) {
      for (size_t ch = 0; ch < channels; ++ch) {
        const float* lohi = &range[(d.component[k] * channels + ch) * 2];
        out[k * channels + ch] = affine_value(q[k * channels + ch], lohi[0], lohi[1], 255);
      }
    }
    return ok_status();
  };
  std::vector<float> norms;
  if (auto s = ranged("rotation_norm_q", "rotation_norm_range", 1, norms); !s) return s.error();
  const auto rq = as("rotation_q", uint32_t{});
  d.rotation.resize(n * 4);
  for (size_t k = 0; k < n; ++k) unpack_rotation(rq[k], norms[k], &d.rotation[4 * k]);
  if (auto s = ranged("log_scale_q", "log_scale_range", 3, d.log_scale); !s) return s.error();
  if (auto s = ranged("color_q", "color_range", 3, d.color); !s) return s.error();
  if (auto s = ranged("opacity_q", "opacity_range", 1, d.opacity); !s) return s.error();
  d.skin_joint = as("skin_joint", uint8_t{});
  const auto sw = as("skin_weight_q", uint8_t{});
  const auto nw = as("node_weight_q", uint8_t{});
  d.skin_weight.resize(n * 4);
  d.node_weight.resize(n * 3);
  for (size_t k = 0; k < n; ++k) {
    float rest = 0;
    for (size_t m = 0; m < 3; ++m) rest += d.skin_weight[4 * k + 1 + m] = affine_value(sw[3 * k + m], 0, 1, 255);
    d.skin_weight[4 * k] = std::max(0.0f, 1.0f - rest);
    const float a = affine_value(nw[2 * k], 0, 1, 255), b = affine_value(nw[2 * k + 1], 0, 1, 255);
    d.node_weight[3 * k] = a;
    d.node_weight[3 * k + 1] = b;
    d.node_weight[3 * k + 2] = std::max(0.0f, 1.0f - (a + b));
  }
  if (c.num_nodes() > 65536) {
    d.node_index = as("node_index", uint32_t{});
  } else {
    const auto idx = as("node_index", uint16_t{});
    d.node_index.assign(idx.begin(), idx.end());
  }
  d.uses_expression = as("uses_expression", uint8_t{});
  auto rows = [&](const char* q_name, const char* scale_name, size_t width, std::vector<float>& out) -> Status {
    const auto scales = as(scale_name, float{});
    if (auto s = finite(scale_name, scales, true); !s) return s;
    if (width == 0) return make_error("tensor '{}': rows of no values", q_name);
    dequantise_rows(as(q_name, uint8_t{}), scales, width, out);
    return ok_status();
  };
  const size_t bw = c.feature_size();
  if (auto s = rows("mlp_w0_q", "mlp_w0_scale", 73, d.mlp_w0); !s) return s.error();
  d.mlp_b0 = as("mlp_b0", float{});
  if (auto s = rows("mlp_w1_q", "mlp_w1_scale", c.hidden_size(), d.mlp_w1); !s) return s.error();
  d.mlp_b1 = as("mlp_b1", float{});
  d.bs_rotation_index = as("bs_rotation_index", uint32_t{});
  if (auto s = rows("bs_rotation_q", "bs_rotation_scale", bw * 4, d.bs_rotation); !s) return s.error();
  d.bs_scale_index = as("bs_scale_index", uint32_t{});
  if (auto s = rows("bs_scale_q", "bs_scale_scale", bw * 3, d.bs_scale); !s) return s.error();
  d.bs_color_index = as("bs_color_index", uint32_t{});
  if (auto s = rows("bs_color_q", "bs_color_scale", bw * 3, d.bs_color); !s) return s.error();
  d.node_component = as("node_component", uint16_t{});
  if (auto s = rows("bs_node_q", "bs_node_scale", bw * 3, d.bs_node); !s) return s.error();
  d.joint_rest = as("joint_rest", float{});
  return d;
}

}  // namespace splatcast::core
