// Helpers shared by the benchmark programs: the demo model, timing, table printing.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/model_file.h"

namespace splatcast::bench {

inline double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

/// The model named by `--model FILE`, else the default demo avatar built in-process.
inline core::Model load_or_build(int argc, char** argv) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--model") {
      auto m = core::ModelReader::open(argv[i + 1]);
      if (!m) {
        fmt::print(stderr, "error: {}\n", m.message());
        std::exit(1);
      }
      return std::move(*m);
    }
  }
  fmt::print(stderr, "building the default demo avatar (200K Gaussians; pass --model FILE to use another)...\n");
  auto data = core::make_demo_avatar({});
  if (!data) {
    fmt::print(stderr, "error: {}\n", data.message());
    std::exit(1);
  }
  auto bytes = core::serialize_model(*data);
  auto m = core::ModelReader::parse(*bytes);
  if (!m) std::exit(1);
  return std::move(*m);
}

inline bool has_flag(int argc, char** argv, const char* flag) {
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == flag) return true;
  }
  return false;
}

}  // namespace splatcast::bench
