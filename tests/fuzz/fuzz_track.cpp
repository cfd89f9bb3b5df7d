// libFuzzer target: the JSON files of recordings and datasets — tracks/<camera>.json
// (parse_track_json, for a two-frame 100 x 200 camera), recording.json (parse_recording_json), and
// an EasyMocap dataset's per-frame SMPL parameters and joints (parse_smpl_json, parse_joints_json).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "splatcast/train/easymocap.h"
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
  if (auto p = parse_smpl_json(text, "fuzz.json")) {
    for (const auto& person : *p) (void)(person.poses.at(65) + person.rh[2] + (person.joints.empty() ? 0 : person.joints.back()[2]));
  }
  if (auto j = parse_joints_json(text, "fuzz.json")) {
    for (const auto& person : *j) (void)person.joints.size();
  }
  return 0;
}
