// capture.json reading, checking and writing; image/mask loading by camera and frame.
#include "splatcast/train/capture.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "splatcast/core/file_io.h"
#include "splatcast/core/skeleton.h"

namespace splatcast::train {
namespace {

using core::make_error;
using json = nlohmann::json;

// Width and height from a PNG's IHDR (the first 24 bytes), without decoding it.
core::Result<std::pair<int, int>> png_size(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error("{}: missing", path.string());
  unsigned char h[24];
  if (!in.read(reinterpret_cast<char*>(h), 24)) return make_error("{}: truncated (not a PNG)", path.string());
  static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (std::memcmp(h, sig, 8) != 0 || std::memcmp(h + 12, "IHDR", 4) != 0) return make_error("{}: not a PNG file", path.string());
  auto be = [&](int o) { return static_cast<int>((uint32_t{h[o]} << 24) | (uint32_t{h[o + 1]} << 16) | (uint32_t{h[o + 2]} << 8) | h[o + 3]); };
  return std::pair{be(16), be(20)};
}

}  // namespace

// capture.json without the exception net of parse_capture_json.
core::Result<Capture> parse_capture_checked(std::string_view text, const std::filesystem::path& dir, const CaptureLimits& limits);

std::string frame_file_name(uint32_t frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%05u.png", frame);
  return name;
}

bool valid_camera_id(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  for (char c : id) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  }
  return true;
}

std::filesystem::path Capture::image_path(const std::string& camera, uint32_t frame) const {
  return dir / "images" / camera / frame_file_name(frame);
}
std::filesystem::path Capture::mask_path(const std::string& camera, uint32_t frame) const {
  return dir / "masks" / camera / frame_file_name(frame);
}

std::vector<size_t> Capture::training_cameras() const {
  std::vector<size_t> out;
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (!held_out_cameras.count(cameras[i].id)) out.push_back(i);
  }
  return out;
}
std::vector<size_t> Capture::training_frames() const {
  std::vector<size_t> out;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!held_out_frames.count(frames[i].index)) out.push_back(i);
  }
  return out;
}
std::vector<size_t> Capture::held_out_camera_list() const {
  std::vector<size_t> out;
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (held_out_cameras.count(cameras[i].id)) out.push_back(i);
  }
  return out;
}
std::vector<size_t> Capture::held_out_frame_list() const {
  std::vector<size_t> out;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (held_out_frames.count(frames[i].index)) out.push_back(i);
  }
  return out;
}

core::Result<Capture> parse_capture_json(std::string_view text, const std::filesystem::path& dir, const CaptureLimits& limits) {
  try {
    return parse_capture_checked(text, dir, limits);
  } catch (const json::exception& e) {  // a field of an unexpected type the checks above missed
    return make_error("{}: {}", (dir / "capture.json").string(), e.what());
  }
}

core::Result<Capture> parse_capture_checked(std::string_view text, const std::filesystem::path& dir, const CaptureLimits& limits) {
  const auto file = dir / "capture.json";
  if (text.size() > limits.max_json_bytes) return make_error("{}: {} bytes exceeds the limit of {}", file.string(), text.size(), limits.max_json_bytes);
  const json j = json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return make_error("{}: not a JSON object", file.string());
  if (!j.contains("format") || !j["format"].is_string() || j["format"].get<std::string>() != "splatcast-capture") {
    return make_error("{}: 'format' must be \"splatcast-capture\"", file.string());
  }
  if (!j.contains("version") || !j["version"].is_number_integer() || (j["version"].get<int64_t>() != 1 && j["version"].get<int64_t>() != 2)) {
    return make_error("{}: 'version' must be 1 or 2", file.string());
  }
  const int64_t version = j["version"].get<int64_t>();
  Capture c;
  c.dir = dir;
  c.name = dir.filename().string();
  if (j.contains("name")) {
    if (!j["name"].is_string() || j["name"].get<std::string>().size() > 256) return make_error("{}: 'name' must be a string of at most 256 bytes", file.string());
    c.name = j["name"].get<std::string>();
  }
  if (j.contains("source")) {
    if (!j["source"].is_string() || j["source"].get<std::string>().size() > 1024) return make_error("{}: 'source' must be a string of at most 1024 bytes", file.string());
    c.source = j["source"].get<std::string>();
  }
  if (j.contains("background")) {
    const auto& b = j["background"];
    if (!b.is_array() || b.size() != 3) return make_error("{}: 'background' must be 3 numbers", file.string());
    for (size_t k = 0; k < 3; ++k) {
      if (!b[k].is_number() || !(b[k].get<double>() >= 0 && b[k].get<double>() <= 1)) return make_error("{}: 'background' values must be in [0, 1]", file.string());
      c.background[k] = b[k].get<float>();
    }
  }
  if (!j.contains("cameras") || !j["cameras"].is_array() || j["cameras"].empty()) return make_error("{}: 'cameras' must be a non-empty array", file.string());
  if (j["cameras"].size() > limits.max_cameras) return make_error("{}: {} cameras (at most {})", file.string(), j["cameras"].size(), limits.max_cameras);
  std::set<std::string> ids;
  for (size_t i = 0; i < j["cameras"].size(); ++i) {
    const json& cj = j["cameras"][i];
    if (!cj.is_object() || !cj.contains("id") || !cj["id"].is_string()) return make_error("cameras[{}]: needs a string 'id'", i);
    CaptureCamera cam;
    cam.id = cj["id"].get<std::string>();
    if (!valid_camera_id(cam.id)) return make_error("cameras[{}]: id '{}' must be 1-64 of [A-Za-z0-9_-]", i, cam.id.substr(0, 64));
    if (!ids.insert(cam.id).second) return make_error("cameras[{}]: id '{}' is used twice", i, cam.id);
    auto parsed = core::camera_from_json(cj.dump());
    if (!parsed) return make_error("camera '{}': {}", cam.id, parsed.message());
    cam.camera = *parsed;
    if (auto s = core::validate_camera(cam.camera); !s) return make_error("camera '{}': {}", cam.id, s.message());
    if (cam.camera.width > limits.max_image_side || cam.camera.height > limits.max_image_side) {
      return make_error("camera '{}': {}x{} is above the {}-pixel limit", cam.id, cam.camera.width, cam.camera.height, limits.max_image_side);
    }
    c.cameras.push_back(std::move(cam));
  }
  if (!j.contains("frames") || !j["frames"].is_array() || j["frames"].empty()) return make_error("{}: 'frames' must be a non-empty array", file.string());
  if (j["frames"].size() > limits.max_frames) return make_error("{}: {} frames (at most {})", file.string(), j["frames"].size(), limits.max_frames);
  std::set<uint32_t> indices;
  for (size_t i = 0; i < j["frames"].size(); ++i) {
    const json& fj = j["frames"][i];
    if (!fj.is_object() || !fj.contains("index") || !fj["index"].is_number_unsigned()) return make_error("frames[{}]: needs an unsigned 'index'", i);
    CaptureFrame f;
    const uint64_t index = fj["index"].get<uint64_t>();
    if (index > 99999) return make_error("frames[{}]: index {} is above 99999", i, index);
    f.index = static_cast<uint32_t>(index);
    if (!indices.insert(f.index).second) return make_error("frames[{}]: index {} is used twice", i, f.index);
    if (!fj.contains("pose") || !fj["pose"].is_array() || fj["pose"].size() != core::kPoseSize) {
      return make_error("frame {}: 'pose' must hold the {} pose parameters", f.index, core::kPoseSize);
    }
    for (size_t k = 0; k < core::kPoseSize; ++k) {
      if (!fj["pose"][k].is_number()) return make_error("frame {}: pose[{}] is not a number", f.index, k);
      f.pose[k] = fj["pose"][k].get<float>();
    }
    if (auto s = core::validate_pose(f.pose); !s) return make_error("frame {}: {}", f.index, s.message());
    c.frames.push_back(f);
  }
  if (j.contains("held_out")) {
    const json& h = j["held_out"];
    if (!h.is_object()) return make_error("{}: 'held_out' must be an object", file.string());
    if (h.contains("cameras")) {
      if (!h["cameras"].is_array()) return make_error("held_out.cameras must be an array");
      for (const auto& id : h["cameras"]) {
        if (!id.is_string() || !ids.count(id.get<std::string>())) return make_error("held_out.cameras: {} is not a camera", id.dump().substr(0, 80));
        c.held_out_cameras.insert(id.get<std::string>());
      }
    }
    if (h.contains("frames")) {
      if (!h["frames"].is_array()) return make_error("held_out.frames must be an array");
      for (const auto& f : h["frames"]) {
        if (!f.is_number_unsigned() || f.get<uint64_t>() > 99999 || !indices.count(f.get<uint32_t>())) {
          return make_error("held_out.frames: {} is not a frame index", f.dump().substr(0, 80));
        }
        c.held_out_frames.insert(f.get<uint32_t>());
      }
    }
  }
  if (j.contains("skeleton")) {
    // Version 2: the subject's rest skeleton, 22 body joints (the rest placed by proportion) or all 55.
    const json& sk = j["skeleton"];
    if (version < 2) return make_error("{}: 'skeleton' needs version 2", file.string());
    if (!sk.is_object() || !sk.contains("joint_rest") || !sk["joint_rest"].is_array()) return make_error("{}: 'skeleton' must hold 'joint_rest'", file.string());
    const json& jr = sk["joint_rest"];
    if (jr.size() != 22 && jr.size() != static_cast<size_t>(core::kNumJoints)) {
      return make_error("skeleton.joint_rest: {} joints; give the 22 body joints or all {}", jr.size(), core::kNumJoints);
    }
    std::vector<float> rest;
    for (size_t i = 0; i < jr.size(); ++i) {
      if (!jr[i].is_array() || jr[i].size() != 3) return make_error("skeleton.joint_rest[{}] ({}): must be [x, y, z] in metres", i, core::joint_name(static_cast<int>(i)));
      for (size_t a = 0; a < 3; ++a) {
        if (!jr[i][a].is_number() || !(std::abs(jr[i][a].get<double>()) <= 10)) {
          return make_error("skeleton.joint_rest[{}] ({}): coordinates must be numbers within 10 m", i, core::joint_name(static_cast<int>(i)));
        }
        rest.push_back(jr[i][a].get<float>());
      }
    }
    // A skeleton whose bones vanish cannot carry a body: every body bone at least 1 cm.
    for (int k = 1; k < core::kNumPosedJoints; ++k) {
      const int p = core::kSmplxParents[static_cast<size_t>(k)];
      const double d = std::hypot(rest[3 * size_t(k)] - rest[3 * size_t(p)], rest[3 * size_t(k) + 1] - rest[3 * size_t(p) + 1], rest[3 * size_t(k) + 2] - rest[3 * size_t(p) + 2]);
      if (!(d >= 0.01)) return make_error("skeleton.joint_rest: the bone from {} to {} is {:.4f} m (at least 0.01)", core::joint_name(p), core::joint_name(k), d);
    }
    c.joint_rest = rest.size() == 3 * static_cast<size_t>(core::kNumJoints) ? rest : complete_rest_skeleton(rest);
  }
  if (c.training_cameras().empty()) return make_error("{}: every camera is held out: nothing to train on", file.string());
  if (c.training_frames().empty()) return make_error("{}: every frame is held out: nothing to train on", file.string());
  return c;
}

core::Result<Capture> load_capture(const std::filesystem::path& dir, const CaptureLimits& limits) {
  auto bytes = core::read_file_bytes(dir / "capture.json", limits.max_json_bytes, "capture.json");
  if (!bytes) return bytes.error();
  auto parsed = parse_capture_json(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()), dir, limits);
  if (!parsed) return parsed.error();
  Capture& c = *parsed;
  // Every image and mask, by its header.
  for (const auto& cam : c.cameras) {
    for (const auto& f : c.frames) {
      for (const auto& path : {c.image_path(cam.id, f.index), c.mask_path(cam.id, f.index)}) {
        auto size = png_size(path);
        if (!size) return make_error("camera '{}', frame {}: {}", cam.id, f.index, size.message());
        if (size->first != cam.camera.width || size->second != cam.camera.height) {
          return make_error("camera '{}', frame {}: {} is {}x{}, the camera is {}x{}", cam.id, f.index, path.filename().string(),
                            size->first, size->second, cam.camera.width, cam.camera.height);
        }
      }
    }
  }
  return parsed;
}

std::vector<float> complete_rest_skeleton(std::span<const float> body) {
  const std::vector<float> standard = core::standard_rest_joints();
  std::vector<float> out(standard.size());
  std::copy(body.begin(), body.begin() + 3 * core::kNumPosedJoints, out.begin());
  const auto length = [](std::span<const float> r, int a, int b) {
    return std::hypot(r[3 * size_t(a)] - r[3 * size_t(b)], r[3 * size_t(a) + 1] - r[3 * size_t(b) + 1], r[3 * size_t(a) + 2] - r[3 * size_t(b) + 2]);
  };
  for (int j = core::kNumPosedJoints; j < core::kNumJoints; ++j) {
    const int p = core::kSmplxParents[static_cast<size_t>(j)];
    // The head's features scale with the neck–head bone, each hand's fingers with its forearm.
    int a = 12, b = 15;
    for (int q = j; q >= 0; q = core::kSmplxParents[static_cast<size_t>(q)]) {
      if (q == 20 || q == 21) {
        a = q - 2, b = q;
        break;
      }
    }
    const float s = static_cast<float>(length(out, a, b) / length(standard, a, b));
    for (size_t k = 0; k < 3; ++k) out[3 * size_t(j) + k] = out[3 * size_t(p) + k] + s * (standard[3 * size_t(j) + k] - standard[3 * size_t(p) + k]);
  }
  return out;
}

core::Status write_capture_json(const Capture& capture) {
  json j;
  j["format"] = "splatcast-capture";
  j["version"] = capture.joint_rest.empty() ? 1 : 2;
  j["name"] = capture.name;
  if (!capture.source.empty()) j["source"] = capture.source;
  j["background"] = capture.background;
  j["cameras"] = json::array();
  for (const auto& cam : capture.cameras) {
    json cj = json::parse(core::camera_to_json(cam.camera));
    cj["id"] = cam.id;
    j["cameras"].push_back(cj);
  }
  j["frames"] = json::array();
  for (const auto& f : capture.frames) j["frames"].push_back({{"index", f.index}, {"pose", f.pose}});
  j["held_out"] = {{"cameras", capture.held_out_cameras}, {"frames", capture.held_out_frames}};
  if (!capture.joint_rest.empty()) {
    json jr = json::array();
    for (size_t i = 0; i + 2 < capture.joint_rest.size(); i += 3) jr.push_back({capture.joint_rest[i], capture.joint_rest[i + 1], capture.joint_rest[i + 2]});
    j["skeleton"] = {{"joint_rest", jr}};
  }
  const std::string text = j.dump(1);
  return core::write_file_atomic(capture.dir / "capture.json", std::as_bytes(std::span(text)), "capture.json");
}

core::Result<CaptureView> load_view(const Capture& capture, size_t camera, size_t frame) {
  const auto& cam = capture.cameras.at(camera);
  const uint32_t index = capture.frames.at(frame).index;
  auto img = core::read_png(capture.image_path(cam.id, index));
  if (!img) return img.error();
  auto mask = core::read_png(capture.mask_path(cam.id, index));
  if (!mask) return mask.error();
  if (img->width != cam.camera.width || img->height != cam.camera.height || mask->width != img->width || mask->height != img->height) {
    return make_error("camera '{}', frame {}: image or mask size differs from the camera's", cam.id, index);
  }
  CaptureView v;
  v.image.width = img->width;
  v.image.height = img->height;
  v.image.rgb.resize(img->pixels.size());
  for (size_t i = 0; i < img->pixels.size(); ++i) v.image.rgb[i] = static_cast<float>(img->pixels[i]) / 255.0f;
  v.mask.resize(img->pixels.size() / 3);
  for (size_t i = 0; i < v.mask.size(); ++i) v.mask[i] = static_cast<float>(mask->pixels[3 * i]) / 255.0f;
  return v;
}

}  // namespace splatcast::train
