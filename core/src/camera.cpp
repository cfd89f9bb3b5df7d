// Camera construction (look-at, orbit) and its JSON form.
#include "splatcast/core/camera.h"

#include <cmath>
#include <nlohmann/json.hpp>

namespace splatcast::core {
namespace {

constexpr int kMaxImageSide = 16384;
constexpr double kPi = 3.14159265358979323846;

std::array<double, 3> sub(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
std::array<double, 3> cross(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
std::array<double, 3> normalized(const std::array<double, 3>& a) {
  const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  return {a[0] / n, a[1] / n, a[2] / n};
}

}  // namespace

Camera Camera::look_at(const std::array<double, 3>& eye, const std::array<double, 3>& target, int width, int height,
                       double fov_y_degrees) {
  Camera c;
  c.width = width;
  c.height = height;
  c.fy = 0.5 * height / std::tan(0.5 * fov_y_degrees * kPi / 180.0);
  c.fx = c.fy;
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  const auto forward = normalized(sub(target, eye));
  std::array<double, 3> up = {0, 1, 0};
  if (std::fabs(forward[1]) > 0.999) up = {0, 0, forward[1] > 0 ? 1.0 : -1.0};
  const auto right = normalized(cross(forward, up));
  const auto down = cross(forward, right);
  c.rotation = {right[0], right[1], right[2], down[0], down[1], down[2], forward[0], forward[1], forward[2]};
  for (int r = 0; r < 3; ++r) {
    c.translation[static_cast<size_t>(r)] =
        -(c.rotation[static_cast<size_t>(3 * r)] * eye[0] + c.rotation[static_cast<size_t>(3 * r + 1)] * eye[1] +
          c.rotation[static_cast<size_t>(3 * r + 2)] * eye[2]);
  }
  return c;
}

Camera Camera::orbit(const std::array<double, 3>& target, double azimuth_degrees, double elevation_degrees,
                     double distance, int width, int height, double fov_y_degrees) {
  const double az = azimuth_degrees * kPi / 180.0;
  const double el = elevation_degrees * kPi / 180.0;
  const std::array<double, 3> eye = {target[0] + distance * std::cos(el) * std::sin(az),
                                     target[1] + distance * std::sin(el),
                                     target[2] + distance * std::cos(el) * std::cos(az)};
  return look_at(eye, target, width, height, fov_y_degrees);
}

Status validate_camera(const Camera& c) {
  if (c.width < 1 || c.width > kMaxImageSide || c.height < 1 || c.height > kMaxImageSide) {
    return make_error("camera: size {}x{} outside 1..{}", c.width, c.height, kMaxImageSide);
  }
  // Plausible ranges (docs/decisions.md, "Plausible models"): a focal length of 1e-300 pixels or a
  // camera a light-year away is refused like a malformed one.
  if (!(c.fx >= kMinFocalPixels && c.fx <= kMaxFocalPixels && c.fy >= kMinFocalPixels && c.fy <= kMaxFocalPixels)) {
    return make_error("camera: focal lengths fx={} fy={} must lie in [{}, {}] pixels", c.fx, c.fy, kMinFocalPixels, kMaxFocalPixels);
  }
  if (!(std::fabs(c.cx) <= kMaxPrincipalPixels && std::fabs(c.cy) <= kMaxPrincipalPixels)) {
    return make_error("camera: principal point ({}, {}) must lie within {} pixels of the origin", c.cx, c.cy, kMaxPrincipalPixels);
  }
  for (double t : c.translation) {
    if (!(std::fabs(t) <= kMaxCameraTranslation)) {
      return make_error("camera: translation {} must be finite and within {} m", t, kMaxCameraTranslation);
    }
  }
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += c.rotation[static_cast<size_t>(3 * a + k)] * c.rotation[static_cast<size_t>(3 * b + k)];
      if (!(std::fabs(dot - (a == b ? 1.0 : 0.0)) < 1e-4)) return make_error("camera: world_to_camera rotation is not orthonormal");
    }
  }
  return ok_status();
}

Result<Camera> camera_from_json(std::string_view text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return make_error("camera json: not a JSON object");
  Camera c;
  auto number = [&](const char* key, double& out) -> Status {
    if (!j.contains(key)) return make_error("camera json: missing '{}'", key);
    if (!j[key].is_number()) return make_error("camera json: '{}' is not a number", key);
    out = j[key].get<double>();
    return ok_status();
  };
  double w = 0, h = 0;
  for (auto [key, out] : {std::pair{"width", &w}, {"height", &h}, {"fx", &c.fx}, {"fy", &c.fy}, {"cx", &c.cx}, {"cy", &c.cy}}) {
    if (auto s = number(key, *out); !s) return s.error();
  }
  if (w != std::floor(w) || h != std::floor(h) || w < 1 || h < 1 || w > kMaxImageSide || h > kMaxImageSide) {
    return make_error("camera json: width/height must be whole numbers in 1..{}", kMaxImageSide);
  }
  c.width = static_cast<int>(w);
  c.height = static_cast<int>(h);
  if (!j.contains("world_to_camera")) return make_error("camera json: missing 'world_to_camera'");
  std::vector<double> m;
  for (const auto& item : j["world_to_camera"]) {
    if (item.is_array()) {
      for (const auto& v : item) {
        if (!v.is_number()) return make_error("camera json: 'world_to_camera' holds a non-number");
        m.push_back(v.get<double>());
      }
    } else if (item.is_number()) {
      m.push_back(item.get<double>());
    } else {
      return make_error("camera json: 'world_to_camera' holds a non-number");
    }
  }
  if (m.size() != 12 && m.size() != 16) return make_error("camera json: 'world_to_camera' has {} numbers (need 12 or 16)", m.size());
  for (size_t r = 0; r < 3; ++r) {
    for (size_t k = 0; k < 3; ++k) c.rotation[3 * r + k] = m[4 * r + k];
    c.translation[r] = m[4 * r + 3];
  }
  if (auto s = validate_camera(c); !s) return s.error();
  return c;
}

std::string camera_to_json(const Camera& c) {
  nlohmann::json j;
  j["width"] = c.width;
  j["height"] = c.height;
  j["fx"] = c.fx;
  j["fy"] = c.fy;
  j["cx"] = c.cx;
  j["cy"] = c.cy;
  nlohmann::json rows = nlohmann::json::array();
  for (size_t r = 0; r < 3; ++r) {
    rows.push_back({c.rotation[3 * r], c.rotation[3 * r + 1], c.rotation[3 * r + 2], c.translation[r]});
  }
  j["world_to_camera"] = rows;
  return j.dump(2);
}

}  // namespace splatcast::core
