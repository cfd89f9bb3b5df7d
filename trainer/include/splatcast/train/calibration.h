// Camera calibrations of real multi-view recordings (issue 24), read into our pinhole cameras plus
// their lens distortion. Formats: Qualisys `.qca.txt` (XML) and OpenCV/EasyMocap `intri.yml` +
// `extri.yml` (OpenCV FileStorage YAML). Documented in docs/capture-format.md.
//
// A calibration is untrusted input: the whole file is bounded, every element and attribute
// bounded, every number finite and within the plausible camera ranges (core::validate_camera), and
// an error names the file's camera (its serial) and the attribute.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "splatcast/core/camera.h"
#include "splatcast/core/result.h"

namespace splatcast::train {

/// Brown–Conrady lens distortion on normalised image coordinates (x, y) = ((u − cx) / fx, (v − cy) / fy)
/// in OpenCV's convention: radial k1..k3, tangential p1, p2.
struct LensDistortion {
  double k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;
  bool none() const { return k1 == 0 && k2 == 0 && k3 == 0 && p1 == 0 && p2 == 0; }
};

struct CalibratedCamera {
  std::string name;     // the file's own name for it (Qualisys: its serial)
  bool active = true;   // Qualisys: active="1"
  core::Camera camera;  // OpenCV axes, world-to-camera, metres; the world is the file's (Qualisys: +Z up)
  LensDistortion distortion;
  double residual_mm = 0;  // the calibration's own average residual, where the file gives one
};

struct CalibrationLimits {
  size_t max_bytes = 4u << 20;
  size_t max_cameras = 256;
};

/// A Qualisys calibration (`<calibration><cameras><camera serial=…>` with `fov_video`, `transform`
/// and `intrinsic`): focal lengths and principal point in the file's sub-pixel units (64 a pixel),
/// the principal point relative to the video's field of view, the camera's position in millimetres
/// and the rotation taking world axes to the camera's (Qualisys camera axes: +Y up, looking
/// along −Z; ours: +Y down, looking along +Z). `view_rotation` other than 0 is refused.
core::Result<std::vector<CalibratedCamera>> parse_qualisys_calibration(std::string_view text, const CalibrationLimits& limits = {});

/// Image sizes by camera name, for calibrations that do not carry them (EasyMocap's often do not:
/// the import takes them from the images or videos).
using ImageSizes = std::map<std::string, std::pair<int, int>>;

/// An OpenCV FileStorage pair as EasyMocap and ZJU-MoCap write it: `intri.yml` with `names` (the
/// cameras), `K_<name>` (3x3) and `dist_<name>` (1x5: k1 k2 p1 p2 k3, or 1x4), optionally
/// `H_<name>`/`W_<name>`; `extri.yml` with `Rot_<name>` (3x3) or `R_<name>` (a 3x1 Rodrigues
/// vector) and `T_<name>` (3x1, metres): world to camera, OpenCV axes. A camera without a size in
/// the file takes it from `sizes`.
core::Result<std::vector<CalibratedCamera>> parse_opencv_calibration(std::string_view intri, std::string_view extri,
                                                                      const ImageSizes& sizes = {}, const CalibrationLimits& limits = {});

/// Reads a calibration by its name: `*.qca.txt` (Qualisys), or `intri.yml` (its `extri.yml` beside
/// it) or a folder holding both. Errors are prefixed with the path.
core::Result<std::vector<CalibratedCamera>> read_calibration(const std::filesystem::path& path, const ImageSizes& sizes = {},
                                                              const CalibrationLimits& limits = {});

/// Where a normalised, undistorted point lands once the lens distorts it.
std::array<double, 2> distort_normalized(const LensDistortion& d, double x, double y);
/// The inverse, by fixed-point iteration (converges for the mild lenses of real calibrations;
/// returns the best estimate after 20 steps otherwise).
std::array<double, 2> undistort_normalized(const LensDistortion& d, double x, double y);

}  // namespace splatcast::train
