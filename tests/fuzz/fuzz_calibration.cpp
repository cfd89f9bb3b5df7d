// libFuzzer target: camera calibrations — Qualisys .qca.txt (the XML reader and the camera
// conversion) and OpenCV/EasyMocap intri.yml + extri.yml (the YAML subset reader), the input
// read as each: whole, and as intri + extri split at its middle.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "splatcast/train/calibration.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace splatcast::train;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto touch = [](const auto& cams) {
    if (cams) {
      for (const auto& c : *cams) (void)undistort_normalized(c.distortion, 0.1, -0.2);
    }
  };
  touch(parse_qualisys_calibration(text));
  const ImageSizes sizes = {{"1", {640, 480}}, {"01", {1920, 1080}}};
  touch(parse_opencv_calibration(text, text, sizes));
  touch(parse_opencv_calibration(text.substr(0, size / 2), text.substr(size / 2), sizes));
  return 0;
}
