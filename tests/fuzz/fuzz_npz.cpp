// libFuzzer target: the .npz (zip + npy) reader and the AMASS import.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "splatcast/core/npz.h"

using namespace splatcast::core;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  (void)bytes;
  NpzLimits limits;
  limits.max_array_bytes = 8u << 20;
  limits.max_total_bytes = 32u << 20;
  auto arrays = parse_npz(bytes, limits);
  if (arrays) (void)amass_from_npz(*arrays);
  return 0;
}
