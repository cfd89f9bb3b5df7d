// libFuzzer target: the .spt pose-track reader and the camera JSON parser.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "splatcast/core/camera.h"
#include "splatcast/core/pose_track.h"

using namespace splatcast::core;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  (void)bytes;
  (void)parse_pose_track(bytes);
  (void)camera_from_json(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
