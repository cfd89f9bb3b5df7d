// libFuzzer target: the .sca reader; a model it accepts must be safe to use (every tensor view
// touched). A packed file is also read as previews: from the whole input and from its first half.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "splatcast/core/model_file.h"
#include "splatcast/core/model_pack.h"

using namespace splatcast::core;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  (void)bytes;
  auto model = ModelReader::parse(bytes);
  if (model) {
    const ModelData d = to_model_data(*model);
    (void)d;
  }
  if (is_packed_model(bytes)) {
    for (size_t end : {size, size / 2}) {
      auto preview = ModelReader::preview(bytes.first(end));
      if (preview) {
        const ModelData d = to_model_data(preview->model);
        (void)d;
      }
    }
  }
  return 0;
}
