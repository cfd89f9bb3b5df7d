// NumPy .npy/.npz reading (zip: stored or deflate, zip64) and AMASS-style motion import.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "splatcast/core/motion.h"
#include "splatcast/core/result.h"

namespace splatcast::core {

/// One array, converted to double (AMASS files hold f4/f8; integer and bool arrays are accepted).
struct NpyArray {
  std::string descr;             // as stored, e.g. "<f8"
  std::vector<uint64_t> shape;   // empty for a scalar
  std::vector<double> values;    // C order
  bool numeric = true;           // false for string/object arrays: listed, values not decoded
};

struct NpzLimits {
  uint64_t max_file_bytes = 1ull << 30;
  uint64_t max_entries = 256;
  uint64_t max_array_bytes = 512ull << 20;  // uncompressed bytes of one member
  uint64_t max_total_bytes = 1ull << 30;    // uncompressed bytes of all members together
};

Result<NpyArray> parse_npy(std::span<const std::byte> bytes, const NpzLimits& limits = {});
/// Reads every .npy member of a zip archive; keys drop the ".npy" suffix.
Result<std::map<std::string, NpyArray>> parse_npz(std::span<const std::byte> bytes, const NpzLimits& limits = {});

/// A store-only .npz of `<f8` arrays (for tests and exports).
std::vector<std::byte> serialize_npz(const std::map<std::string, NpyArray>& arrays);

struct AmassOptions {
  bool z_up = true;  // AMASS is Z-up; turn it to our +Y up
};

/// `poses [T, >=66]` (global orient + 21 body joints, SMPL/SMPL-H/SMPL-X order), `trans [T, 3]`,
/// `mocap_framerate` or `mocap_frame_rate`, optional `expression [T, >=10]`.
Result<PoseSequence> amass_from_npz(const std::map<std::string, NpyArray>& arrays, const AmassOptions& options = {});
Result<PoseSequence> read_amass_npz(const std::filesystem::path& path, const AmassOptions& options = {});

}  // namespace splatcast::core
