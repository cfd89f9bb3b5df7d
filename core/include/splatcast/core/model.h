// Model: a validated .sca avatar model (DESIGN.md §6) with zero-copy views of its tensors.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "splatcast/contract.h"
#include "splatcast/core/camera.h"

namespace splatcast::proto {
class ModelManifest;
class CameraInfo;
}

namespace splatcast::core {

/// The file's dtypes, as contract/contract.def lists them (the values of proto DType).
using DType = contract::DType;
size_t dtype_size(DType dtype);
const char* dtype_name(DType dtype);

/// Input size of every component MLP: 63 body-pose values and 10 expression values.
inline constexpr uint32_t kThetaSize = contract::kThetaSize;

struct ModelCounts {
  uint32_t num_gaussians = 0;   // N
  uint32_t num_components = 0;  // G
  uint32_t feature_size = 0;    // B
  uint32_t hidden_size = 0;     // H
  uint32_t num_nodes = 0;       // Ns
  uint32_t num_joints = 0;      // J
  uint32_t kept_rotation = 0;   // K_r
  uint32_t kept_scale = 0;      // K_s
  uint32_t kept_color = 0;      // K_c
};

/// Views into the file bytes, one per tensor of the contract's table (contract/contract.def, where
/// each tensor's shape, dtype and meaning are written), named as the table names them; f16 tensors
/// are raw binary16 bit patterns. node_index is in the width the file stores.
struct ModelTensors {
#define SPLATCAST_VIEW_MEMBER(name, view, value) std::span<const view> name;
  SPLATCAST_FIXED_TENSOR_TYPES(SPLATCAST_VIEW_MEMBER)
#undef SPLATCAST_VIEW_MEMBER
  std::span<const uint16_t> node_index16;  // [N, 3] u16, < Ns (when stored as u16)
  std::span<const uint32_t> node_index32;  // [N, 3] u32, < Ns (when stored as u32)

  /// Node j of Gaussian k, whichever width the file stores.
  uint32_t node_of(size_t k, size_t j) const {
    return node_index16.empty() ? node_index32[3 * k + j] : node_index16[3 * k + j];
  }
};

/// Description of one tensor as the manifest lists it.
struct TensorEntry {
  std::string name;
  DType dtype;
  std::vector<uint64_t> shape;
  uint64_t offset;
  uint64_t byte_length;
};

/// Owner of the bytes a Model views (a memory map or an aligned heap buffer).
class ByteStorage {
 public:
  virtual ~ByteStorage() = default;
  virtual std::span<const std::byte> bytes() const = 0;
};

class Model {
 public:
  const std::string& name() const { return name_; }
  const ModelCounts& counts() const { return counts_; }
  const ModelTensors& tensors() const { return tensors_; }
  const std::vector<int32_t>& parents() const { return parents_; }
  const std::vector<TensorEntry>& tensor_table() const { return table_; }
  const std::optional<Camera>& default_camera() const { return default_camera_; }
  /// The parsed manifest (provenance, metrics, …).
  const proto::ModelManifest& manifest() const { return *manifest_; }
  /// The whole file, as stored and served (a packed model's packed bytes).
  std::span<const std::byte> file_bytes() const { return source_ ? source_->bytes() : storage_->bytes(); }
  /// The §6 layout the tensors view (the file itself, unless it is packed): what GPUs upload.
  std::span<const std::byte> layout_bytes() const { return storage_->bytes(); }
  /// Whether the file is a packed model (model_pack.h), expanded on load.
  bool packed() const { return source_ != nullptr; }
  /// SHA-256 of the whole file, lower-case hex: the model's name on the wire and in caches.
  const std::string& content_id() const { return content_id_; }

 private:
  friend class ModelReader;
  std::shared_ptr<const ByteStorage> storage_;
  std::shared_ptr<const ByteStorage> source_;  // a packed file's own bytes; null otherwise
  std::shared_ptr<const proto::ModelManifest> manifest_;
  std::string name_;
  ModelCounts counts_;
  ModelTensors tensors_;
  std::vector<int32_t> parents_;
  std::vector<TensorEntry> table_;
  std::optional<Camera> default_camera_;
  std::string content_id_;
};

}  // namespace splatcast::core
