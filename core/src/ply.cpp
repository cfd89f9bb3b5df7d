// INRIA 3DGS PLY import/export. The header is parsed line by line with limits; the vertex record
// layout is computed from the declared property types, and every read is bounds-checked.
#include "splatcast/core/ply.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <optional>
#include <string_view>

#include "splatcast/core/file_io.h"
#include "splatcast/core/skeleton.h"

namespace splatcast::core {
namespace {

constexpr size_t kMaxHeaderBytes = 64 * 1024;
constexpr size_t kMaxProperties = 512;
constexpr int kMaxShDegree = 3;

enum class PType : uint8_t { kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };

std::optional<PType> parse_type(std::string_view t) {
  if (t == "char" || t == "int8") return PType::kI8;
  if (t == "uchar" || t == "uint8") return PType::kU8;
  if (t == "short" || t == "int16") return PType::kI16;
  if (t == "ushort" || t == "uint16") return PType::kU16;
  if (t == "int" || t == "int32") return PType::kI32;
  if (t == "uint" || t == "uint32") return PType::kU32;
  if (t == "float" || t == "float32") return PType::kF32;
  if (t == "double" || t == "float64") return PType::kF64;
  return std::nullopt;
}

size_t type_size(PType t) {
  switch (t) {
    case PType::kI8: case PType::kU8: return 1;
    case PType::kI16: case PType::kU16: return 2;
    case PType::kI32: case PType::kU32: case PType::kF32: return 4;
    case PType::kF64: return 8;
  }
  return 0;
}

double read_value(const std::byte* p, PType t) {
  switch (t) {
    case PType::kI8: { int8_t v; std::memcpy(&v, p, 1); return v; }
    case PType::kU8: { uint8_t v; std::memcpy(&v, p, 1); return v; }
    case PType::kI16: { int16_t v; std::memcpy(&v, p, 2); return v; }
    case PType::kU16: { uint16_t v; std::memcpy(&v, p, 2); return v; }
    case PType::kI32: { int32_t v; std::memcpy(&v, p, 4); return v; }
    case PType::kU32: { uint32_t v; std::memcpy(&v, p, 4); return v; }
    case PType::kF32: { float v; std::memcpy(&v, p, 4); return v; }
    case PType::kF64: { double v; std::memcpy(&v, p, 8); return v; }
  }
  return 0;
}

struct Property {
  std::string name;
  PType type;
  size_t offset;  // within the record
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> properties;
  size_t stride = 0;
  size_t line = 0;
};

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

bool parse_u64(std::string_view s, uint64_t& out) {
  if (s.empty() || s.size() > 19) return false;
  uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<uint64_t>(c - '0');
  }
  out = v;
  return true;
}

struct Header {
  std::vector<Element> elements;
  size_t data_offset = 0;
};

Result<Header> parse_header(std::span<const std::byte> bytes) {
  const size_t limit = std::min(bytes.size(), kMaxHeaderBytes);
  std::string_view text(reinterpret_cast<const char*>(bytes.data()), limit);
  if (text.substr(0, 4) != "ply\n" && text.substr(0, 5) != "ply\r\n") {
    return make_error("ply: not a PLY file (the first line must be 'ply')");
  }
  Header h;
  size_t pos = 0, line_no = 0;
  bool have_format = false, ended = false;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) break;
    std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (line_no == 1) continue;
    const auto w = split_words(line);
    if (w.empty()) continue;
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      ended = true;
      break;
    }
    if (w[0] == "format") {
      if (w.size() != 3) return make_error("ply header line {}: malformed format line", line_no);
      if (w[1] == "ascii") return make_error("ply: ASCII PLY is not supported; convert it to binary_little_endian");
      if (w[1] == "binary_big_endian") return make_error("ply: big-endian PLY is not supported (binary_little_endian only)");
      if (w[1] != "binary_little_endian") return make_error("ply header line {}: unknown format '{}'", line_no, w[1]);
      if (w[2] != "1.0") return make_error("ply header line {}: unsupported format version '{}'", line_no, w[2]);
      have_format = true;
    } else if (w[0] == "element") {
      Element e;
      if (w.size() != 3 || !parse_u64(w[2], e.count)) return make_error("ply header line {}: malformed element line", line_no);
      e.name = std::string(w[1]);
      e.line = line_no;
      h.elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (h.elements.empty()) return make_error("ply header line {}: property before any element", line_no);
      Element& e = h.elements.back();
      if (w.size() >= 2 && w[1] == "list") {
        return make_error("ply header line {}: list property '{}' in element '{}' is not supported", line_no,
                          w.size() > 4 ? w[4] : std::string_view("?"), e.name);
      }
      if (w.size() != 3) return make_error("ply header line {}: malformed property line", line_no);
      const auto type = parse_type(w[1]);
      if (!type) return make_error("ply header line {}: unknown property type '{}'", line_no, w[1]);
      if (e.properties.size() >= kMaxProperties) return make_error("ply element '{}': more than {} properties", e.name, kMaxProperties);
      for (const auto& p : e.properties) {
        if (p.name == w[2]) return make_error("ply header line {}: duplicate property '{}'", line_no, w[2]);
      }
      e.properties.push_back({std::string(w[2]), *type, e.stride});
      e.stride += type_size(*type);
    } else {
      return make_error("ply header line {}: unknown keyword '{}'", line_no, w[0]);
    }
  }
  if (!ended) {
    return make_error("ply: no end_header within the first {} bytes (truncated or not a PLY header)",
                      std::min(bytes.size(), kMaxHeaderBytes));
  }
  if (!have_format) return make_error("ply: the header has no format line");
  h.data_offset = pos;
  return h;
}

bool is_playcanvas(const Header& h) {
  for (const auto& e : h.elements) {
    if (e.name == "chunk") return true;
    for (const auto& p : e.properties) {
      if (p.name.rfind("packed_", 0) == 0) return true;
    }
  }
  return false;
}

// q = normalize(r) (w, x, y, z), identity when |r| < 1e-12 (DESIGN §5).
void normalized_quaternion(const float* r, float* q) {
  const float norm = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  for (int c = 0; c < 4; ++c) q[c] = norm < 1e-12f ? (c == 0 ? 1.0f : 0.0f) : r[c] / norm;
}

// DESIGN §5's activation of a scene's colour (band 0, or RGB as stored) and opacity.
float activated_color(const PlyScene& s, size_t k, int c) {
  const float dc = s.f_dc[3 * k + static_cast<size_t>(c)];
  return s.dc_is_rgb ? std::max(dc, 0.0f) : std::max(0.5f + kShC0 * dc, 0.0f);
}
float activated_opacity(const PlyScene& s, size_t k) { return 1.0f / (1.0f + std::exp(-s.opacity[k])); }

}  // namespace

Result<PlyScene> parse_inria_ply(std::span<const std::byte> bytes, const PlyReadOptions& options) {
  if (bytes.size() > options.max_file_bytes) {
    return make_error("ply: file is {} bytes, above the {}-byte limit", bytes.size(), options.max_file_bytes);
  }
  auto header = parse_header(bytes);
  if (!header) return header.error();
  const Header& h = *header;
  if (is_playcanvas(h)) {
    return make_error(
        "ply: this is a PlayCanvas/SuperSplat compressed PLY (element 'chunk', packed_* properties), not the "
        "INRIA layout; decompress it first (e.g. SuperSplat: export as uncompressed .ply)");
  }
  // Elements before the vertex element shift its data; elements after it are ignored.
  size_t offset = h.data_offset;
  const Element* vertex = nullptr;
  for (const auto& e : h.elements) {
    if (e.name == "vertex") {
      vertex = &e;
      break;
    }
    if (e.stride != 0 && e.count > (bytes.size() - std::min(offset, bytes.size())) / e.stride) {
      return make_error("ply: element '{}' ({} records) runs past the end of the file", e.name, e.count);
    }
    offset += static_cast<size_t>(e.count) * e.stride;
  }
  if (!vertex) return make_error("ply: no 'vertex' element");
  if (vertex->count == 0) return make_error("ply: element vertex has 0 records");
  if (vertex->count > options.max_vertices) {
    return make_error("ply: element vertex has {} records, above the limit of {}", vertex->count, options.max_vertices);
  }
  auto find = [&](std::string_view name) -> const Property* {
    for (const auto& p : vertex->properties) {
      if (p.name == name) return &p;
    }
    return nullptr;
  };
  static constexpr std::array<const char*, 14> kRequired = {"x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity",
                                                            "scale_0", "scale_1", "scale_2", "rot_0", "rot_1",
                                                            "rot_2", "rot_3"};
  std::array<const Property*, 14> req{};
  for (size_t i = 0; i < kRequired.size(); ++i) {
    req[i] = find(kRequired[i]);
    if (!req[i]) return make_error("ply: vertex property '{}' is missing (not an INRIA 3DGS PLY)", kRequired[i]);
    if (req[i]->type != PType::kF32 && req[i]->type != PType::kF64) {
      return make_error("ply: vertex property '{}' must be float or double", kRequired[i]);
    }
  }
  std::vector<const Property*> rest;
  while (const Property* p = find("f_rest_" + std::to_string(rest.size()))) rest.push_back(p);
  int degree = 0;
  if (!rest.empty()) {
    const size_t per_channel = rest.size() / 3;
    while (degree < kMaxShDegree && static_cast<size_t>((degree + 1) * (degree + 1) - 1) < per_channel) ++degree;
    if (rest.size() % 3 != 0 || static_cast<size_t>((degree + 1) * (degree + 1) - 1) != per_channel) {
      return make_error("ply: {} f_rest_* properties do not make a whole SH degree (expected 9, 24 or 45)",
                        rest.size());
    }
  }
  const size_t n = static_cast<size_t>(vertex->count);
  const size_t available = bytes.size() - std::min(offset, bytes.size());
  if (vertex->stride == 0 || n > available / vertex->stride) {
    const size_t whole = vertex->stride ? available / vertex->stride : 0;
    return make_error("ply: truncated: the header declares {} vertices of {} bytes but the data holds {} ({} bytes)", n,
                      vertex->stride, whole, available);
  }
  PlyScene s;
  s.sh_degree = degree;
  s.dc_is_rgb = options.dc_is_rgb;
  s.position.resize(3 * n);
  s.f_dc.resize(3 * n);
  s.opacity.resize(n);
  s.scale.resize(3 * n);
  s.rotation.resize(4 * n);
  s.f_rest.resize(rest.size() * n);
  const std::byte* base = bytes.data() + offset;
  for (size_t k = 0; k < n; ++k) {
    const std::byte* rec = base + k * vertex->stride;
    float v[14];
    for (size_t i = 0; i < 14; ++i) {
      const double d = read_value(rec + req[i]->offset, req[i]->type);
      if (!std::isfinite(d) || std::fabs(d) > 3.0e38) {
        return make_error("ply: vertex {} property '{}' is not a finite float ({})", k, kRequired[i], d);
      }
      v[i] = static_cast<float>(d);
    }
    std::copy_n(v, 3, &s.position[3 * k]);
    std::copy_n(v + 3, 3, &s.f_dc[3 * k]);
    s.opacity[k] = v[6];
    std::copy_n(v + 7, 3, &s.scale[3 * k]);
    std::copy_n(v + 10, 4, &s.rotation[4 * k]);
    for (size_t r = 0; r < rest.size(); ++r) {
      const double d = read_value(rec + rest[r]->offset, rest[r]->type);
      if (!std::isfinite(d)) return make_error("ply: vertex {} property 'f_rest_{}' is not finite", k, r);
      s.f_rest[k * rest.size() + r] = static_cast<float>(d);
    }
  }
  return s;
}

Result<PlyScene> read_inria_ply(const std::filesystem::path& path, const PlyReadOptions& options) {
  auto bytes = read_file_bytes(path, options.max_file_bytes, "ply");
  if (!bytes) return bytes.error();
  auto scene = parse_inria_ply(*bytes, options);
  if (!scene) return make_error("{}: {}", path.string(), scene.message());
  return scene;
}

std::vector<std::byte> serialize_inria_ply(const PlyScene& s) {
  const size_t n = s.size();
  const size_t rest = n ? s.f_rest.size() / n : 0;
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by splatcast\n";
  header += fmt::format("element vertex {}\n", n);
  for (const char* p : {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"}) header += fmt::format("property float {}\n", p);
  for (size_t r = 0; r < rest; ++r) header += fmt::format("property float f_rest_{}\n", r);
  for (const char* p : {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"}) {
    header += fmt::format("property float {}\n", p);
  }
  header += "end_header\n";
  const size_t floats = 17 + rest;
  std::vector<std::byte> out(header.size() + n * floats * 4);
  std::memcpy(out.data(), header.data(), header.size());
  std::vector<float> rec(floats);
  for (size_t k = 0; k < n; ++k) {
    size_t i = 0;
    for (int c = 0; c < 3; ++c) rec[i++] = s.position[3 * k + c];
    for (int c = 0; c < 3; ++c) rec[i++] = 0.0f;
    for (int c = 0; c < 3; ++c) rec[i++] = s.f_dc[3 * k + c];
    for (size_t r = 0; r < rest; ++r) rec[i++] = s.f_rest[k * rest + r];
    rec[i++] = s.opacity[k];
    for (int c = 0; c < 3; ++c) rec[i++] = s.scale[3 * k + c];
    for (int c = 0; c < 4; ++c) rec[i++] = s.rotation[4 * k + c];
    std::memcpy(out.data() + header.size() + k * floats * 4, rec.data(), floats * 4);
  }
  return out;
}

Status write_inria_ply(const PlyScene& scene, const std::filesystem::path& path) {
  return write_file_atomic(path, serialize_inria_ply(scene), "ply");
}

GaussianCloud scene_to_cloud(const PlyScene& s) {
  GaussianCloud cloud;
  const size_t n = s.size();
  cloud.resize(n);
  for (size_t k = 0; k < n; ++k) {
    std::copy_n(&s.position[3 * k], 3, &cloud.mean[3 * k]);
    float q[4];
    normalized_quaternion(&s.rotation[4 * k], q);
    const float sc[3] = {std::exp(s.scale[3 * k]), std::exp(s.scale[3 * k + 1]), std::exp(s.scale[3 * k + 2])};
    covariance_from_rotation_scale(q, sc, nullptr, &cloud.cov[6 * k]);
    for (int c = 0; c < 3; ++c) cloud.color[3 * k + static_cast<size_t>(c)] = activated_color(s, k, c);
    cloud.opacity[k] = activated_opacity(s, k);
  }
  return cloud;
}

PlyScene scene_from_model(const ModelData& m) {
  PlyScene s;
  const size_t n = m.num_gaussians();
  s.position = m.position;
  s.scale = m.log_scale;
  s.rotation = m.rotation;
  s.f_dc.resize(3 * n);
  s.opacity.resize(n);
  for (size_t k = 0; k < n; ++k) {
    for (int c = 0; c < 3; ++c) s.f_dc[3 * k + c] = (m.color[3 * k + c] - 0.5f) / kShC0;
    const float o = std::clamp(m.opacity[k], 1e-6f, 1.0f - 1e-6f);
    s.opacity[k] = std::log(o / (1.0f - o));
  }
  return s;
}

Result<ModelData> model_from_scene(const PlyScene& s, const std::string& name) {
  const size_t n = s.size();
  if (n == 0) return make_error("ply: the scene is empty");
  if (n > (1u << 24)) return make_error("ply: {} Gaussians is above the model limit of 2^24", n);
  ModelData m;
  m.name = name;
  m.num_components = 1;
  m.feature_size = 1;
  m.hidden_size = 1;
  m.num_nodes = 1;
  m.parents.assign(kSmplxParents.begin(), kSmplxParents.end());
  m.joint_rest = standard_rest_joints();
  m.position = s.position;
  m.log_scale = s.scale;
  m.rotation.resize(4 * n);
  for (size_t k = 0; k < n; ++k) normalized_quaternion(&s.rotation[4 * k], &m.rotation[4 * k]);
  m.color.resize(3 * n);
  m.opacity.resize(n);
  for (size_t k = 0; k < n; ++k) {
    for (int c = 0; c < 3; ++c) m.color[3 * k + static_cast<size_t>(c)] = activated_color(s, k, c);
    m.opacity[k] = activated_opacity(s, k);
  }
  m.component.assign(n, 0);
  m.skin_joint.assign(4 * n, 0);
  m.skin_weight.assign(4 * n, 0.0f);
  m.node_index.assign(3 * n, 0);
  m.node_weight.assign(3 * n, 0.0f);
  for (size_t k = 0; k < n; ++k) {
    m.skin_weight[4 * k] = 1.0f;
    m.node_weight[3 * k] = 1.0f;
  }
  m.uses_expression = {0};
  m.mlp_w0.assign(kThetaSize, 0.0f);
  m.mlp_b0 = {0.0f};
  m.mlp_w1 = {0.0f};
  m.mlp_b1 = {0.0f};
  m.node_component = {0};
  m.bs_node.assign(3, 0.0f);
  m.generator = "splatcast convert (INRIA PLY import)";
  m.notes = fmt::format("static scene, {} Gaussians, SH degree {} in the source (band 0 kept)", n, s.sh_degree);
  return m;
}

}  // namespace splatcast::core
