// Reading, validating and writing .sca model files (DESIGN.md §6).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "splatcast/core/model.h"
#include "splatcast/core/model_data.h"
#include "splatcast/core/result.h"

namespace splatcast::core {

inline constexpr char kModelMagic[8] = {'S', 'P', 'L', 'A', 'T', 'C', 'A', 'V'};
inline constexpr uint32_t kModelVersion = 1;
inline constexpr uint32_t kMaxManifestBytes = 1u << 20;
inline constexpr uint64_t kTensorAlignment = 256;
inline constexpr uint64_t kDefaultMaxModelBytes = 256ull << 20;

/// Plausible values (docs/decisions.md, "Plausible models"): a file whose values lie outside these
/// is refused by field, like a malformed one. They are generous bounds around what training and
/// PLY import produce, so that a model that passes cannot make Gaussians kilometres wide, a
/// skeleton light-years tall or blendshapes that overflow a decoder.
struct PlausibleRange {
  const char* tensor;
  float lo, hi;
  const char* unit;
};
inline constexpr PlausibleRange kPlausibleRanges[] = {
    {"position", -1000.0f, 1000.0f, "metres"},       // canonical space: a scene, not a continent
    {"log_scale", -64.0f, 5.0f, "log metres"},       // exp(5): Gaussians up to 148 m across
    {"color", -16.0f, 16.0f, "linear colour"},       // PLY DC colours reach ~5
    {"rotation", -64.0f, 64.0f, "quaternion units"}, // normalised by the decoder
    {"mlp_w0", -256.0f, 256.0f, "weight"},
    {"mlp_b0", -256.0f, 256.0f, "bias"},
    {"mlp_w1", -256.0f, 256.0f, "weight"},
    {"mlp_b1", -256.0f, 256.0f, "bias"},
    {"bs_rotation", -64.0f, 64.0f, "quaternion units per feature"},
    {"bs_scale", -16.0f, 16.0f, "log metres per feature"},
    {"bs_color", -64.0f, 64.0f, "colour per feature"},
    {"bs_node", -10.0f, 10.0f, "metres per feature"},
    {"joint_rest", -10.0f, 10.0f, "metres"},         // a person's rest skeleton near the origin
};

struct ModelReadOptions {
  uint64_t max_file_bytes = kDefaultMaxModelBytes;  // files above this are refused before reading
};

/// A packed model's preview from a prefix of its file (ModelReader::preview).
struct ModelPreview;

class ModelReader {
 public:
  /// Validates `bytes` (every rule of DESIGN.md §6) and returns a Model viewing them. The bytes are
  /// copied once into 256-byte-aligned storage. Every entry point also takes a packed model
  /// (model_pack.h): it is expanded into the §6 layout, checked as such, and keeps its own bytes
  /// as the file (content id, downloads).
  static Result<Model> parse(std::span<const std::byte> bytes, const ModelReadOptions& options = {});
  /// Memory-maps `path` and validates it; the Model views the mapping. A file rewritten in place
  /// (truncated, or edited) changes under the mapping: use load() where that can happen.
  static Result<Model> open(const std::filesystem::path& path, const ModelReadOptions& options = {});
  /// Reads `path` into private memory and validates it: the Model's bytes never change or vanish
  /// when the file is later rewritten, truncated or edited in place (a server serving a content id).
  /// A file that changes size while it is read is refused (kIo, field "file").
  static Result<Model> load(const std::filesystem::path& path, const ModelReadOptions& options = {});
  /// Validates bytes already held by `storage` (must be at least 8-byte aligned).
  static Result<Model> from_storage(std::shared_ptr<const ByteStorage> storage, const ModelReadOptions& options);
  /// The model a prefix of a packed file gives (model_pack.h, unpack_model_prefix): the complete
  /// model's §6 layout with the Gaussians still to come invisible, checked by every rule of §6.
  /// Its content id is empty and its file is its §6 layout: a preview is never the model.
  static Result<ModelPreview> preview(std::span<const std::byte> prefix, const ModelReadOptions& options = {});

 private:
  static Result<Model> validate(std::shared_ptr<const ByteStorage> storage, const ModelReadOptions& options);
  // A packed file (model_pack.h): unpacked, laid out as §6 and checked as such.
  static Result<Model> expand_packed(std::shared_ptr<const ByteStorage> storage, const ModelReadOptions& options);
};

struct ModelPreview {
  Model model;
  uint32_t levels = 0, levels_present = 0;
  uint64_t gaussians_present = 0;
  bool complete = false;  // every level arrived (the whole file still needs its content id checked)
};

/// Quantizes `data` to the §6 layout (f16 where the format says so) and returns the file bytes.
/// The result is parsed back before it is returned, so a writer bug cannot produce an invalid file.
Result<std::vector<std::byte>> serialize_model(const ModelData& data);

/// serialize_model without parsing the result back (the caller checks it).
Result<std::vector<std::byte>> serialize_unchecked(const ModelData& data);

/// Serializes and writes atomically (temporary file + rename).
Status write_model_file(const ModelData& data, const std::filesystem::path& path);

/// Low level: the file made of `manifest_bytes` and the tensor data region, with the tensors placed
/// at their table offsets. Exposed for tests that build malformed files.
std::vector<std::byte> assemble_model_bytes(std::span<const std::byte> manifest_bytes,
                                            std::span<const std::vector<std::byte>> tensor_bytes,
                                            std::span<const uint64_t> offsets);

/// The manifest of `data` without its tensor table: name, counts, activation, skeleton, camera,
/// provenance (shared by the §6 writer and the packed one, model_pack.h).
proto::ModelManifest manifest_without_tensors(const ModelData& data);
/// A manifest's bytes, deterministic (map fields, the provenance's metrics, in key order), so the
/// same model always writes to the same bytes and content id.
std::string serialize_manifest(const proto::ModelManifest& manifest);
/// A manifest's default camera, checked.
Result<Camera> camera_from_proto(const proto::CameraInfo& info);

/// Rounds up to the tensor alignment.
inline uint64_t align_tensor_offset(uint64_t x) { return (x + kTensorAlignment - 1) / kTensorAlignment * kTensorAlignment; }

}  // namespace splatcast::core
