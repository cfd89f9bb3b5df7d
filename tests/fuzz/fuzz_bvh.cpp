// libFuzzer target: the BVH parser and the retarget onto SMPL-X.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "splatcast/core/bvh.h"
#include "splatcast/core/skeleton.h"

using namespace splatcast::core;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  (void)bytes;
  BvhLimits limits;
  limits.max_values = 1u << 20;
  auto bvh = parse_bvh(std::string_view(reinterpret_cast<const char*>(data), size), limits);
  if (bvh) (void)retarget_bvh(*bvh, standard_rest_joints());
  return 0;
}
