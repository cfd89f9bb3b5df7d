// Test fixtures in OpenCV FileStorage YAML (what EasyMocap's intri.yml / extri.yml hold).
#pragma once

#include <fmt/format.h>

#include <string>
#include <vector>

namespace splatcast::test {

/// `key: !!opencv-matrix` with its rows, cols, dt d and data, four values a line.
inline std::string yml_matrix(const std::string& key, int rows, int cols, const std::vector<double>& data) {
  std::string s = key + ": !!opencv-matrix\n   rows: " + std::to_string(rows) + "\n   cols: " + std::to_string(cols) + "\n   dt: d\n   data: [ ";
  for (size_t i = 0; i < data.size(); ++i) {
    s += fmt::format("{:.17g}", data[i]);
    s += i + 1 < data.size() ? (i % 4 == 3 ? ",\n       " : ", ") : " ]\n";
  }
  return s;
}

}  // namespace splatcast::test
