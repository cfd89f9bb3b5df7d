// libFuzzer target: capture.json — cameras, frames, held-out lists (no files are read).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "splatcast/train/capture.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  splatcast::train::CaptureLimits limits;
  limits.max_frames = 4096;
  auto capture = splatcast::train::parse_capture_json(std::string_view(reinterpret_cast<const char*>(data), size), "/nonexistent", limits);
  if (capture) {
    (void)capture->training_cameras();
    (void)capture->held_out_frame_list();
  }
  return 0;
}
