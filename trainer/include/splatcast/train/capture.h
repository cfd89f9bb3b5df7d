// The multi-view capture the trainer reads (DESIGN.md §8; documented in docs/capture-format.md):
// capture.json (cameras, frames with their 79 pose parameters, held-out cameras and frames),
// images/<camera>/<frame>.png and masks/<camera>/<frame>.png.
#pragma once

#include <filesystem>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "splatcast/core/camera.h"
#include "splatcast/core/image.h"
#include "splatcast/core/pose.h"
#include "splatcast/core/result.h"

namespace splatcast::train {

/// A frame's file name in captures and recordings: the index in 5 digits, ".png".
std::string frame_file_name(uint32_t frame);

/// A camera id is also a folder name: 1-64 of [A-Za-z0-9_-].
bool valid_camera_id(const std::string& id);

struct CaptureCamera {
  std::string id;  // [A-Za-z0-9_-]{1,64}: also the folder name
  core::Camera camera;
};

struct CaptureFrame {
  uint32_t index = 0;  // the file name: images/<camera>/<index, 5 digits>.png
  core::PoseParams pose{};
};

struct Capture {
  std::filesystem::path dir;
  std::string name;
  std::string source;  // the recording's origin and licence (optional; the trained model's notes quote it)
  std::array<float, 3> background = {1, 1, 1};
  std::vector<CaptureCamera> cameras;
  std::vector<CaptureFrame> frames;
  std::set<std::string> held_out_cameras;
  std::set<uint32_t> held_out_frames;
  /// The subject's rest skeleton ([55, 3] metres, DESIGN §3's canonical space; version 2's
  /// `skeleton.joint_rest`), or empty: the built-in one.
  std::vector<float> joint_rest;

  std::filesystem::path image_path(const std::string& camera, uint32_t frame) const;
  std::filesystem::path mask_path(const std::string& camera, uint32_t frame) const;
  /// Frames and cameras used for training (neither held out), and the evaluation splits.
  std::vector<size_t> training_cameras() const;
  std::vector<size_t> training_frames() const;
  std::vector<size_t> held_out_camera_list() const;
  std::vector<size_t> held_out_frame_list() const;
};

struct CaptureLimits {
  size_t max_cameras = 256;
  size_t max_frames = 100000;
  int max_image_side = 8192;
  uint64_t max_json_bytes = 256ull << 20;
};

/// Reads and checks capture.json and that every image and mask exists with its camera's size
/// (PNG headers only). Errors name the camera, the frame or the field.
core::Result<Capture> load_capture(const std::filesystem::path& dir, const CaptureLimits& limits = {});

/// The capture.json part alone (no file checks): what load_capture parses, and the fuzz target.
core::Result<Capture> parse_capture_json(std::string_view text, const std::filesystem::path& dir, const CaptureLimits& limits = {});

/// The 55 rest joints from the 22 body joints a capture may give: the jaw, eyes and fingers placed
/// by proportion (the built-in skeleton's offsets from their parents, scaled by the head's and the
/// hands' parent bones).
std::vector<float> complete_rest_skeleton(std::span<const float> body22);

/// Writes capture.json for `capture` (images and masks are the caller's): version 2 when it carries
/// a skeleton, else version 1.
core::Status write_capture_json(const Capture& capture);

/// An image and its mask (0..1 per pixel) of one camera and frame, checked against the camera.
struct CaptureView {
  core::ImageF image;
  std::vector<float> mask;
};
core::Result<CaptureView> load_view(const Capture& capture, size_t camera, size_t frame);

}  // namespace splatcast::train
