// libFuzzer target: the .sca reader; a model it accepts must be safe to use (every tensor view touched).
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "splatcast/core/model_file.h"

using namespace splatcast::core;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  (void)bytes;
  auto model = ModelReader::parse(bytes);
  if (model) {
    const ModelData d = to_model_data(*model);
    (void)d;
  }
  return 0;
}
