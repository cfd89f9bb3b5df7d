// libFuzzer target: the INRIA PLY reader and the scene conversion.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "splatcast/core/ply.h"

using namespace splatcast::core;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  (void)bytes;
  PlyReadOptions o;
  o.max_vertices = 1u << 16;
  auto scene = parse_inria_ply(bytes, o);
  if (scene) (void)scene_to_cloud(*scene);
  return 0;
}
