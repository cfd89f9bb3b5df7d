// Multi-view tracking of an imported recording (issue 24): the 2D body landmarks that
// scripts/track-recording.mjs found in each camera's frames (MediaPipe Pose's 33, in pixels of the
// recording's undistorted images, with a visibility each), triangulated across the cameras with
// each view weighted by its visibility and views that disagree with the others dropped by their
// reprojection error; and the cameras' frame offsets estimated from the tracked motion itself.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "splatcast/core/result.h"
#include "splatcast/train/import.h"

namespace splatcast::train {

inline constexpr int kTrackedLandmarks = 33;  // MediaPipe Pose's landmark set
inline constexpr size_t kMaxTriangulatedCameras = 32;
/// The body's landmarks (shoulders, elbows, wrists, hips, knees, ankles, heels, toes): what the
/// figures are over. The face and hand points ride along but are not judged (the demo subject's
/// face is blurred out).
inline constexpr std::array<int, 16> kBodyLandmarks = {11, 12, 13, 14, 15, 16, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32};

struct Landmark2D {
  float x = 0, y = 0;        // pixels, continuous (the image's left edge is x = 0)
  float visibility = 0;      // 0..1
};
using FrameLandmarks = std::array<Landmark2D, kTrackedLandmarks>;

struct CameraTrack {
  std::string camera;
  std::vector<std::optional<FrameLandmarks>> frames;  // one per recording frame; empty where no person was found
};

/// One camera's tracks/<camera>.json (untrusted: bounded, every number finite, points within
/// twice the image), checked to hold `frames` frames of a `width` x `height` camera.
core::Result<CameraTrack> parse_track_json(std::string_view text, const std::string& camera, size_t frames, int width, int height);
/// Every camera's track of a recording; errors name the file.
core::Result<std::vector<CameraTrack>> load_tracks(const Recording& recording);

struct TriangulationOptions {
  float min_visibility = 0.5f;  // a landmark less visible than this in a view is not used from it
  double max_error_px = 20;     // source pixels: a view further than this from the others' point is dropped
  int min_views = 2;
};

struct TriangulatedFrame {
  std::array<std::optional<std::array<double, 3>>, kTrackedLandmarks> points;  // world metres
  std::array<uint32_t, kTrackedLandmarks> views{};  // the cameras each point was made from (bit per camera)
};

struct CameraFit {
  std::string camera;
  std::vector<double> errors;  // source pixels, one per body landmark used from this camera
  size_t used = 0, dropped = 0;
  double median = 0, p90 = 0;
};

struct Triangulation {
  std::vector<TriangulatedFrame> frames;
  std::vector<CameraFit> cameras;
  size_t body_points = 0, body_points_missing = 0;  // body landmarks over all frames: triangulated / not
};

/// `shifts[c]`: camera c's frame k + shifts[c] is read as the clock's frame k (empty: none).
Triangulation triangulate(const Recording& recording, const std::vector<CameraTrack>& tracks, const TriangulationOptions& options = {},
                          const std::vector<int>& shifts = {});

/// Where a world point lands in a camera (pixels), or nothing behind it.
std::optional<std::array<double, 2>> project(const core::Camera& camera, const std::array<double, 3>& point);

/// MediaPipe reads a person seen from behind or side-on with left and right swapped now and then,
/// often the legs alone. For each camera and frame, the arms' and the legs' landmarks are swapped
/// side for side where that agrees far better (under 0.6 of the error, and the error as labelled
/// over 10 source pixels) with the points the other cameras triangulate. Two passes. Returns the
/// swaps made per camera (arms and legs counted apart).
std::vector<size_t> fix_left_right(const Recording& recording, std::vector<CameraTrack>& tracks, const TriangulationOptions& options = {});

struct OffsetEstimate {
  std::string camera;
  int best = 0;                    // frames: this camera's frame k + best shows the others' frame k
  double error_at_best = 0, error_at_zero = 0;  // median source pixels against the others' points
  size_t samples = 0;              // body landmarks compared at the best shift
};

/// Each camera's shift within ±range frames that brings its landmarks closest to the points the
/// other cameras triangulate (needs at least three cameras).
std::vector<OffsetEstimate> estimate_offsets(const Recording& recording, const std::vector<CameraTrack>& tracks, int range,
                                             const TriangulationOptions& options = {});

}  // namespace splatcast::train
