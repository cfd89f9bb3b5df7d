// Importing a real multi-view recording (issue 24): each camera's video (or folder of images) and
// the recording's calibration become a recording folder of undistorted frames at a training size,
// every camera on the same frame clock. Tracking and the skeleton fit read it; they write the
// capture (capture.json, masks) beside it. Layout in docs/capture-format.md, "Recordings".
//
//   recording.json                     cameras (pinhole, after undistortion and resizing), frames,
//                                      where every frame came from, what the import found
//   images/<camera>/<frame, 5 digits>.png
//
// The folder is written under a temporary name beside the destination and renamed into place when
// complete, so an interrupted or failed import never leaves a half-written recording.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "splatcast/core/camera.h"
#include "splatcast/core/image.h"
#include "splatcast/core/result.h"
#include "splatcast/train/calibration.h"

namespace splatcast::train {

struct ImportOptions {
  std::filesystem::path calibration;  // .qca.txt, intri.yml (extri.yml beside it), or their folder
  /// Camera name → its video file or image folder. Empty: every calibrated camera's `<name>.*`
  /// video (or `<name>/` image folder) in `media_dir`.
  std::map<std::string, std::filesystem::path> sources;
  std::filesystem::path media_dir;
  std::vector<std::string> cameras;  // a subset of the calibration's cameras (empty: all active ones)
  std::filesystem::path output;
  bool overwrite = false;
  double scale = 0.5;                // training size over the calibrated size
  int first = 0;                     // first output frame, on the synchronised clock
  int count = 0;                     // frames to import (0: as many as every camera has)
  int step = 1;                      // take every step-th frame
  std::map<std::string, int> offsets;  // camera → its frame that shows the clock's frame 0
  int max_size_difference = 16;      // pixels a video may lack against its calibration (codec padding)
  std::string name;                  // the recording's name (default: the output folder's)
  std::string source;                // its origin and licence, carried into captures and models' provenance
};

struct ImportedCamera {
  std::string id;
  std::filesystem::path source;
  std::string codec;          // "h264", "vp9", "png", …
  int source_width = 0, source_height = 0;
  double fps = 0;
  int offset = 0;
  int64_t source_frames = 0;  // frames the source holds
  core::Camera camera;        // the undistorted, resized pinhole camera of the written images
  double scale = 1;           // the written images' pixels per source pixel
  LensDistortion distortion;  // what the import removed
  std::string note;           // how a size that differs from the calibration's was read
};

struct ImportReport {
  std::filesystem::path output;
  std::vector<ImportedCamera> cameras;
  std::vector<int> frames;                 // output frame indices (0..n-1)
  std::vector<std::string> warnings;       // what was found and done about it
  double fps = 0;                          // of the output clock (source rate / step)
  double seconds = 0;
};

using ImportProgress = std::function<void(const std::string& line)>;

/// Imports a recording; progress gets a line per camera and every few seconds.
core::Result<ImportReport> import_recording(const ImportOptions& options, const ImportProgress& progress = {});

/// One camera's undistortion and resizing: for each output pixel, the source positions (several
/// per pixel when shrinking) whose bilinear samples are averaged.
class Undistorter {
 public:
  /// `source`: the calibrated camera at the source images' size; `out`: the pinhole camera wanted.
  Undistorter(const core::Camera& source, const LensDistortion& distortion, const core::Camera& out);
  core::ImageRGB8 apply(const core::ImageRGB8& source) const;
  int samples_per_pixel() const { return per_axis_ * per_axis_; }

 private:
  int width_, height_, src_width_, src_height_, per_axis_;
  std::vector<float> map_;  // [H, W, per_axis², 2]: source pixel coordinates (pixel centres at integers)
};

/// Moves a completed temporary folder to `output`: an existing `output` is an error unless
/// `overwrite`, and then replaced only once `tmp` is in place (it is restored if that fails).
core::Status move_folder_into_place(const std::filesystem::path& tmp, const std::filesystem::path& output, bool overwrite);

/// The temporary folder a tool writes `output` in: beside it, hidden, named for this process.
std::filesystem::path temporary_folder_for(const std::filesystem::path& output, const char* what);

/// Removes a folder tree when it goes out of scope, unless released (it was moved into place).
class TemporaryFolder {
 public:
  explicit TemporaryFolder(std::filesystem::path path) : path_(std::move(path)) {}
  TemporaryFolder(const TemporaryFolder&) = delete;
  TemporaryFolder& operator=(const TemporaryFolder&) = delete;
  ~TemporaryFolder() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  void release() { path_.clear(); }

 private:
  std::filesystem::path path_;
};

/// The pinhole camera of an image `scale` times the calibrated one's size (same optical centre and
/// pose; width and height rounded, the intrinsics scaled by the rounded ratios).
core::Camera scaled_camera(const core::Camera& camera, double scale);

/// Reads recording.json back (what the tracker and the fit start from): the cameras and frames.
struct RecordingCamera {
  std::string id;
  core::Camera camera;  // of the written images
  double scale = 1;     // their pixels per source pixel (reprojection errors are reported in source pixels)
};
struct Recording {
  std::filesystem::path dir;
  std::string name;
  std::string source;  // where the recording comes from and its licence (free text, may be empty)
  double fps = 0;
  std::vector<RecordingCamera> cameras;
  std::vector<int> frames;
  std::filesystem::path image_path(const std::string& camera, int frame) const;
  /// The tracker's segmentation of the person (scripts/track-recording.mjs).
  std::filesystem::path person_path(const std::string& camera, int frame) const;
};
core::Result<Recording> load_recording(const std::filesystem::path& dir);
/// The recording.json part alone (what load_recording parses, and the fuzz target).
core::Result<Recording> parse_recording_json(std::string_view text, const std::filesystem::path& dir);

}  // namespace splatcast::train
