#include "core/test_support.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include "splatcast/core/demo_avatar.h"

namespace splatcast::test {

const core::ModelData& small_demo() {
  static const core::ModelData data = [] {
    core::DemoAvatarOptions o;
    o.num_gaussians = 3000;
    o.num_components = 16;
    o.num_nodes = 150;
    o.kept_per_attribute = 300;
    auto d = core::make_demo_avatar(o);
    if (!d) {
      ADD_FAILURE() << d.message();
      std::abort();
    }
    return *d;
  }();
  return data;
}

const std::vector<std::byte>& small_demo_bytes() {
  static const std::vector<std::byte> bytes = [] {
    auto b = core::serialize_model(small_demo());
    if (!b) {
      ADD_FAILURE() << b.message();
      std::abort();
    }
    return *b;
  }();
  return bytes;
}

const core::Model& small_demo_model() {
  static const core::Model model = [] {
    auto m = core::ModelReader::parse(small_demo_bytes());
    if (!m) std::abort();
    return *m;
  }();
  return model;
}

std::filesystem::path shared_data(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(SPLATCAST_SHARED_DATA) / name;
  if (!std::filesystem::exists(p)) {
    ADD_FAILURE() << "missing third-party test file " << p << " (set SPLATCAST_SHARED_DATA)";
  }
  return p;
}

std::filesystem::path temp_dir(const std::string& tag) {
  auto p = std::filesystem::temp_directory_path() / ("splatcast-" + tag + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace splatcast::test
