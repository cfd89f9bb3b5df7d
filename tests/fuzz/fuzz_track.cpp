// libFuzzer target: a recording's files the tracker and the fit read back — tracks/<camera>.json
// (parse_track_json, for a two-frame 100 x 200 camera) and recording.json (parse_recording_json).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "splatcast/train/multiview.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace splatcast::train;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  if (auto t = parse_track_json(text, "cam01", 2, 100, 200)) {
    for (const auto& f : t->frames) {
      if (f) (void)(*f)[32].visibility;
    }
  }
  if (auto r = parse_recording_json(text, "/fuzz")) (void)r->image_path(r->cameras.front().id, r->frames.back());
  return 0;
}
