// .npz reading: the zip central directory (with zip64), stored and deflate members (zlib raw
// inflate, bounded output), and .npy headers; then the AMASS pose layout.
#include "splatcast/core/npz.h"

#include <zlib.h>

#include <cmath>
#include <cstring>
#include <string_view>

#include "splatcast/core/eigen.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/half.h"
#include "splatcast/core/skeleton.h"

namespace splatcast::core {
namespace {

uint16_t le16(const std::byte* p) { uint16_t v; std::memcpy(&v, p, 2); return v; }
uint32_t le32(const std::byte* p) { uint32_t v; std::memcpy(&v, p, 4); return v; }
uint64_t le64(const std::byte* p) { uint64_t v; std::memcpy(&v, p, 8); return v; }

struct Member {
  std::string name;
  uint16_t method = 0;
  uint64_t compressed = 0, uncompressed = 0, local_offset = 0;
  uint32_t crc = 0;
};

Result<std::vector<Member>> central_directory(std::span<const std::byte> z, const NpzLimits& limits) {
  if (z.size() < 22) return make_error("npz: {} bytes is too short for a zip archive", z.size());
  // The end-of-central-directory record is in the last 64 KiB + 22 bytes.
  size_t eocd = std::string_view::npos;
  const size_t lowest = z.size() > 65557 ? z.size() - 65557 : 0;
  for (size_t i = z.size() - 22 + 1; i-- > lowest;) {
    if (le32(z.data() + i) == 0x06054b50) {
      eocd = i;
      break;
    }
  }
  if (eocd == std::string_view::npos) return make_error("npz: no zip end-of-central-directory record (not a zip/npz file)");
  uint64_t entries = le16(z.data() + eocd + 10);
  uint64_t cd_size = le32(z.data() + eocd + 12);
  uint64_t cd_offset = le32(z.data() + eocd + 16);
  if (entries == 0xFFFF || cd_size == 0xFFFFFFFF || cd_offset == 0xFFFFFFFF) {
    if (eocd < 20 || le32(z.data() + eocd - 20) != 0x07064b50) return make_error("npz: zip64 archive without a zip64 locator");
    const uint64_t rec = le64(z.data() + eocd - 20 + 8);
    if (rec > z.size() - 56 || z.size() < 56) return make_error("npz: zip64 end record offset {} out of bounds", rec);
    if (le32(z.data() + rec) != 0x06064b50) return make_error("npz: bad zip64 end record signature");
    entries = le64(z.data() + rec + 32);
    cd_size = le64(z.data() + rec + 40);
    cd_offset = le64(z.data() + rec + 48);
  }
  if (entries > limits.max_entries) return make_error("npz: {} members, above the limit of {}", entries, limits.max_entries);
  if (cd_offset > z.size() || cd_size > z.size() - cd_offset) return make_error("npz: central directory out of bounds");
  std::vector<Member> members;
  size_t at = static_cast<size_t>(cd_offset);
  const size_t end = static_cast<size_t>(cd_offset + cd_size);
  for (uint64_t e = 0; e < entries; ++e) {
    if (at + 46 > end) return make_error("npz: central directory entry {} truncated", e);
    const std::byte* p = z.data() + at;
    if (le32(p) != 0x02014b50) return make_error("npz: central directory entry {} has a bad signature", e);
    Member m;
    m.method = le16(p + 10);
    m.crc = le32(p + 16);
    m.compressed = le32(p + 20);
    m.uncompressed = le32(p + 24);
    const size_t name_len = le16(p + 28), extra_len = le16(p + 30), comment_len = le16(p + 32);
    m.local_offset = le32(p + 42);
    if (at + 46 + name_len + extra_len + comment_len > end) return make_error("npz: central directory entry {} truncated", e);
    m.name.assign(reinterpret_cast<const char*>(p + 46), name_len);
    // zip64 extra field: the 0xFFFFFFFF fields follow in order.
    const std::byte* x = p + 46 + name_len;
    for (size_t k = 0; k + 4 <= extra_len;) {
      const uint16_t id = le16(x + k), len = le16(x + k + 2);
      if (k + 4 + len > extra_len) break;
      if (id == 0x0001) {
        size_t q = k + 4;
        auto take = [&](uint64_t& field) {
          if (field == 0xFFFFFFFF && q + 8 <= k + 4 + len) field = le64(x + q), q += 8;
        };
        take(m.uncompressed);
        take(m.compressed);
        take(m.local_offset);
      }
      k += 4 + len;
    }
    members.push_back(std::move(m));
    at += 46 + name_len + extra_len + comment_len;
  }
  return members;
}

Result<std::vector<std::byte>> member_bytes(std::span<const std::byte> z, const Member& m, const NpzLimits& limits) {
  if (m.uncompressed > limits.max_array_bytes) {
    return make_error("npz: member '{}' is {} bytes uncompressed, above the limit of {}", m.name, m.uncompressed, limits.max_array_bytes);
  }
  // Deflate cannot expand data more than ~1032:1; a member claiming more is a zip bomb or corrupt.
  if (m.method == 8 && m.uncompressed > 1032 * m.compressed + 1024) {
    return make_error("npz: member '{}' claims {} bytes from {} compressed (impossible for deflate)", m.name, m.uncompressed, m.compressed);
  }
  if (m.local_offset > z.size() || z.size() - m.local_offset < 30) return make_error("npz: member '{}' local header out of bounds", m.name);
  const std::byte* h = z.data() + m.local_offset;
  if (le32(h) != 0x04034b50) return make_error("npz: member '{}' has a bad local header signature", m.name);
  const uint64_t data_start = m.local_offset + 30 + le16(h + 26) + le16(h + 28);
  if (data_start > z.size() || m.compressed > z.size() - data_start) return make_error("npz: member '{}' data runs past the end of the file", m.name);
  const std::byte* src = z.data() + data_start;
  std::vector<std::byte> out(static_cast<size_t>(m.uncompressed));
  if (m.method == 0) {
    if (m.compressed != m.uncompressed) return make_error("npz: stored member '{}' has different sizes", m.name);
    if (!out.empty()) std::memcpy(out.data(), src, out.size());
  } else if (m.method == 8) {
    z_stream s{};
    if (inflateInit2(&s, -15) != Z_OK) return make_error("npz: zlib init failed");
    s.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(src));
    s.avail_in = static_cast<uInt>(std::min<uint64_t>(m.compressed, UINT32_MAX));
    s.next_out = reinterpret_cast<Bytef*>(out.data());
    s.avail_out = static_cast<uInt>(out.size());
    const int rc = inflate(&s, Z_FINISH);
    const uint64_t produced = s.total_out;
    inflateEnd(&s);
    if (rc != Z_STREAM_END || produced != m.uncompressed) {
      return make_error("npz: member '{}' does not inflate to its declared {} bytes (zlib {})", m.name, m.uncompressed, rc);
    }
  } else {
    return make_error("npz: member '{}' uses zip method {} (only stored and deflate are supported)", m.name, m.method);
  }
  if (crc32(0, reinterpret_cast<const Bytef*>(out.data()), static_cast<uInt>(out.size())) != m.crc) {
    return make_error("npz: member '{}' fails its CRC-32 check", m.name);
  }
  return out;
}

// Value of `key` in a Python dict literal header: returns the text after "'key':".
std::string_view dict_value(std::string_view header, std::string_view key) {
  for (const char q : {'\'', '"'}) {
    std::string needle;
    needle.reserve(key.size() + 2);
    needle.push_back(q);
    needle.append(key);
    needle.push_back(q);
    const size_t k = header.find(needle);
    if (k == std::string_view::npos) continue;
    size_t c = header.find(':', k + needle.size());
    if (c == std::string_view::npos) return {};
    ++c;
    while (c < header.size() && header[c] == ' ') ++c;
    return header.substr(c);
  }
  return {};
}

}  // namespace

Result<NpyArray> parse_npy(std::span<const std::byte> b, const NpzLimits& limits) {
  if (b.size() < 10 || std::memcmp(b.data(), "\x93NUMPY", 6) != 0) return make_error("npy: bad magic (not a .npy array)");
  const auto major = static_cast<uint8_t>(b[6]);
  size_t header_len = 0, header_start = 0;
  if (major == 1) {
    header_len = le16(b.data() + 8), header_start = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) return make_error("npy: truncated header");
    header_len = le32(b.data() + 8), header_start = 12;
  } else {
    return make_error("npy: format version {} is not supported", major);
  }
  if (header_len > 65536 || header_start + header_len > b.size()) return make_error("npy: header length {} out of bounds", header_len);
  const std::string_view header(reinterpret_cast<const char*>(b.data() + header_start), header_len);
  NpyArray a;
  std::string_view descr = dict_value(header, "descr");
  if (descr.size() < 2 || (descr[0] != '\'' && descr[0] != '"')) return make_error("npy: header has no 'descr'");
  const size_t close = descr.find(descr[0], 1);
  if (close == std::string_view::npos) return make_error("npy: unterminated 'descr'");
  a.descr = std::string(descr.substr(1, close - 1));
  const std::string_view fortran = dict_value(header, "fortran_order");
  if (fortran.substr(0, 4) == "True") return make_error("npy: Fortran-order arrays are not supported");
  if (fortran.substr(0, 5) != "False") return make_error("npy: header has no 'fortran_order'");
  std::string_view shape = dict_value(header, "shape");
  if (shape.empty() || shape[0] != '(') return make_error("npy: header has no 'shape' tuple");
  const size_t shape_end = shape.find(')');
  if (shape_end == std::string_view::npos) return make_error("npy: unterminated 'shape'");
  shape = shape.substr(1, shape_end - 1);
  uint64_t count = 1;
  for (size_t i = 0; i < shape.size();) {
    while (i < shape.size() && (shape[i] == ' ' || shape[i] == ',')) ++i;
    if (i >= shape.size()) break;
    uint64_t d = 0;
    size_t digits = 0;
    while (i < shape.size() && shape[i] >= '0' && shape[i] <= '9') {
      if (++digits > 12) return make_error("npy: shape dimension too large");
      d = d * 10 + static_cast<uint64_t>(shape[i++] - '0');
    }
    if (digits == 0 || a.shape.size() >= 8) return make_error("npy: malformed shape '({})'", shape);
    a.shape.push_back(d);
    if (d != 0 && count > limits.max_array_bytes / d) return make_error("npy: shape product overflows the size limit");
    count *= d;
  }
  if (a.descr.size() < 2) return make_error("npy: unsupported dtype '{}'", a.descr);
  const char order = a.descr[0], kind = a.descr[1];
  const std::string width_text = a.descr.substr(2);
  const size_t width = width_text == "1" ? 1 : width_text == "2" ? 2 : width_text == "4" ? 4 : width_text == "8" ? 8 : 0;
  if (order == '>' && width > 1) return make_error("npy: big-endian dtype '{}' is not supported", a.descr);
  if (kind == 'U' || kind == 'S' || kind == 'O' || kind == 'V') {
    a.numeric = false;  // strings and pickled objects (AMASS 'gender') are listed, not decoded
    return a;
  }
  if (width == 0 || (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b') || (kind == 'f' && width == 1)) {
    return make_error("npy: unsupported dtype '{}' (need float, int, uint or bool)", a.descr);
  }
  const size_t data_start = header_start + header_len;
  if (count > limits.max_array_bytes / width) return make_error("npy: array larger than the limit");
  if (b.size() - data_start != count * width) {
    return make_error("npy: shape needs {} bytes of data, the array holds {}", count * width, b.size() - data_start);
  }
  a.values.resize(static_cast<size_t>(count));
  const std::byte* p = b.data() + data_start;
  for (size_t i = 0; i < a.values.size(); ++i, p += width) {
    double v = 0;
    if (kind == 'f' && width == 8) { double x; std::memcpy(&x, p, 8); v = x; }
    else if (kind == 'f' && width == 4) { float x; std::memcpy(&x, p, 4); v = x; }
    else if (kind == 'f' && width == 2) { uint16_t h; std::memcpy(&h, p, 2); v = half_to_float(h); }
    else if (kind == 'i' && width == 8) { int64_t x; std::memcpy(&x, p, 8); v = static_cast<double>(x); }
    else if (kind == 'i' && width == 4) { int32_t x; std::memcpy(&x, p, 4); v = x; }
    else if (kind == 'i' && width == 2) { int16_t x; std::memcpy(&x, p, 2); v = x; }
    else if (kind == 'i' && width == 1) { int8_t x; std::memcpy(&x, p, 1); v = x; }
    else if (width == 8) { uint64_t x; std::memcpy(&x, p, 8); v = static_cast<double>(x); }
    else if (width == 4) { uint32_t x; std::memcpy(&x, p, 4); v = x; }
    else if (width == 2) { uint16_t x; std::memcpy(&x, p, 2); v = x; }
    else { uint8_t x; std::memcpy(&x, p, 1); v = x; }
    a.values[i] = v;
  }
  return a;
}

Result<std::map<std::string, NpyArray>> parse_npz(std::span<const std::byte> bytes, const NpzLimits& limits) {
  if (bytes.size() > limits.max_file_bytes) return make_error("npz: {} bytes, above the {}-byte limit", bytes.size(), limits.max_file_bytes);
  auto members = central_directory(bytes, limits);
  if (!members) return members.error();
  std::map<std::string, NpyArray> arrays;
  uint64_t total = 0;
  for (const Member& m : *members) {
    total += m.uncompressed;
    if (total > limits.max_total_bytes) {
      return make_error("npz: members hold more than {} bytes uncompressed in total", limits.max_total_bytes);
    }
    std::string key = m.name;
    if (key.size() > 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key.resize(key.size() - 4);
    auto data = member_bytes(bytes, m, limits);
    if (!data) return data.error();
    auto array = parse_npy(*data, limits);
    if (!array) return make_error("npz member '{}': {}", m.name, array.message());
    arrays[key] = std::move(*array);
  }
  return arrays;
}

std::vector<std::byte> serialize_npz(const std::map<std::string, NpyArray>& arrays) {
  std::vector<std::byte> out, cd;
  auto put16 = [](std::vector<std::byte>& v, uint16_t x) { for (int i = 0; i < 2; ++i) v.push_back(std::byte(x >> (8 * i))); };
  auto put32 = [](std::vector<std::byte>& v, uint32_t x) { for (int i = 0; i < 4; ++i) v.push_back(std::byte(x >> (8 * i))); };
  auto put_str = [](std::vector<std::byte>& v, std::string_view s) { for (char c : s) v.push_back(std::byte(c)); };
  for (const auto& [key, a] : arrays) {
    std::string shape = "(";
    for (size_t i = 0; i < a.shape.size(); ++i) shape += (i ? ", " : "") + std::to_string(a.shape[i]);
    shape += a.shape.size() == 1 ? ",)" : ")";
    std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': " + shape + ", }";
    while ((10 + header.size() + 1) % 64 != 0) header += ' ';
    header += '\n';
    std::vector<std::byte> npy;
    put_str(npy, "\x93NUMPY");
    npy.push_back(std::byte{1});
    npy.push_back(std::byte{0});
    put16(npy, static_cast<uint16_t>(header.size()));
    put_str(npy, header);
    for (double v : a.values) {
      uint64_t bits;
      std::memcpy(&bits, &v, 8);
      for (int i = 0; i < 8; ++i) npy.push_back(std::byte(bits >> (8 * i)));
    }
    const std::string name = key + ".npy";
    const uint32_t crc = static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(npy.data()), static_cast<uInt>(npy.size())));
    const auto offset = static_cast<uint32_t>(out.size());
    put32(out, 0x04034b50), put16(out, 20), put16(out, 0), put16(out, 0), put16(out, 0), put16(out, 0x21);
    put32(out, crc), put32(out, static_cast<uint32_t>(npy.size())), put32(out, static_cast<uint32_t>(npy.size()));
    put16(out, static_cast<uint16_t>(name.size())), put16(out, 0), put_str(out, name);
    out.insert(out.end(), npy.begin(), npy.end());
    put32(cd, 0x02014b50), put16(cd, 20), put16(cd, 20), put16(cd, 0), put16(cd, 0), put16(cd, 0), put16(cd, 0x21);
    put32(cd, crc), put32(cd, static_cast<uint32_t>(npy.size())), put32(cd, static_cast<uint32_t>(npy.size()));
    put16(cd, static_cast<uint16_t>(name.size())), put16(cd, 0), put16(cd, 0), put16(cd, 0), put16(cd, 0);
    put32(cd, 0), put32(cd, offset), put_str(cd, name);
  }
  const auto cd_offset = static_cast<uint32_t>(out.size());
  out.insert(out.end(), cd.begin(), cd.end());
  put32(out, 0x06054b50), put16(out, 0), put16(out, 0);
  put16(out, static_cast<uint16_t>(arrays.size())), put16(out, static_cast<uint16_t>(arrays.size()));
  put32(out, static_cast<uint32_t>(cd.size())), put32(out, cd_offset), put16(out, 0);
  return out;
}

Result<PoseSequence> amass_from_npz(const std::map<std::string, NpyArray>& arrays, const AmassOptions& options) {
  auto find = [&](const char* key) -> const NpyArray* {
    const auto it = arrays.find(key);
    return it == arrays.end() ? nullptr : &it->second;
  };
  const NpyArray* poses = find("poses");
  const NpyArray* trans = find("trans");
  const NpyArray* rate = find("mocap_framerate");
  if (!rate) rate = find("mocap_frame_rate");
  if (!poses) return make_error("amass: no 'poses' array");
  if (!trans) return make_error("amass: no 'trans' array");
  if (!rate) return make_error("amass: no 'mocap_framerate' (or 'mocap_frame_rate')");
  if (!poses->numeric || !trans->numeric || !rate->numeric) return make_error("amass: poses, trans and the frame rate must be numeric arrays");
  if (poses->shape.size() != 2 || poses->shape[1] < 66) return make_error("amass: 'poses' must be [T, >=66], not rank {}", poses->shape.size());
  const size_t t = static_cast<size_t>(poses->shape[0]), width = static_cast<size_t>(poses->shape[1]);
  if (t == 0) return make_error("amass: 'poses' has 0 frames");
  if (trans->shape.size() != 2 || trans->shape[0] != t || trans->shape[1] != 3) return make_error("amass: 'trans' must be [{}, 3]", t);
  if (rate->values.size() != 1 || !std::isfinite(rate->values[0]) || rate->values[0] <= 0 || rate->values[0] > 10000) {
    return make_error("amass: frame rate must be one number in (0, 10000]");
  }
  const NpyArray* expr = find("expression");
  if (expr && (!expr->numeric || expr->shape.size() != 2 || expr->shape[0] != t || expr->shape[1] < 10)) expr = nullptr;
  const Mat3d up = options.z_up ? Eigen::AngleAxisd(-1.5707963267948966, Vec3d::UnitX()).toRotationMatrix() : Mat3d::Identity();
  PoseSequence seq;
  seq.fps = rate->values[0];
  seq.frames.resize(t);
  Vec3d first = Vec3d::Zero();
  for (size_t f = 0; f < t; ++f) {
    const double* p = &poses->values[f * width];
    PoseParams& out = seq.frames[f];
    out.fill(0.0f);
    const Vec3d tr = up * Vec3d(trans->values[3 * f], trans->values[3 * f + 1], trans->values[3 * f + 2]);
    if (f == 0) first = tr;
    for (int a = 0; a < 3; ++a) out[static_cast<size_t>(a)] = static_cast<float>(tr[a] - first[a]);
    const Mat3d root = up * rodrigues(Vec3d(p[0], p[1], p[2]));
    const Vec3d w = axis_angle_from_matrix(root);
    for (int a = 0; a < 3; ++a) out[static_cast<size_t>(kGlobalOrient + a)] = static_cast<float>(w[a]);
    for (int i = 0; i < 63; ++i) out[static_cast<size_t>(kBodyPose + i)] = static_cast<float>(p[3 + i]);
    if (expr) {
      for (int e = 0; e < kNumExpression; ++e) out[static_cast<size_t>(kExpression + e)] = static_cast<float>(expr->values[f * expr->shape[1] + static_cast<size_t>(e)]);
    }
    if (auto s = validate_pose(out); !s) return make_error("amass: frame {}: {}", f, s.message());
  }
  return seq;
}

Result<PoseSequence> read_amass_npz(const std::filesystem::path& path, const AmassOptions& options) {
  NpzLimits limits;
  auto bytes = read_file_bytes(path, limits.max_file_bytes, "npz");
  if (!bytes) return bytes.error();
  auto arrays = parse_npz(*bytes, limits);
  if (!arrays) return make_error("{}: {}", path.string(), arrays.message());
  auto seq = amass_from_npz(*arrays, options);
  if (!seq) return make_error("{}: {}", path.string(), seq.message());
  seq->source = path.string();
  return seq;
}

}  // namespace splatcast::core
