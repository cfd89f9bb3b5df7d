// The packed model file (docs/model-packing.md): quantisation, the importance order and its
// levels, the container, and its reader (of a whole file, or of a prefix as a preview).
#include "splatcast/core/model_pack.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>

#include "splatcast/core/half.h"
#include "splatcast/model.pb.h"

namespace splatcast::core {
namespace {

// The shape of a packed tensor, in its part's counts.
enum class Dim { kN, kG, kB, kH, kNs, kJ, kKr, kKs, kKc, kL };
struct PackedSpec {
  const char* name;
  DType dtype;
  std::array<int64_t, 3> shape;  // a Dim (as a negative code) or a literal size; 0 ends the shape
};
constexpr int64_t d(Dim x) { return -1 - static_cast<int64_t>(x); }
constexpr int64_t N = d(Dim::kN), G = d(Dim::kG), B = d(Dim::kB), H = d(Dim::kH), NS = d(Dim::kNs), J = d(Dim::kJ),
                  KR = d(Dim::kKr), KS = d(Dim::kKs), KC = d(Dim::kKc), L = d(Dim::kL);

// Part 0, the head: everything but the Gaussians' own values. In file order.
constexpr PackedSpec kHead[] = {
    {"level_count", DType::kU32, {L, G, 0}},
    {"position_box", DType::kF32, {G, 6, 0}},
    {"rotation_norm_range", DType::kF32, {G, 2, 0}},
    {"log_scale_range", DType::kF32, {G, 6, 0}},
    {"color_range", DType::kF32, {G, 6, 0}},
    {"opacity_range", DType::kF32, {G, 2, 0}},
    {"uses_expression", DType::kU8, {G, 0, 0}},
    {"mlp_w0_q", DType::kU8, {G, H, 73}},
    {"mlp_w0_scale", DType::kF32, {G, H, 0}},
    {"mlp_b0", DType::kF32, {G, H, 0}},
    {"mlp_w1_q", DType::kU8, {G, B, H}},
    {"mlp_w1_scale", DType::kF32, {G, B, 0}},
    {"mlp_b1", DType::kF32, {G, B, 0}},
    {"bs_rotation_index", DType::kU32, {KR, 0, 0}},
    {"bs_scale_index", DType::kU32, {KS, 0, 0}},
    {"bs_color_index", DType::kU32, {KC, 0, 0}},
    {"node_component", DType::kU16, {NS, 0, 0}},
    {"bs_node_q", DType::kU8, {NS, B, 3}},
    {"bs_node_scale", DType::kF32, {NS, 0, 0}},
    {"joint_rest", DType::kF32, {J, 3, 0}},
};
// Parts 1..L, the levels: their Gaussians' values (N, Kr, Ks, Kc are the level's). In file order.
// node_index is u16, or u32 with more than 65536 nodes (as in §6).
constexpr PackedSpec kLevel[] = {
    {"position_q", DType::kU32, {N, 0, 0}},
    {"rotation_q", DType::kU32, {N, 0, 0}},
    {"rotation_norm_q", DType::kU8, {N, 0, 0}},
    {"log_scale_q", DType::kU8, {N, 3, 0}},
    {"color_q", DType::kU8, {N, 3, 0}},
    {"opacity_q", DType::kU8, {N, 0, 0}},
    {"skin_joint", DType::kU8, {N, 4, 0}},
    {"skin_weight_q", DType::kU8, {N, 3, 0}},
    {"node_index", DType::kU16, {N, 3, 0}},
    {"node_weight_q", DType::kU8, {N, 2, 0}},
    {"bs_rotation_q", DType::kU8, {KR, B, 4}},
    {"bs_rotation_scale", DType::kF32, {KR, 0, 0}},
    {"bs_scale_q", DType::kU8, {KS, B, 3}},
    {"bs_scale_scale", DType::kF32, {KS, 0, 0}},
    {"bs_color_q", DType::kU8, {KC, B, 3}},
    {"bs_color_scale", DType::kF32, {KC, 0, 0}},
};
constexpr size_t kNumHead = std::size(kHead), kNumLevel = std::size(kLevel);

// The counts a part's shapes are given in: the model's (the head), or a level's Gaussians and
// kept rows with the model's other counts.
struct Counts {
  uint64_t n = 0, g = 0, b = 0, h = 0, ns = 0, j = 0, kr = 0, ks = 0, kc = 0, levels = 0;
};
Counts counts_of(const proto::ModelCounts& c, uint64_t levels) {
  return {c.num_gaussians(), c.num_components(), c.feature_size(), c.hidden_size(), c.num_nodes(), c.num_joints(),
          c.kept_rotation(), c.kept_scale(), c.kept_color(), levels};
}
uint64_t count_of(Dim x, const Counts& c) {
  switch (x) {
    case Dim::kN: return c.n;
    case Dim::kG: return c.g;
    case Dim::kB: return c.b;
    case Dim::kH: return c.h;
    case Dim::kNs: return c.ns;
    case Dim::kJ: return c.j;
    case Dim::kKr: return c.kr;
    case Dim::kKs: return c.ks;
    case Dim::kKc: return c.kc;
    case Dim::kL: return c.levels;
  }
  return 0;
}
std::vector<uint64_t> shape_of(const PackedSpec& spec, const Counts& c) {
  std::vector<uint64_t> shape;
  for (int64_t s : spec.shape) {
    if (s == 0) break;
    shape.push_back(s < 0 ? count_of(static_cast<Dim>(-1 - s), c) : static_cast<uint64_t>(s));
  }
  return shape;
}
DType dtype_of(const PackedSpec& spec, uint64_t num_nodes) {
  return std::strcmp(spec.name, "node_index") == 0 && num_nodes > 65536 ? DType::kU32 : spec.dtype;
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
void put_u64(std::vector<std::byte>& out, size_t at, uint64_t v) {
  put_u32(out, at, static_cast<uint32_t>(v & 0xffffffffu));
  put_u32(out, at + 4, static_cast<uint32_t>(v >> 32));
}
uint32_t get_u32(const std::byte* p) {
  uint32_t v = 0;
  for (int b = 0; b < 4; ++b) v |= static_cast<uint32_t>(p[b]) << (8 * b);
  return v;
}
uint64_t get_u64(const std::byte* p) { return get_u32(p) | uint64_t{get_u32(p + 4)} << 32; }

// One part being written: its tensors 4-byte aligned, each entered in the manifest's table.
Status add_tensor(proto::ModelManifest& manifest, std::vector<std::byte>& part, const PackedSpec& spec, const Counts& counts,
                  uint64_t num_nodes, const std::vector<std::byte>& bytes) {
  auto* info = manifest.add_tensors();
  info->set_name(spec.name);
  const DType dtype = dtype_of(spec, num_nodes);
  info->set_dtype(static_cast<proto::DType>(dtype));
  uint64_t elements = 1;
  for (uint64_t dim : shape_of(spec, counts)) {
    info->add_shape(dim);
    elements *= dim;
  }
  if (elements * dtype_size(dtype) != bytes.size()) {
    return make_error("pack: '{}' holds {} bytes for {} elements of {}", spec.name, bytes.size(), elements, dtype_name(dtype));
  }
  part.resize((part.size() + 3) / 4 * 4);
  info->set_offset(part.size());
  info->set_byte_length(bytes.size());
  part.insert(part.end(), bytes.begin(), bytes.end());
  return ok_status();
}

// A table entry checked against its spec and part: name, dtype, shape, length, 4-aligned inside.
Status check_entry(const proto::TensorInfo& t, size_t index, const PackedSpec& spec, const Counts& counts, uint64_t num_nodes,
                   uint64_t part_bytes, size_t part) {
  if (t.name() != spec.name) return make_error("tensors[{}]: '{}' where '{}' belongs (part {})", index, t.name(), spec.name, part);
  const DType want = dtype_of(spec, num_nodes);
  if (t.dtype() != static_cast<proto::DType>(want)) {
    return make_error("tensor '{}' (part {}): dtype {} (need {})", spec.name, part, static_cast<int>(t.dtype()), dtype_name(want));
  }
  const std::vector<uint64_t> shape = shape_of(spec, counts);
  if (t.shape_size() != static_cast<int>(shape.size())) {
    return make_error("tensor '{}' (part {}): {} dimensions (need {})", spec.name, part, t.shape_size(), shape.size());
  }
  uint64_t bytes = dtype_size(want);
  for (size_t a = 0; a < shape.size(); ++a) {
    if (t.shape(static_cast<int>(a)) != shape[a]) {
      return make_error("tensor '{}' (part {}): dimension {} is {} (the counts say {})", spec.name, part, a, t.shape(static_cast<int>(a)), shape[a]);
    }
    if (shape[a] != 0 && bytes > part_bytes / shape[a]) return make_error("tensor '{}' (part {}): larger than its part", spec.name, part);
    bytes *= shape[a];
  }
  if (t.byte_length() != bytes) return make_error("tensor '{}' (part {}): {} bytes (its shape needs {})", spec.name, part, t.byte_length(), bytes);
  if (t.offset() % 4 != 0 || t.offset() > part_bytes || bytes > part_bytes - t.offset()) {
    return make_error("tensor '{}': offset {} and {} bytes do not lie 4-aligned in part {} ({} bytes)", spec.name, t.offset(), bytes, part, part_bytes);
  }
  return ok_status();
}

Result<std::vector<std::byte>> deflate_part(const std::vector<std::byte>& data, int level) {
  uLongf length = compressBound(static_cast<uLong>(data.size()));
  std::vector<std::byte> out(length);
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &length, reinterpret_cast<const Bytef*>(data.data()),
                static_cast<uLong>(data.size()), level) != Z_OK) {
    return make_error("pack: deflate failed");
  }
  out.resize(length);
  return out;
}

// A part's stored bytes as its data: inflated to exactly `length` bytes, or taken as they are.
Result<std::vector<std::byte>> read_part(std::span<const std::byte> stored, uint64_t length, bool deflated, size_t part) {
  std::vector<std::byte> out;
  if (!deflated) {
    out.assign(stored.begin(), stored.end());
    return out;
  }
  out.resize(length);
  z_stream z{};
  if (inflateInit(&z) != Z_OK) return make_error("part {}: inflate could not start", part);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(stored.data()));
  z.avail_in = static_cast<uInt>(std::min<size_t>(stored.size(), UINT32_MAX));
  Bytef none = 0;  // zlib refuses a null output buffer, even for an empty part
  z.next_out = length ? reinterpret_cast<Bytef*>(out.data()) : &none;
  z.avail_out = static_cast<uInt>(std::min<uint64_t>(length, UINT32_MAX));
  const int rc = inflate(&z, Z_FINISH);
  const uint64_t produced = z.total_out, consumed = z.total_in;
  inflateEnd(&z);
  if (rc != Z_STREAM_END || produced != length || consumed != stored.size()) {
    return make_error("part {}: its deflate stream does not inflate to exactly {} bytes ending the part (got {} from {} of {} bytes)", part,
                      length, produced, consumed, stored.size());
  }
  return out;
}

// The first Gaussians of each level: level l of `levels` ends at rank ceil(n / 2^(levels - l)), so
// each level doubles what came before it.
std::vector<uint64_t> level_ends(uint64_t n, uint32_t levels) {
  std::vector<uint64_t> ends(levels);
  for (uint32_t l = 0; l < levels; ++l) {
    const uint32_t halvings = levels - 1 - l;
    ends[l] = halvings >= 63 ? (n ? 1 : 0) : (n + (uint64_t{1} << halvings) - 1) >> halvings;
  }
  return ends;
}

// A part's tensors as arrays, once its entries are checked.
struct Part {
  std::vector<std::byte> data;
  const PackedSpec* specs = nullptr;
  size_t count = 0, first = 0;  // the specs, and the part's first entry in the table
  const proto::ModelManifest* manifest = nullptr;
  template <class T>
  std::vector<T> get(const char* name) const {
    for (size_t i = 0; i < count; ++i) {
      if (std::strcmp(specs[i].name, name) != 0) continue;
      const proto::TensorInfo& t = manifest->tensors(static_cast<int>(first + i));
      std::vector<T> v(t.byte_length() / sizeof(T));
      if (!v.empty()) std::memcpy(v.data(), data.data() + t.offset(), v.size() * sizeof(T));
      return v;
    }
    return {};
  }
};

}  // namespace

double pack_importance(float opacity, const float* log_scale) {
  std::array<float, 3> s = {log_scale[0], log_scale[1], log_scale[2]};
  std::sort(s.begin(), s.end());
  return static_cast<double>(opacity) * std::exp(static_cast<double>(s[1]) + s[2]);
}

bool is_packed_model(std::span<const std::byte> bytes) {
  return bytes.size() >= 8 && std::memcmp(bytes.data(), kPackedModelMagic, 8) == 0;
}

Result<std::vector<std::byte>> pack_model(const ModelData& data, const PackOptions& options) {
  if (auto check = serialize_model(data); !check) return make_error("pack: {}", check.message());
  if (options.levels < 1 || options.levels > kMaxPackedLevels) {
    return make_error(ErrorCode::kInvalidArgument, "pack: {} levels (1 to {})", options.levels, kMaxPackedLevels);
  }
  const uint32_t n = data.num_gaussians(), g = data.num_components, levels = options.levels;
  for (size_t k = 1; k < n; ++k) {
    if (data.component[k] < data.component[k - 1]) return make_error("pack: the Gaussians are not sorted by component (Gaussian {})", k);
  }

  // Every Gaussian quantised, in the model's order. Positions in their component's box.
  std::vector<float> box(size_t{g} * 6);
  {
    const std::vector<float> r = component_ranges(data.position, 3, data.component, g);
    for (size_t c = 0; c < g; ++c) {
      for (size_t a = 0; a < 3; ++a) {
        box[6 * c + a] = r[(c * 3 + a) * 2];
        box[6 * c + 3 + a] = r[(c * 3 + a) * 2 + 1];
      }
    }
  }
  std::vector<uint32_t> position_q(n), rotation_q(n);
  std::vector<float> norms(n);
  for (size_t k = 0; k < n; ++k) {
    const float* b = &box[6 * size_t{data.component[k]}];
    for (size_t a = 0; a < 3; ++a) {
      position_q[k] |= affine_q(data.position[3 * k + a], b[a], b[3 + a], kPositionLevels[a]) << kPositionShift[a];
    }
    // Rotations: smallest-three of the unit quaternion, and its norm (the decoder adds blendshape
    // correctives to the stored quaternion before normalising, so its length matters).
    const float* r = &data.rotation[4 * k];
    rotation_q[k] = pack_rotation(r);
    norms[k] = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  }
  // 8 bits on per-component ranges.
  auto ranged = [&](const std::vector<float>& values, size_t channels, std::vector<float>& range) {
    range = component_ranges(values, channels, data.component, g);
    std::vector<uint8_t> q(values.size());
    for (size_t k = 0; k < n; ++k) {
      for (size_t c = 0; c < channels; ++c) {
        const float* lohi = &range[(data.component[k] * channels + c) * 2];
        q[k * channels + c] = static_cast<uint8_t>(affine_q(values[k * channels + c], lohi[0], lohi[1], 255));
      }
    }
    return q;
  };
  std::vector<float> norm_range, scale_range, color_range, opacity_range;
  const std::vector<uint8_t> norm_q = ranged(norms, 1, norm_range), scale_q = ranged(data.log_scale, 3, scale_range),
                             color_q = ranged(data.color, 3, color_range), opacity_q = ranged(data.opacity, 1, opacity_range);
  // Weights that sum to 1: all but the first (skin) or the last (nodes) at 8 bits, rounded down
  // until the implied one is not negative.
  std::vector<uint8_t> sw(size_t{n} * 3), nw(size_t{n} * 2);
  {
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
  }

  // The importance order: the Gaussians that matter most on screen (opacity × the area of their
  // two largest axes) first; level l holds the ranks up to ceil(n / 2^(levels - l)).
  std::vector<uint32_t> by_rank(n);
  std::iota(by_rank.begin(), by_rank.end(), 0u);
  if (options.importance_order) {
    std::vector<double> score(n);
    for (size_t k = 0; k < n; ++k) score[k] = pack_importance(data.opacity[k], &data.log_scale[3 * k]);
    std::stable_sort(by_rank.begin(), by_rank.end(), [&](uint32_t a, uint32_t b) { return score[a] > score[b]; });
  }
  std::vector<uint32_t> rank(n);
  std::vector<uint8_t> level_of(n);
  {
    const std::vector<uint64_t> ends = level_ends(n, levels);
    uint32_t l = 0;
    for (uint32_t r = 0; r < n; ++r) {
      while (r >= ends[l]) ++l;
      rank[by_rank[r]] = r;
      level_of[by_rank[r]] = static_cast<uint8_t>(l);
    }
  }
  // Each level's Gaussians by component, then rank; the expansion's order (its slots) is by
  // component, then level, then that order.
  std::vector<std::vector<uint32_t>> members(levels);
  for (uint32_t k = 0; k < n; ++k) members[level_of[k]].push_back(k);
  std::vector<uint32_t> level_count(size_t{levels} * g, 0), slot(n);
  {
    std::vector<uint64_t> next(g + 1, 0);
    for (uint32_t k = 0; k < n; ++k) ++next[data.component[k] + 1];
    std::partial_sum(next.begin(), next.end(), next.begin());
    for (uint32_t l = 0; l < levels; ++l) {
      std::sort(members[l].begin(), members[l].end(), [&](uint32_t a, uint32_t b) {
        return data.component[a] != data.component[b] ? data.component[a] < data.component[b] : rank[a] < rank[b];
      });
      for (uint32_t k : members[l]) {
        ++level_count[size_t{l} * g + data.component[k]];
        slot[k] = static_cast<uint32_t>(next[data.component[k]]++);
      }
    }
  }
  // The kept lists in slot order (the head holds them whole), each entry's row with its Gaussian.
  struct Kept {
    std::vector<uint32_t> index;                   // ascending slots
    std::vector<std::vector<uint32_t>> source_rows;  // per level: the model's rows, in slot order
  };
  auto kept = [&](const std::vector<uint32_t>& index) {
    std::vector<std::pair<uint32_t, uint32_t>> entries;  // slot, row
    for (uint32_t r = 0; r < index.size(); ++r) entries.emplace_back(slot[index[r]], r);
    std::sort(entries.begin(), entries.end());
    Kept out;
    out.source_rows.resize(levels);
    for (const auto& [s, r] : entries) {
      out.index.push_back(s);
      out.source_rows[level_of[index[r]]].push_back(r);
    }
    return out;
  };
  const Kept kept_rotation = kept(data.bs_rotation_index), kept_scale = kept(data.bs_scale_index), kept_color = kept(data.bs_color_index);

  proto::ModelManifest manifest = manifest_without_tensors(data);
  const Counts model_counts = counts_of(manifest.counts(), levels);
  std::vector<std::vector<std::byte>> parts(1 + levels);
  {
    std::vector<std::byte>& head = parts[0];
    auto put = [&](size_t i, std::vector<std::byte> bytes) { return add_tensor(manifest, head, kHead[i], model_counts, data.num_nodes, bytes); };
    auto rows = [&](const std::vector<float>& values, size_t width, std::vector<float>& scales) {
      std::vector<uint8_t> q;
      quantise_rows(values, width, q, scales);
      return q;
    };
    std::vector<float> w0_scale, w1_scale, node_scale;
    const std::vector<uint8_t> w0 = rows(data.mlp_w0, 73, w0_scale), w1 = rows(data.mlp_w1, data.hidden_size, w1_scale),
                               bs_node = rows(data.bs_node, size_t{data.feature_size} * 3, node_scale);
    const std::vector<std::byte> head_tensors[kNumHead] = {
        bytes_of(level_count), bytes_of(box), bytes_of(norm_range), bytes_of(scale_range), bytes_of(color_range),
        bytes_of(opacity_range), bytes_of(data.uses_expression), bytes_of(w0), bytes_of(w0_scale), bytes_of(data.mlp_b0),
        bytes_of(w1), bytes_of(w1_scale), bytes_of(data.mlp_b1), bytes_of(kept_rotation.index), bytes_of(kept_scale.index),
        bytes_of(kept_color.index), bytes_of(data.node_component), bytes_of(bs_node), bytes_of(node_scale), bytes_of(data.joint_rest)};
    for (size_t i = 0; i < kNumHead; ++i) {
      if (auto s = put(i, head_tensors[i]); !s) return s.error();
    }
  }
  for (uint32_t l = 0; l < levels; ++l) {
    const std::vector<uint32_t>& m = members[l];
    auto gather = [&](const auto& values, size_t width) {
      std::vector<typename std::decay_t<decltype(values)>::value_type> out;
      out.reserve(m.size() * width);
      for (uint32_t k : m) out.insert(out.end(), values.begin() + static_cast<std::ptrdiff_t>(k * width), values.begin() + static_cast<std::ptrdiff_t>((k + 1) * width));
      return out;
    };
    auto gather_rows = [&](const Kept& kept_list, const std::vector<float>& values, size_t width, std::vector<float>& scales) {
      std::vector<float> picked;
      for (uint32_t r : kept_list.source_rows[l]) {
        picked.insert(picked.end(), values.begin() + static_cast<std::ptrdiff_t>(r * width), values.begin() + static_cast<std::ptrdiff_t>((r + 1) * width));
      }
      std::vector<uint8_t> q;
      quantise_rows(picked, width, q, scales);
      return q;
    };
    const size_t bw = data.feature_size;
    std::vector<float> rs, ss, cs;
    const std::vector<uint8_t> br = gather_rows(kept_rotation, data.bs_rotation, bw * 4, rs), bsc = gather_rows(kept_scale, data.bs_scale, bw * 3, ss),
                               bc = gather_rows(kept_color, data.bs_color, bw * 3, cs);
    const std::vector<uint32_t> node_index = gather(data.node_index, 3);
    const std::vector<std::byte> level_tensors[kNumLevel] = {
        bytes_of(gather(position_q, 1)), bytes_of(gather(rotation_q, 1)), bytes_of(gather(norm_q, 1)), bytes_of(gather(scale_q, 3)),
        bytes_of(gather(color_q, 3)), bytes_of(gather(opacity_q, 1)), bytes_of(gather(data.skin_joint, 4)), bytes_of(gather(sw, 3)),
        data.num_nodes > 65536 ? bytes_of(node_index) : bytes_of(std::vector<uint16_t>(node_index.begin(), node_index.end())),
        bytes_of(gather(nw, 2)), bytes_of(br), bytes_of(rs), bytes_of(bsc), bytes_of(ss), bytes_of(bc), bytes_of(cs)};
    Counts level_counts = model_counts;
    level_counts.n = m.size();
    level_counts.kr = kept_rotation.source_rows[l].size();
    level_counts.ks = kept_scale.source_rows[l].size();
    level_counts.kc = kept_color.source_rows[l].size();
    for (size_t i = 0; i < kNumLevel; ++i) {
      if (auto s = add_tensor(manifest, parts[1 + l], kLevel[i], level_counts, data.num_nodes, level_tensors[i]); !s) return s.error();
    }
  }

  // Deterministic: the same model packs to the same bytes, so its content id, and every viewer's
  // cache of it, survives a re-pack (make run packs anew).
  const std::string manifest_bytes = serialize_manifest(manifest);
  if (manifest_bytes.size() > kMaxManifestBytes) return make_error("pack: manifest of {} bytes", manifest_bytes.size());
  const size_t num_parts = parts.size();
  std::vector<std::vector<std::byte>> stored(num_parts);
  uint64_t data_bytes = 0, stored_bytes = 0;
  for (size_t p = 0; p < num_parts; ++p) {
    if (options.deflate) {
      auto z = deflate_part(parts[p], options.deflate_level);
      if (!z) return z.error();
      stored[p] = std::move(*z);
    } else {
      stored[p] = parts[p];
    }
    data_bytes += parts[p].size();
    stored_bytes += stored[p].size();
  }
  const size_t prelude = kPackedHeaderBytes + 16 * num_parts;
  std::vector<std::byte> file(prelude + manifest_bytes.size() + stored_bytes);
  std::memcpy(file.data(), kPackedModelMagic, 8);
  put_u32(file, 8, kPackedModelVersion);
  put_u32(file, 12, static_cast<uint32_t>(manifest_bytes.size()));
  put_u64(file, 16, data_bytes);
  put_u32(file, 24, options.deflate ? 1u : 0u);
  put_u32(file, 28, static_cast<uint32_t>(num_parts));
  size_t at = prelude + manifest_bytes.size();
  for (size_t p = 0; p < num_parts; ++p) {
    put_u64(file, kPackedHeaderBytes + 16 * p, stored[p].size());
    put_u64(file, kPackedHeaderBytes + 16 * p + 8, parts[p].size());
    if (!stored[p].empty()) std::memcpy(file.data() + at, stored[p].data(), stored[p].size());
    at += stored[p].size();
  }
  std::memcpy(file.data() + prelude, manifest_bytes.data(), manifest_bytes.size());
  return file;
}

Result<PackedLayout> packed_layout(std::span<const std::byte> bytes, const ModelReadOptions& options) {
  if (bytes.size() < kPackedHeaderBytes) return make_error("header: truncated ({} bytes, a packed model needs at least 32)", bytes.size());
  if (!is_packed_model(bytes)) return make_error("magic: not a packed Splatcast model (expected 'SPLATCAP')");
  const uint32_t version = get_u32(bytes.data() + 8);
  if (version == 1) return make_error("version: packed version 1 is retired; pack the model again with `splatcast pack` (this reader knows 2)");
  if (version != kPackedModelVersion) return make_error("version: packed version {} is not supported (this reader knows 2)", version);
  PackedLayout out;
  out.manifest_length = get_u32(bytes.data() + 12);
  out.data_bytes = get_u64(bytes.data() + 16);
  const uint32_t flags = get_u32(bytes.data() + 24), parts = get_u32(bytes.data() + 28);
  if (out.manifest_length > kMaxManifestBytes) return make_error(ErrorCode::kLimit, "manifest_length: {} bytes exceeds the limit", out.manifest_length);
  if (flags > 1) return make_error("flags: {} (only bit 0, deflate, is defined)", flags);
  out.deflated = (flags & 1) != 0;
  if (parts < 2 || parts > 1 + kMaxPackedLevels) return make_error("parts: {} (a head and 1 to {} levels)", parts, kMaxPackedLevels);
  const uint64_t prelude = kPackedHeaderBytes + 16 * uint64_t{parts};
  if (bytes.size() < prelude) return make_error("header: truncated ({} bytes; the part table ends at {})", bytes.size(), prelude);
  if (out.data_bytes > options.max_file_bytes) {
    return make_error(ErrorCode::kLimit, "data_length: {} bytes exceeds the limit of {} bytes", out.data_bytes, options.max_file_bytes);
  }
  out.manifest_offset = prelude;
  uint64_t at = prelude + out.manifest_length, data_sum = 0;
  for (uint32_t p = 0; p < parts; ++p) {
    PackedPart part;
    part.stored_bytes = get_u64(bytes.data() + kPackedHeaderBytes + 16 * p);
    part.data_bytes = get_u64(bytes.data() + kPackedHeaderBytes + 16 * p + 8);
    if (part.stored_bytes > options.max_file_bytes || part.data_bytes > out.data_bytes - data_sum) {
      return make_error("parts[{}]: {} bytes stored, {} of data, past the file's {} bytes of data", p, part.stored_bytes, part.data_bytes, out.data_bytes);
    }
    // Deflate expands at most 1032:1: a larger claim is refused before anything is allocated.
    if (out.deflated ? part.data_bytes > 1032 * part.stored_bytes + 64 : part.stored_bytes != part.data_bytes) {
      return make_error("parts[{}]: {} bytes of data cannot come from {} stored bytes", p, part.data_bytes, part.stored_bytes);
    }
    data_sum += part.data_bytes;
    part.begin = at;
    at += part.stored_bytes;
    part.end = at;
    out.parts.push_back(part);
  }
  if (data_sum != out.data_bytes) return make_error("data_length: {} bytes, but the parts hold {}", out.data_bytes, data_sum);
  out.file_bytes = at;
  if (out.file_bytes > options.max_file_bytes) {
    return make_error(ErrorCode::kLimit, "file: {} bytes exceeds the limit of {} bytes", out.file_bytes, options.max_file_bytes);
  }
  return out;
}

Result<ModelData> unpack_model(std::span<const std::byte> file, const ModelReadOptions& options) {
  if (file.size() > options.max_file_bytes) {
    return make_error(ErrorCode::kLimit, "file: {} bytes exceeds the limit of {} bytes", file.size(), options.max_file_bytes);
  }
  auto layout = packed_layout(file, options);
  if (!layout) return layout.error();
  if (file.size() != layout->file_bytes) return make_error("file: {} bytes, but its parts end at byte {}", file.size(), layout->file_bytes);
  auto prefix = unpack_model_prefix(file, options);
  if (!prefix) return prefix.error();
  return std::move(prefix->data);
}

Result<PackedPrefix> unpack_model_prefix(std::span<const std::byte> bytes, const ModelReadOptions& options) {
  auto layout_or = packed_layout(bytes, options);
  if (!layout_or) return layout_or.error();
  const PackedLayout& layout = *layout_or;
  if (bytes.size() > layout.file_bytes) return make_error("file: {} bytes, past the end of its last part (byte {})", bytes.size(), layout.file_bytes);
  if (bytes.size() < layout.parts[0].end) {
    return make_error("prefix: {} bytes; the manifest and the head end at byte {}", bytes.size(), layout.parts[0].end);
  }
  proto::ModelManifest manifest;
  if (!manifest.ParseFromArray(bytes.data() + layout.manifest_offset, static_cast<int>(layout.manifest_length))) {
    return make_error("manifest: {} bytes are not a valid ModelManifest protobuf message", layout.manifest_length);
  }
  const uint32_t levels = static_cast<uint32_t>(layout.parts.size() - 1);
  const proto::ModelCounts& c = manifest.counts();
  const Counts model_counts = counts_of(c, levels);
  const uint64_t n = c.num_gaussians(), g = c.num_components();
  if (g > 65536) return make_error("counts: {} components (component indices are u16)", g);
  if (manifest.tensors_size() != static_cast<int>(kNumHead + levels * kNumLevel)) {
    return make_error("tensors: {} in the table (a packed model of {} levels has {})", manifest.tensors_size(), levels, kNumHead + levels * kNumLevel);
  }
  auto finite = [&](const char* name, const std::vector<float>& v, bool nonnegative) -> Status {
    for (size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i]) || (nonnegative && v[i] < 0)) return make_error("tensor '{}'[{}]: {} is not a {}finite number", name, i, v[i], nonnegative ? "non-negative " : "");
    }
    return ok_status();
  };


  Part head{{}, kHead, kNumHead, 0, &manifest};
  for (size_t i = 0; i < kNumHead; ++i) {
    if (auto s = check_entry(manifest.tensors(static_cast<int>(i)), i, kHead[i], model_counts, c.num_nodes(), layout.parts[0].data_bytes, 0); !s) return s.error();
  }
  {
    auto data = read_part(bytes.subspan(layout.parts[0].begin, layout.parts[0].stored_bytes), layout.parts[0].data_bytes, layout.deflated, 0);
    if (!data) return data.error();
    head.data = std::move(*data);
  }

  // Where each level's Gaussians go: slots by component, then level.
  const auto level_count = head.get<uint32_t>("level_count");
  std::vector<uint64_t> level_n(levels, 0), component_n(g, 0);
  for (size_t l = 0; l < levels; ++l) {
    for (size_t comp = 0; comp < g; ++comp) {
      const uint32_t k = level_count[l * g + comp];
      if (k > n || level_n[l] + k > n || component_n[comp] + k > n) return make_error("tensor 'level_count': levels hold more than the {} Gaussians", n);
      level_n[l] += k;
      component_n[comp] += k;
    }
  }
  uint64_t total = 0;
  for (uint64_t k : component_n) total += k;
  if (total != n) return make_error("tensor 'level_count': levels hold {} of the {} Gaussians", total, n);
  // first_slot[l, comp]: where level l's Gaussians of component comp begin.
  std::vector<uint8_t> slot_level(n);
  std::vector<uint16_t> component(n);
  std::vector<uint64_t> first_slot(size_t{levels} * g);
  {
    std::vector<uint64_t> next(g, 0);
    for (size_t comp = 1; comp < g; ++comp) next[comp] = next[comp - 1] + component_n[comp - 1];
    for (size_t comp = 0; comp < g; ++comp) std::fill_n(component.begin() + static_cast<std::ptrdiff_t>(next[comp]), component_n[comp], static_cast<uint16_t>(comp));
    for (size_t l = 0; l < levels; ++l) {
      for (size_t comp = 0; comp < g; ++comp) {
        first_slot[l * g + comp] = next[comp];
        std::fill_n(slot_level.begin() + static_cast<std::ptrdiff_t>(next[comp]), level_count[l * g + comp], static_cast<uint8_t>(l));
        next[comp] += level_count[l * g + comp];
      }
    }
  }
  // The kept lists, whole in the head: ascending slots; each level holds its slots' rows.
  const char* kept_names[3] = {"bs_rotation_index", "bs_scale_index", "bs_color_index"};
  std::array<std::vector<uint32_t>, 3> kept;
  std::vector<std::array<uint64_t, 3>> level_kept(levels, {0, 0, 0});
  for (size_t a = 0; a < 3; ++a) {
    kept[a] = head.get<uint32_t>(kept_names[a]);
    for (size_t i = 0; i < kept[a].size(); ++i) {
      if (kept[a][i] >= n) return make_error("tensor '{}': element {} is {}, not a Gaussian index (< {})", kept_names[a], i, kept[a][i], n);
      if (i > 0 && kept[a][i] <= kept[a][i - 1]) return make_error("tensor '{}': not strictly ascending at element {}", kept_names[a], i);
      ++level_kept[slot_level[kept[a][i]]][a];
    }
  }
  for (size_t l = 0; l < levels; ++l) {
    Counts lc = model_counts;
    lc.n = level_n[l];
    lc.kr = level_kept[l][0];
    lc.ks = level_kept[l][1];
    lc.kc = level_kept[l][2];
    for (size_t i = 0; i < kNumLevel; ++i) {
      const size_t index = kNumHead + l * kNumLevel + i;
      if (auto s = check_entry(manifest.tensors(static_cast<int>(index)), index, kLevel[i], lc, c.num_nodes(), layout.parts[1 + l].data_bytes, 1 + l); !s) {
        return s.error();
      }
    }
  }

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

  const auto box = head.get<float>("position_box");
  if (auto s = finite("position_box", box, false); !s) return s.error();
  std::array<std::vector<float>, 4> ranges;  // rotation norm, log scale, colour, opacity
  const char* range_names[4] = {"rotation_norm_range", "log_scale_range", "color_range", "opacity_range"};
  for (size_t r = 0; r < 4; ++r) {
    ranges[r] = head.get<float>(range_names[r]);
    if (auto s = finite(range_names[r], ranges[r], false); !s) return s.error();
  }
  auto rows = [&](const Part& part, const char* q_name, const char* scale_name, size_t width, std::vector<float>& out) -> Status {
    const auto scales = part.get<float>(scale_name);
    if (auto s = finite(scale_name, scales, true); !s) return s;
    if (width == 0) return make_error("tensor '{}': rows of no values", q_name);
    dequantise_rows(part.get<uint8_t>(q_name), scales, width, out);
    return ok_status();
  };
  const size_t bw = c.feature_size();
  d.uses_expression = head.get<uint8_t>("uses_expression");
  if (auto s = rows(head, "mlp_w0_q", "mlp_w0_scale", 73, d.mlp_w0); !s) return s.error();
  d.mlp_b0 = head.get<float>("mlp_b0");
  if (auto s = rows(head, "mlp_w1_q", "mlp_w1_scale", c.hidden_size(), d.mlp_w1); !s) return s.error();
  d.mlp_b1 = head.get<float>("mlp_b1");
  d.bs_rotation_index = kept[0];
  d.bs_scale_index = kept[1];
  d.bs_color_index = kept[2];
  d.node_component = head.get<uint16_t>("node_component");
  if (auto s = rows(head, "bs_node_q", "bs_node_scale", bw * 3, d.bs_node); !s) return s.error();
  d.joint_rest = head.get<float>("joint_rest");

  // Every slot starts as a placeholder: a Gaussian of opacity 0 at its component's box corner,
  // which no pixel ever sees (α = 0 is skipped), until its level arrives.
  d.component = component;
  d.position.resize(n * 3);
  d.rotation.assign(n * 4, 0.0f);
  d.log_scale.resize(n * 3);
  d.color.resize(n * 3);
  d.opacity.assign(n, 0.0f);
  d.skin_joint.assign(n * 4, 0);
  d.skin_weight.assign(n * 4, 0.0f);
  d.node_index.assign(n * 3, 0);
  d.node_weight.assign(n * 3, 0.0f);
  for (size_t s = 0; s < n; ++s) {
    const size_t comp = component[s];
    for (size_t a = 0; a < 3; ++a) {
      d.position[3 * s + a] = box[6 * comp + a];
      d.log_scale[3 * s + a] = ranges[1][(comp * 3 + a) * 2];
      d.color[3 * s + a] = ranges[2][(comp * 3 + a) * 2];
    }
    d.rotation[4 * s] = 1.0f;
    d.skin_weight[4 * s] = 1.0f;
    d.node_weight[3 * s] = 1.0f;
  }
  d.bs_rotation.assign(kept[0].size() * bw * 4, 0.0f);
  d.bs_scale.assign(kept[1].size() * bw * 3, 0.0f);
  d.bs_color.assign(kept[2].size() * bw * 3, 0.0f);

  PackedPrefix out;
  out.levels = levels;
  for (size_t l = 0; l < levels; ++l) {
    const PackedPart& span = layout.parts[1 + l];
    if (span.end > bytes.size()) break;  // this level, and every later one, has not arrived
    Part part{{}, kLevel, kNumLevel, kNumHead + l * kNumLevel, &manifest};
    auto data = read_part(bytes.subspan(span.begin, span.stored_bytes), span.data_bytes, layout.deflated, 1 + l);
    if (!data) return data.error();
    part.data = std::move(*data);
    // The level's Gaussians, in its order (by component), and the slot of each.
    std::vector<uint64_t> slots;
    slots.reserve(level_n[l]);
    for (size_t comp = 0; comp < g; ++comp) {
      for (uint32_t j = 0; j < level_count[l * g + comp]; ++j) slots.push_back(first_slot[l * g + comp] + j);
    }
    const auto pq = part.get<uint32_t>("position_q"), rq = part.get<uint32_t>("rotation_q");
    const auto nq = part.get<uint8_t>("rotation_norm_q"), sq = part.get<uint8_t>("log_scale_q"), cq = part.get<uint8_t>("color_q"),
               oq = part.get<uint8_t>("opacity_q"), joints = part.get<uint8_t>("skin_joint"), swq = part.get<uint8_t>("skin_weight_q"),
               nwq = part.get<uint8_t>("node_weight_q");
    std::vector<uint32_t> node_index;
    if (c.num_nodes() > 65536) {
      node_index = part.get<uint32_t>("node_index");
    } else {
      const auto idx = part.get<uint16_t>("node_index");
      node_index.assign(idx.begin(), idx.end());
    }
    for (size_t j = 0; j < slots.size(); ++j) {
      const size_t s = slots[j], comp = component[s];
      const float* b = &box[6 * comp];
      for (size_t a = 0; a < 3; ++a) {
        d.position[3 * s + a] = affine_value((pq[j] >> kPositionShift[a]) & kPositionLevels[a], b[a], b[3 + a], kPositionLevels[a]);
      }
      const float norm = affine_value(nq[j], ranges[0][2 * comp], ranges[0][2 * comp + 1], 255);
      unpack_rotation(rq[j], norm, &d.rotation[4 * s]);
      for (size_t a = 0; a < 3; ++a) {
        d.log_scale[3 * s + a] = affine_value(sq[3 * j + a], ranges[1][(comp * 3 + a) * 2], ranges[1][(comp * 3 + a) * 2 + 1], 255);
        d.color[3 * s + a] = affine_value(cq[3 * j + a], ranges[2][(comp * 3 + a) * 2], ranges[2][(comp * 3 + a) * 2 + 1], 255);
      }
      d.opacity[s] = affine_value(oq[j], ranges[3][2 * comp], ranges[3][2 * comp + 1], 255);
      float rest = 0;
      for (size_t m = 0; m < 4; ++m) d.skin_joint[4 * s + m] = joints[4 * j + m];
      for (size_t m = 0; m < 3; ++m) rest += d.skin_weight[4 * s + 1 + m] = affine_value(swq[3 * j + m], 0, 1, 255);
      d.skin_weight[4 * s] = std::max(0.0f, 1.0f - rest);
      const float wa = affine_value(nwq[2 * j], 0, 1, 255), wb = affine_value(nwq[2 * j + 1], 0, 1, 255);
      d.node_weight[3 * s] = wa;
      d.node_weight[3 * s + 1] = wb;
      d.node_weight[3 * s + 2] = std::max(0.0f, 1.0f - (wa + wb));
      for (size_t m = 0; m < 3; ++m) d.node_index[3 * s + m] = node_index[3 * j + m];
    }
    // Its blendshape rows, into the kept lists' rows of its slots.
    const char* q_names[3] = {"bs_rotation_q", "bs_scale_q", "bs_color_q"};
    const char* scale_names[3] = {"bs_rotation_scale", "bs_scale_scale", "bs_color_scale"};
    std::vector<float>* targets[3] = {&d.bs_rotation, &d.bs_scale, &d.bs_color};
    for (size_t a = 0; a < 3; ++a) {
      const size_t width = bw * (a == 0 ? 4 : 3);
      std::vector<float> values;
      if (auto s = rows(part, q_names[a], scale_names[a], width, values); !s) return s.error();
      size_t row = 0;
      for (size_t i = 0; i < kept[a].size(); ++i) {
        if (slot_level[kept[a][i]] != l) continue;
        std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(row * width), width, targets[a]->begin() + static_cast<std::ptrdiff_t>(i * width));
        ++row;
      }
    }
    ++out.levels_present;
    out.gaussians_present += level_n[l];
  }
  out.complete = out.levels_present == levels;
  out.data = std::move(d);
  return out;
}

}  // namespace splatcast::core
