// Pinhole camera in OpenCV axes (+x right, +y down, +z forward), DESIGN.md §5.
#pragma once

#include <array>
#include <string>
#include <string_view>

#include "splatcast/core/result.h"

namespace splatcast::core {

struct Camera {
  int width = 512;
  int height = 512;
  double fx = 700.0, fy = 700.0;  // pixels
  double cx = 256.0, cy = 256.0;  // pixels; pixel (u, v) has its centre at (u + 0.5, v + 0.5)
  std::array<double, 9> rotation = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // world-to-camera R, row-major
  std::array<double, 3> translation = {0, 0, 0};                  // world-to-camera t

  /// A camera at `eye` looking at `target` with world +Y up; vertical field of view in degrees.
  static Camera look_at(const std::array<double, 3>& eye, const std::array<double, 3>& target, int width,
                        int height, double fov_y_degrees);
  /// A camera orbiting `target`: azimuth 0 looks from +Z (the avatar's front), elevation lifts it.
  static Camera orbit(const std::array<double, 3>& target, double azimuth_degrees, double elevation_degrees,
                      double distance, int width, int height, double fov_y_degrees);
};

/// Parses {"width","height","fx","fy","cx","cy","world_to_camera": 3x4 or 4x4 row-major (12 or 16
/// numbers, or nested rows)}; checks sizes (1..16384), finiteness and that R is a rotation.
Result<Camera> camera_from_json(std::string_view text);
std::string camera_to_json(const Camera& camera);

/// Plausible camera values (docs/decisions.md, "Plausible models").
inline constexpr double kMinFocalPixels = 0.01;
inline constexpr double kMaxFocalPixels = 1e7;
inline constexpr double kMaxPrincipalPixels = 1e7;
inline constexpr double kMaxCameraTranslation = 1e5;  // metres

/// Size, focal lengths, principal point and translation within the plausible ranges, and an
/// orthonormal rotation.
Status validate_camera(const Camera& camera);

}  // namespace splatcast::core
