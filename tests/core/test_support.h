// Shared test helpers: small demo models, the third-party data folder, temporary directories.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "splatcast/core/model_data.h"
#include "splatcast/core/model_file.h"

namespace splatcast::test {

/// A small demo avatar (3000 Gaussians, 16 components, 150 nodes, 300 kept), built once.
const core::ModelData& small_demo();
/// Its serialized bytes, and the parsed Model (built once).
const std::vector<std::byte>& small_demo_bytes();
const core::Model& small_demo_model();

/// ../shared/data/<name>; the test is skipped when the folder is absent.
std::filesystem::path shared_data(const std::string& name);
/// A fresh directory under the system temp dir.
std::filesystem::path temp_dir(const std::string& tag);

}  // namespace splatcast::test
