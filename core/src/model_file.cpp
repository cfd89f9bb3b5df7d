// The .sca reader (every loader rule of DESIGN.md §6, in the order a hostile file is cheapest to
// refuse) and the writer that lays tensors out 256-byte aligned in table order.
#include "splatcast/core/model_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <new>
#include <string_view>
#include <type_traits>

#include "splatcast/core/file_io.h"
#include "splatcast/core/half.h"
#include "splatcast/core/model_pack.h"
#include "splatcast/core/sha256.h"
#include "splatcast/model.pb.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

namespace splatcast::core {
namespace {

constexpr uint32_t kMaxGaussians = 1u << 24;
constexpr uint32_t kMaxComponents = 65535;
constexpr uint32_t kMaxFeatureSize = 64;
constexpr uint32_t kMaxHiddenSize = 256;
constexpr uint32_t kRequiredJoints = 55;
constexpr int kMaxTensors = 64;
constexpr int kMaxRank = 8;
constexpr size_t kMaxNameBytes = 256;
constexpr float kWeightSumTolerance = 0.01f;  // f16 weights sum to 1 within this

// The tensor table is the contract's (contract/contract.def): names, dtypes and symbolic shapes.
using contract::Dim;
using contract::TensorSpec;
constexpr const auto& kSpecs = contract::kTensors;

uint64_t dim_value(contract::Extent e, const ModelCounts& c) {
  switch (e.dim) {
    case Dim::kLiteral: return e.value;
    case Dim::kN: return c.num_gaussians;
    case Dim::kG: return c.num_components;
    case Dim::kB: return c.feature_size;
    case Dim::kH: return c.hidden_size;
    case Dim::kNs: return c.num_nodes;
    case Dim::kJ: return c.num_joints;
    case Dim::kKr: return c.kept_rotation;
    case Dim::kKs: return c.kept_scale;
    case Dim::kKc: return c.kept_color;
  }
  return 0;
}

std::vector<uint64_t> expected_shape(const TensorSpec& spec, const ModelCounts& c) {
  std::vector<uint64_t> shape;
  for (uint8_t i = 0; i < spec.rank; ++i) shape.push_back(dim_value(spec.shape[i], c));
  return shape;
}

const TensorSpec& spec_of(std::string_view name) {
  for (const TensorSpec& s : kSpecs) {
    if (name == s.name) return s;
  }
  std::abort();  // a name this file uses that the contract lacks: a build-time inconsistency
}

std::string shape_string(const std::vector<uint64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

class AlignedBuffer final : public ByteStorage {
 public:
  explicit AlignedBuffer(std::span<const std::byte> src) : AlignedBuffer(src.size()) {
    if (size_ > 0) std::memcpy(data_, src.data(), size_);
  }
  // `size` bytes, uninitialised: the caller fills them through data().
  explicit AlignedBuffer(size_t size)
      : size_(size),
        data_(static_cast<std::byte*>(::operator new(std::max<size_t>(size_, 1), std::align_val_t{kTensorAlignment}))) {}
  std::byte* data() { return data_; }
  void shrink(size_t size) { size_ = std::min(size_, size); }
  ~AlignedBuffer() override { ::operator delete(data_, std::align_val_t{kTensorAlignment}); }
  AlignedBuffer(const AlignedBuffer&) = delete;
  AlignedBuffer& operator=(const AlignedBuffer&) = delete;
  std::span<const std::byte> bytes() const override { return {data_, size_}; }

 private:
  size_t size_;
  std::byte* data_;
};

class MappedFile final : public ByteStorage {
 public:
  MappedFile(void* base, size_t size) : base_(base), size_(size) {}
  ~MappedFile() override { ::munmap(base_, size_); }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::span<const std::byte> bytes() const override { return {static_cast<const std::byte*>(base_), size_}; }

 private:
  void* base_;
  size_t size_;
};

uint32_t read_u32(const std::byte* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

Status check_counts(const ModelCounts& c) {
  auto bounded = [](const char* field, uint64_t value, uint64_t lo, uint64_t hi) -> Status {
    if (value < lo || value > hi) return make_error("counts.{}: {} is outside [{}, {}]", field, value, lo, hi);
    return ok_status();
  };
  if (auto s = bounded("num_gaussians", c.num_gaussians, 1, kMaxGaussians); !s) return s;
  if (auto s = bounded("num_components", c.num_components, 1, kMaxComponents); !s) return s;
  if (auto s = bounded("feature_size", c.feature_size, 1, kMaxFeatureSize); !s) return s;
  if (auto s = bounded("hidden_size", c.hidden_size, 1, kMaxHiddenSize); !s) return s;
  if (auto s = bounded("num_nodes", c.num_nodes, 1, c.num_gaussians); !s) return s;
  if (c.num_joints != kRequiredJoints) {
    return make_error("counts.num_joints: {} (this version needs the {} SMPL-X joints)", c.num_joints, kRequiredJoints);
  }
  if (auto s = bounded("kept_rotation", c.kept_rotation, 0, c.num_gaussians); !s) return s;
  if (auto s = bounded("kept_scale", c.kept_scale, 0, c.num_gaussians); !s) return s;
  if (auto s = bounded("kept_color", c.kept_color, 0, c.num_gaussians); !s) return s;
  return ok_status();
}

Status check_parents(const std::vector<int32_t>& parents, uint32_t num_joints) {
  if (parents.size() != num_joints) {
    return make_error("parents: {} entries, counts.num_joints says {}", parents.size(), num_joints);
  }
  if (parents[0] != -1) return make_error("parents[0]: {} (the root's parent must be -1)", parents[0]);
  for (size_t j = 1; j < parents.size(); ++j) {
    if (parents[j] < 0 || static_cast<size_t>(parents[j]) >= j) {
      return make_error("parents[{}]: {} (must be a joint index below {})", j, parents[j], j);
    }
  }
  return ok_status();
}

template <typename T>
std::span<const T> view(std::span<const std::byte> file, const TensorEntry& e) {
  return {reinterpret_cast<const T*>(file.data() + e.offset), static_cast<size_t>(e.byte_length / sizeof(T))};
}

Status check_finite_f16(const char* name, std::span<const uint16_t> values) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!half_is_finite(values[i])) {
      return make_error("tensor '{}': element {} is {}", name, i, std::isnan(half_to_float(values[i])) ? "NaN" : "infinite");
    }
  }
  return ok_status();
}

template <typename T>
Status check_below(const char* name, std::span<const T> values, uint64_t limit, const char* what) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (values[i] >= limit) return make_error("tensor '{}': element {} is {}, not a {} (< {})", name, i, values[i], what, limit);
  }
  return ok_status();
}

Status check_weights(const char* name, std::span<const uint16_t> w, size_t width) {
  for (size_t k = 0; k * width < w.size(); ++k) {
    float sum = 0.0f;
    for (size_t j = 0; j < width; ++j) {
      const float v = half_to_float(w[k * width + j]);
      if (!(v >= 0.0f)) return make_error("tensor '{}': weight [{}, {}] is {} (must be >= 0)", name, k, j, v);
      sum += v;
    }
    if (std::fabs(sum - 1.0f) > kWeightSumTolerance) {
      return make_error("tensor '{}': weights of row {} sum to {} (must be 1)", name, k, sum);
    }
  }
  return ok_status();
}

Status check_kept_list(const char* name, std::span<const uint32_t> index, uint32_t n) {
  for (size_t i = 0; i < index.size(); ++i) {
    if (index[i] >= n) return make_error("tensor '{}': element {} is {}, not a Gaussian index (< {})", name, i, index[i], n);
    if (i > 0 && index[i] <= index[i - 1]) {
      return make_error("tensor '{}': not strictly ascending at element {} ({} after {})", name, i, index[i], index[i - 1]);
    }
  }
  return ok_status();
}

const PlausibleRange* plausible_range(std::string_view tensor) {
  for (const PlausibleRange& range : kPlausibleRanges) {
    if (tensor == range.tensor) return &range;
  }
  return nullptr;
}

Status check_range(const PlausibleRange& range, size_t i, float v) {
  if (v >= range.lo && v <= range.hi) return ok_status();
  return make_error("tensor '{}': element {} is {} {}, outside the plausible range [{}, {}] (docs/decisions.md)", range.tensor, i,
                    v, range.unit, range.lo, range.hi);
}

Status check_contents(const Model& m) {
  const ModelTensors& t = m.tensors();
  const ModelCounts& c = m.counts();
  const std::pair<const char*, std::span<const uint16_t>> halves[] = {
      {"position", t.position},       {"rotation", t.rotation},     {"log_scale", t.log_scale},
      {"color", t.color},             {"opacity", t.opacity},       {"skin_weight", t.skin_weight},
      {"node_weight", t.node_weight}, {"mlp_w0", t.mlp_w0},         {"mlp_b0", t.mlp_b0},
      {"mlp_w1", t.mlp_w1},           {"mlp_b1", t.mlp_b1},         {"bs_rotation", t.bs_rotation},
      {"bs_scale", t.bs_scale},       {"bs_color", t.bs_color},     {"bs_node", t.bs_node}};
  for (const auto& [name, values] : halves) {
    if (auto s = check_finite_f16(name, values); !s) return s;
    if (const PlausibleRange* range = plausible_range(name)) {
      for (size_t i = 0; i < values.size(); ++i) {
        if (auto s = check_range(*range, i, half_to_float(values[i])); !s) return s;
      }
    }
  }
  for (size_t i = 0; i < t.joint_rest.size(); ++i) {
    if (!std::isfinite(t.joint_rest[i])) return make_error("tensor 'joint_rest': element {} is not finite", i);
    if (auto s = check_range(*plausible_range("joint_rest"), i, t.joint_rest[i]); !s) return s;
  }
  for (size_t k = 0; k < t.opacity.size(); ++k) {
    const float o = half_to_float(t.opacity[k]);
    if (o < 0.0f || o > 1.0f) return make_error("tensor 'opacity': element {} is {} (must be in [0, 1])", k, o);
  }
  if (auto s = check_below("component", t.component, c.num_components, "component index"); !s) return s;
  for (size_t k = 1; k < t.component.size(); ++k) {
    if (t.component[k] < t.component[k - 1]) {
      return make_error("tensor 'component': Gaussians are not sorted by component (element {} is {} after {})", k,
                        t.component[k], t.component[k - 1]);
    }
  }
  if (auto s = check_below("skin_joint", t.skin_joint, c.num_joints, "joint index"); !s) return s;
  if (auto s = check_weights("skin_weight", t.skin_weight, 4); !s) return s;
  if (!t.node_index16.empty()) {
    if (auto s = check_below("node_index", t.node_index16, c.num_nodes, "node index"); !s) return s;
  } else {
    if (auto s = check_below("node_index", t.node_index32, c.num_nodes, "node index"); !s) return s;
  }
  if (auto s = check_weights("node_weight", t.node_weight, 3); !s) return s;
  if (auto s = check_below("uses_expression", t.uses_expression, 2, "flag"); !s) return s;
  if (auto s = check_kept_list("bs_rotation_index", t.bs_rotation_index, c.num_gaussians); !s) return s;
  if (auto s = check_kept_list("bs_scale_index", t.bs_scale_index, c.num_gaussians); !s) return s;
  if (auto s = check_kept_list("bs_color_index", t.bs_color_index, c.num_gaussians); !s) return s;
  if (auto s = check_below("node_component", t.node_component, c.num_components, "component index"); !s) return s;
  return ok_status();
}

}  // namespace

Result<Camera> camera_from_proto(const proto::CameraInfo& info) {
  Camera cam;
  cam.width = static_cast<int>(std::min<uint32_t>(info.width(), 1u << 30));
  cam.height = static_cast<int>(std::min<uint32_t>(info.height(), 1u << 30));
  cam.fx = info.fx();
  cam.fy = info.fy();
  cam.cx = info.cx();
  cam.cy = info.cy();
  if (info.world_to_camera_size() != 12) {
    return make_error("default_camera.world_to_camera: {} values (need 12, a row-major 3x4)", info.world_to_camera_size());
  }
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) cam.rotation[static_cast<size_t>(3 * r + k)] = info.world_to_camera(4 * r + k);
    cam.translation[static_cast<size_t>(r)] = info.world_to_camera(4 * r + 3);
  }
  if (auto s = validate_camera(cam); !s) return make_error("default_camera: {}", s.message());
  return cam;
}

size_t dtype_size(DType dtype) {
  switch (dtype) {
    case DType::kU8: return 1;
    case DType::kF16:
    case DType::kU16: return 2;
    case DType::kF32:
    case DType::kU32:
    case DType::kI32: return 4;
  }
  return 0;
}

const char* dtype_name(DType dtype) {
  switch (dtype) {
    case DType::kF16: return "f16";
    case DType::kF32: return "f32";
    case DType::kU8: return "u8";
    case DType::kU16: return "u16";
    case DType::kU32: return "u32";
    case DType::kI32: return "i32";
  }
  return "?";
}

Result<Model> ModelReader::parse(std::span<const std::byte> bytes, const ModelReadOptions& options) {
  if (bytes.size() > options.max_file_bytes) {
    return make_error("file: {} bytes exceeds the limit of {} bytes", bytes.size(), options.max_file_bytes).with(ErrorCode::kLimit, "file");
  }
  return from_storage(std::make_shared<AlignedBuffer>(bytes), options);
}

namespace {

// `path` opened for reading: a regular file within the size limit. The descriptor is the
// caller's to close.
struct OpenedFile {
  int fd;
  uint64_t size;
};
Result<OpenedFile> open_model_file(const std::filesystem::path& path, const ModelReadOptions& options) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    return make_error(err == ENOENT ? ErrorCode::kNotFound : ErrorCode::kIo, "{}: cannot open: {}", path.string(), std::strerror(err));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return make_error(ErrorCode::kInvalidArgument, "{}: not a regular file", path.string());
  }
  const auto size = static_cast<uint64_t>(st.st_size);
  if (size > options.max_file_bytes) {
    ::close(fd);
    return make_error("{}: file: {} bytes exceeds the limit of {} bytes", path.string(), size, options.max_file_bytes)
        .with(ErrorCode::kLimit, "file");
  }
  return OpenedFile{fd, size};
}

// The reader's verdict on the bytes of `path`, its errors prefixed with the path.
Result<Model> with_path(const std::filesystem::path& path, Result<Model> result) {
  if (!result) return make_error("{}: {}", path.string(), result.message()).with(result.code(), result.error().field);
  return result;
}

}  // namespace

Result<Model> ModelReader::open(const std::filesystem::path& path, const ModelReadOptions& options) {
  auto opened = open_model_file(path, options);
  if (!opened) return opened.error();
  const auto [fd, size] = *opened;
  if (size < 16) {
    ::close(fd);
    return make_error("{}: header: truncated ({} bytes, a model file needs at least 16)", path.string(), size)
        .with(ErrorCode::kInvalidData, "header");
  }
  void* base = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (base == MAP_FAILED) return make_error(ErrorCode::kIo, "{}: mmap failed: {}", path.string(), std::strerror(errno));
  return with_path(path, from_storage(std::make_shared<MappedFile>(base, size), options));
}

Result<Model> ModelReader::load(const std::filesystem::path& path, const ModelReadOptions& options) {
  auto opened = open_model_file(path, options);
  if (!opened) return opened.error();
  const auto [fd, size] = *opened;
  // One byte more than fstat said is asked for: a file that grows while it is read is seen to.
  auto buffer = std::make_shared<AlignedBuffer>(static_cast<size_t>(size) + 1);
  size_t got = 0;
  while (got < size + 1) {
    const ssize_t n = ::read(fd, buffer->data() + got, size + 1 - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      return make_error(ErrorCode::kIo, "{}: read failed: {}", path.string(), std::strerror(err));
    }
    if (n == 0) break;
    got += static_cast<size_t>(n);
  }
  ::close(fd);
  if (got != size) {
    return make_error("{}: file: changed while it was read ({} bytes, then {}{})", path.string(), size, got > size ? "more than " : "",
                      got > size ? size : got)
        .with(ErrorCode::kIo, "file");
  }
  buffer->shrink(got);
  return with_path(path, from_storage(std::move(buffer), options));
}

// Every refusal of the reader is kInvalidData (or kLimit where a configured limit is what refuses),
// with the field it names first: "tensor 'log_scale'", "counts.num_gaussians", "manifest_length".
Result<Model> ModelReader::from_storage(std::shared_ptr<const ByteStorage> storage, const ModelReadOptions& options) {
  auto result = validate(std::move(storage), options);
  if (result) return result;
  Error e = result.error();
  if (e.code == ErrorCode::kUnknown) e.code = ErrorCode::kInvalidData;
  if (e.field.empty()) e.field = e.message.substr(0, std::min(e.message.find(": "), e.message.size()));
  return e;
}

Result<Model> ModelReader::validate(std::shared_ptr<const ByteStorage> storage, const ModelReadOptions& options) {
  const std::span<const std::byte> file = storage->bytes();
  const uint64_t size = file.size();
  if (size > options.max_file_bytes) {
    return make_error(ErrorCode::kLimit, "file: {} bytes exceeds the limit of {} bytes", size, options.max_file_bytes);
  }
  if (is_packed_model(file)) return expand_packed(std::move(storage), options);
  if (size < 16) return make_error("header: truncated ({} bytes, a model file needs at least 16)", size);
  if (std::memcmp(file.data(), kModelMagic, 8) != 0) return make_error("magic: not a Splatcast model (expected 'SPLATCAV')");
  const uint32_t version = read_u32(file.data() + 8);
  if (version != kModelVersion) return make_error("version: {} is not supported (this reader knows version {})", version, kModelVersion);
  const uint32_t manifest_length = read_u32(file.data() + 12);
  if (manifest_length > kMaxManifestBytes) {
    return make_error(ErrorCode::kLimit, "manifest_length: {} bytes exceeds the limit of {} bytes", manifest_length, kMaxManifestBytes);
  }
  if (16ull + manifest_length > size) {
    return make_error("manifest_length: {} bytes at offset 16 run past the end of the file ({} bytes)", manifest_length, size);
  }
  auto manifest = std::make_shared<proto::ModelManifest>();
  if (!manifest->ParseFromArray(file.data() + 16, static_cast<int>(manifest_length))) {
    return make_error("manifest: {} bytes are not a valid ModelManifest protobuf message", manifest_length);
  }

  Model m;
  if (manifest->name().size() > kMaxNameBytes) return make_error("name: {} bytes (at most {})", manifest->name().size(), kMaxNameBytes);
  m.name_ = manifest->name();
  if (!manifest->has_counts()) return make_error("counts: missing");
  const auto& pc = manifest->counts();
  m.counts_ = ModelCounts{pc.num_gaussians(), pc.num_components(), pc.feature_size(), pc.hidden_size(), pc.num_nodes(),
                          pc.num_joints(),    pc.kept_rotation(),  pc.kept_scale(),   pc.kept_color()};
  if (auto s = check_counts(m.counts_); !s) return s.error();
  if (manifest->activation() != proto::ACTIVATION_RELU) {
    return make_error("activation: {} is not supported (only RELU)", static_cast<int>(manifest->activation()));
  }
  m.parents_.assign(manifest->parents().begin(), manifest->parents().end());
  if (auto s = check_parents(m.parents_, m.counts_.num_joints); !s) return s.error();
  if (manifest->has_default_camera()) {
    auto cam = camera_from_proto(manifest->default_camera());
    if (!cam) return cam.error();
    m.default_camera_ = *cam;
  }

  // The tensor table: names, dtypes, shapes, byte lengths, then placement.
  const auto& specs = kSpecs;
  if (manifest->tensors_size() > kMaxTensors) return make_error("tensors: {} entries (at most {})", manifest->tensors_size(), kMaxTensors);
  std::array<int, kSpecs.size()> found;
  found.fill(-1);
  uint64_t cursor = 16ull + manifest_length;
  std::string previous = "manifest";
  for (int i = 0; i < manifest->tensors_size(); ++i) {
    const auto& info = manifest->tensors(i);
    const std::string& name = info.name();
    const auto spec_it = std::find_if(specs.begin(), specs.end(), [&](const TensorSpec& s) { return name == s.name; });
    if (spec_it == specs.end()) return make_error("tensors[{}]: unknown tensor name '{}'", i, name.substr(0, 64));
    const auto spec_index = static_cast<size_t>(spec_it - specs.begin());
    if (found[spec_index] >= 0) return make_error("tensor '{}': listed twice (entries {} and {})", name, found[spec_index], i);
    found[spec_index] = i;
    const int raw_dtype = static_cast<int>(info.dtype());
    if (raw_dtype < 1 || raw_dtype > 6) return make_error("tensor '{}': dtype {} is not a known dtype", name, raw_dtype);
    const auto dtype = static_cast<DType>(raw_dtype);
    if (dtype != spec_it->dtype && dtype != spec_it->alt_dtype) {
      return make_error("tensor '{}': dtype {} (expected {})", name, dtype_name(dtype), dtype_name(spec_it->dtype));
    }
    if (info.shape_size() > kMaxRank) return make_error("tensor '{}': rank {} (at most {})", name, info.shape_size(), kMaxRank);
    std::vector<uint64_t> shape(info.shape().begin(), info.shape().end());
    uint64_t elements = 1;
    for (uint64_t d : shape) {
      if (__builtin_mul_overflow(elements, d, &elements)) {
        return make_error("tensor '{}': shape {} has an element count that overflows 64 bits", name, shape_string(shape));
      }
    }
    uint64_t expected_bytes = 0;
    if (__builtin_mul_overflow(elements, dtype_size(dtype), &expected_bytes)) {
      return make_error("tensor '{}': shape {} has a byte size that overflows 64 bits", name, shape_string(shape));
    }
    if (info.byte_length() != expected_bytes) {
      return make_error("tensor '{}': byte_length {} does not match shape {} of {} ({} bytes)", name, info.byte_length(),
                        shape_string(shape), dtype_name(dtype), expected_bytes);
    }
    if (const auto expected = expected_shape(*spec_it, m.counts_); shape != expected) {
      return make_error("tensor '{}': shape {} (the counts require {})", name, shape_string(shape), shape_string(expected));
    }
    if (dtype == DType::kU16 && name == "node_index" && m.counts_.num_nodes > 65536) {
      return make_error("tensor 'node_index': u16 cannot index {} nodes", m.counts_.num_nodes);
    }
    const uint64_t offset = info.offset();
    if (offset % kTensorAlignment != 0) return make_error("tensor '{}': offset {} is not {}-byte aligned", name, offset, kTensorAlignment);
    if (offset < cursor) return make_error("tensor '{}': offset {} overlaps {} (which ends at {})", name, offset, previous, cursor);
    if (offset != align_tensor_offset(cursor)) {
      return make_error("tensor '{}': offset {} leaves a gap after {} (expected {})", name, offset, previous, align_tensor_offset(cursor));
    }
    if (offset > size || info.byte_length() > size - offset) {
      return make_error("tensor '{}': bytes [{}, {}) run past the end of the file ({} bytes)", name, offset,
                        offset + std::min<uint64_t>(info.byte_length(), size), size);
    }
    for (uint64_t p = cursor; p < offset; ++p) {
      if (file[p] != std::byte{0}) return make_error("tensor '{}': padding byte at {} before it is not zero", name, p);
    }
    cursor = offset + info.byte_length();
    previous = "tensor '" + name + "'";
    m.table_.push_back(TensorEntry{name, dtype, std::move(shape), offset, info.byte_length()});
  }
  for (size_t s = 0; s < specs.size(); ++s) {
    if (found[s] < 0) return make_error("tensor '{}': missing", specs[s].name);
  }
  if (cursor != size) return make_error("file: {} trailing bytes after the last tensor", size - cursor);

  auto entry = [&](const char* name) -> const TensorEntry& {
    return *std::find_if(m.table_.begin(), m.table_.end(), [&](const TensorEntry& e) { return e.name == name; });
  };
  ModelTensors& t = m.tensors_;
#define SPLATCAST_VIEW(name) t.name = view<std::remove_const_t<decltype(t.name)::element_type>>(file, entry(#name));
  SPLATCAST_FIXED_TENSORS(SPLATCAST_VIEW)
#undef SPLATCAST_VIEW
  if (entry("node_index").dtype == DType::kU16) {
    t.node_index16 = view<uint16_t>(file, entry("node_index"));
  } else {
    t.node_index32 = view<uint32_t>(file, entry("node_index"));
  }
  if (auto s = check_contents(m); !s) return s.error();

  m.content_id_ = Sha256::hex(file);
  m.manifest_ = std::move(manifest);
  m.storage_ = std::move(storage);
  return m;
}

std::vector<std::byte> assemble_model_bytes(std::span<const std::byte> manifest_bytes,
                                            std::span<const std::vector<std::byte>> tensor_bytes,
                                            std::span<const uint64_t> offsets) {
  uint64_t size = 16 + manifest_bytes.size();
  for (size_t i = 0; i < tensor_bytes.size(); ++i) size = std::max<uint64_t>(size, offsets[i] + tensor_bytes[i].size());
  std::vector<std::byte> out(size, std::byte{0});
  std::memcpy(out.data(), kModelMagic, 8);
  const uint32_t version = kModelVersion;
  const auto length = static_cast<uint32_t>(manifest_bytes.size());
  std::memcpy(out.data() + 8, &version, 4);
  std::memcpy(out.data() + 12, &length, 4);
  if (!manifest_bytes.empty()) std::memcpy(out.data() + 16, manifest_bytes.data(), manifest_bytes.size());
  for (size_t i = 0; i < tensor_bytes.size(); ++i) {
    if (!tensor_bytes[i].empty()) std::memcpy(out.data() + offsets[i], tensor_bytes[i].data(), tensor_bytes[i].size());
  }
  return out;
}

namespace {

template <typename T>
std::vector<std::byte> as_bytes_vector(const std::vector<T>& v) {
  std::vector<std::byte> out(v.size() * sizeof(T));
  if (!v.empty()) std::memcpy(out.data(), v.data(), out.size());
  return out;
}

}  // namespace

proto::ModelManifest manifest_without_tensors(const ModelData& d) {
  const uint32_t n = d.num_gaussians();
  proto::ModelManifest manifest;
  manifest.set_name(d.name);
  auto* counts = manifest.mutable_counts();
  counts->set_num_gaussians(n);
  counts->set_num_components(d.num_components);
  counts->set_feature_size(d.feature_size);
  counts->set_hidden_size(d.hidden_size);
  counts->set_num_nodes(d.num_nodes);
  counts->set_num_joints(d.num_joints());
  counts->set_kept_rotation(static_cast<uint32_t>(d.bs_rotation_index.size()));
  counts->set_kept_scale(static_cast<uint32_t>(d.bs_scale_index.size()));
  counts->set_kept_color(static_cast<uint32_t>(d.bs_color_index.size()));
  manifest.set_activation(proto::ACTIVATION_RELU);
  for (int32_t p : d.parents) manifest.add_parents(p);
  if (d.default_camera) {
    const Camera& c = *d.default_camera;
    auto* cam = manifest.mutable_default_camera();
    cam->set_width(static_cast<uint32_t>(c.width));
    cam->set_height(static_cast<uint32_t>(c.height));
    cam->set_fx(c.fx);
    cam->set_fy(c.fy);
    cam->set_cx(c.cx);
    cam->set_cy(c.cy);
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) cam->add_world_to_camera(c.rotation[static_cast<size_t>(3 * r + k)]);
      cam->add_world_to_camera(c.translation[static_cast<size_t>(r)]);
    }
  }
  auto* prov = manifest.mutable_provenance();
  prov->set_generator(d.generator);
  prov->set_training_set(d.training_set);
  prov->set_seed(d.seed);
  prov->set_notes(d.notes);
  for (const auto& [k, v] : d.metrics) (*prov->mutable_metrics())[k] = v;
  return manifest;
}

Result<Model> ModelReader::expand_packed(std::shared_ptr<const ByteStorage> storage, const ModelReadOptions& options) {
  auto data = unpack_model(storage->bytes(), options);
  if (!data) return data.error();
  auto layout = serialize_unchecked(*data);
  if (!layout) return make_error("packed model: {}", layout.message());
  // The expansion is checked by every rule of §6; it is at most a few times the packed data,
  // which the cap bounded.
  ModelReadOptions expanded = options;
  expanded.max_file_bytes = UINT64_MAX;
  auto model = parse(*layout, expanded);
  if (!model) return make_error("packed model: {}", model.message());
  model->content_id_ = Sha256::hex(storage->bytes());
  model->source_ = std::move(storage);
  return model;
}

Result<ModelPreview> ModelReader::preview(std::span<const std::byte> prefix, const ModelReadOptions& options) {
  if (prefix.size() > options.max_file_bytes) {
    return make_error(ErrorCode::kLimit, "file: {} bytes exceeds the limit of {} bytes", prefix.size(), options.max_file_bytes);
  }
  auto part = unpack_model_prefix(prefix, options);
  if (!part) return part.error();
  auto layout = serialize_unchecked(part->data);
  if (!layout) return make_error("packed model preview: {}", layout.message());
  ModelReadOptions expanded = options;
  expanded.max_file_bytes = UINT64_MAX;
  auto model = parse(*layout, expanded);
  if (!model) return make_error("packed model preview: {}", model.message());
  model->content_id_.clear();
  return ModelPreview{std::move(model).value(), part->levels, part->levels_present, part->gaussians_present, part->complete};
}

std::string serialize_manifest(const proto::ModelManifest& manifest) {
  std::string bytes;
  {  // the streams hand the string its final length when they end
    google::protobuf::io::StringOutputStream stream(&bytes);
    google::protobuf::io::CodedOutputStream coded(&stream);
    coded.SetSerializationDeterministic(true);
    manifest.SerializeToCodedStream(&coded);
  }
  return bytes;
}

Result<std::vector<std::byte>> serialize_model(const ModelData& d) {
  auto file = serialize_unchecked(d);
  if (!file) return file;
  ModelReadOptions unlimited;
  unlimited.max_file_bytes = UINT64_MAX;
  if (auto check = ModelReader::parse(*file, unlimited); !check) {
    return make_error("writer produced an invalid model: {}", check.message());
  }
  return file;
}

Result<std::vector<std::byte>> serialize_unchecked(const ModelData& d) {
  const uint32_t n = d.num_gaussians();
  proto::ModelManifest manifest = manifest_without_tensors(d);

  // One blob per tensor of the contract's table, in its order, shaped by the counts.
  ModelCounts shape_counts;
  shape_counts.num_gaussians = n;
  shape_counts.num_components = d.num_components;
  shape_counts.feature_size = d.feature_size;
  shape_counts.hidden_size = d.hidden_size;
  shape_counts.num_nodes = d.num_nodes;
  shape_counts.num_joints = d.num_joints();
  shape_counts.kept_rotation = static_cast<uint32_t>(d.bs_rotation_index.size());
  shape_counts.kept_scale = static_cast<uint32_t>(d.bs_scale_index.size());
  shape_counts.kept_color = static_cast<uint32_t>(d.bs_color_index.size());
  struct Blob {
    const char* name;
    DType dtype;
    std::vector<uint64_t> shape;
    std::vector<std::byte> bytes;
  };
  std::array<Blob, kSpecs.size()> blobs;
  auto put = [&](const TensorSpec& spec, DType dtype, std::vector<std::byte> bytes) {
    blobs[static_cast<size_t>(&spec - kSpecs.data())] = Blob{spec.name, dtype, expected_shape(spec, shape_counts), std::move(bytes)};
  };
  // A tensor of one dtype: f32 arrays become f16 where the table says so, the rest is copied.
  auto put_as_specified = [&](const TensorSpec& spec, const auto& values) {
    using T = typename std::decay_t<decltype(values)>::value_type;
    if constexpr (std::is_same_v<T, float>) {
      if (spec.dtype == DType::kF16) return put(spec, spec.dtype, as_bytes_vector(floats_to_halves(values)));
    }
    put(spec, spec.dtype, as_bytes_vector(values));
  };
#define SPLATCAST_BLOB(name) put_as_specified(spec_of(#name), d.name);
  SPLATCAST_FIXED_TENSORS(SPLATCAST_BLOB)
#undef SPLATCAST_BLOB
  const TensorSpec& node_index = spec_of("node_index");
  if (d.num_nodes > 65536) {
    put(node_index, DType::kU32, as_bytes_vector(d.node_index));
  } else {
    put(node_index, DType::kU16, as_bytes_vector(std::vector<uint16_t>(d.node_index.begin(), d.node_index.end())));
  }

  for (const Blob& b : blobs) {
    uint64_t elements = 1;
    for (uint64_t dim : b.shape) elements *= dim;
    if (elements * dtype_size(b.dtype) != b.bytes.size()) {
      return make_error("model data '{}': {} bytes for shape {} of {}", b.name, b.bytes.size(), shape_string(b.shape),
                        dtype_name(b.dtype));
    }
    auto* info = manifest.add_tensors();
    info->set_name(b.name);
    info->set_dtype(static_cast<proto::DType>(b.dtype));
    for (uint64_t dim : b.shape) info->add_shape(dim);
    info->set_byte_length(b.bytes.size());
  }
  // Offsets depend on the manifest's length, which depends on the offsets' varint sizes: iterate
  // until the layout is a fixed point (two or three rounds).
  std::vector<uint64_t> offsets(blobs.size(), 0);
  std::string manifest_bytes;
  for (int round = 0; round < 8; ++round) {
    manifest_bytes = serialize_manifest(manifest);
    uint64_t cursor = 16 + manifest_bytes.size();
    bool changed = false;
    for (size_t i = 0; i < blobs.size(); ++i) {
      const uint64_t offset = align_tensor_offset(cursor);
      if (manifest.tensors(static_cast<int>(i)).offset() != offset) changed = true;
      manifest.mutable_tensors(static_cast<int>(i))->set_offset(offset);
      offsets[i] = offset;
      cursor = offset + blobs[i].bytes.size();
    }
    if (!changed) break;
  }
  if (manifest_bytes.size() > kMaxManifestBytes) return make_error("manifest: {} bytes exceeds the limit", manifest_bytes.size());
  std::vector<std::vector<std::byte>> tensor_bytes;
  for (auto& b : blobs) tensor_bytes.push_back(std::move(b.bytes));
  return assemble_model_bytes(std::as_bytes(std::span(manifest_bytes)), tensor_bytes, offsets);
}

Status write_model_file(const ModelData& data, const std::filesystem::path& path) {
  auto bytes = serialize_model(data);
  if (!bytes) return bytes.error();
  return write_file_atomic(path, *bytes, "model");
}

}  // namespace splatcast::core
