// The subject's body from a triangulated recording (issue 24): the rest skeleton from robust bone
// lengths (the 22 body joints measured where landmarks are joints, the rest placed by proportion),
// and each frame's pose by inverse kinematics to the triangulated landmarks (mocap::LandmarkSolver:
// joint limits, hinged knees and elbows, One Euro smoothing over time), refined on the points and
// then on the views' 2D landmarks and smoothed over the take, with the fitted skeleton's
// reprojection error per camera — the figure that says whether the fit is the person.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "splatcast/core/eigen.h"
#include "splatcast/core/pose.h"
#include "splatcast/core/result.h"
#include "splatcast/train/capture.h"
#include "splatcast/train/multiview.h"

namespace splatcast::train {

/// A recording's world (calibrations are Z up: Qualisys, EasyMocap) turned into ours (+Y up):
/// (x, y, z) → (x, z, −y).
core::Mat3d z_up_to_y_up();
/// The left leg's length, hip to knee to ankle, of a rest skeleton ([J, 3] metres, J ≥ 8): the
/// measure a subject's skeleton is scaled by.
double leg_length(std::span<const float> joint_rest);
/// Moves a rest skeleton ([J, 3], J ≥ 12) up or down so that its lowest foot joint stands where the
/// built-in skeleton's does, scaled by `scale`.
void stand_on_floor(std::span<float> joint_rest, double scale);
/// A camera of the file's world seen from ours: x_cam = R·x_file + t = (R·to_oursᵀ)·x_ours + t.
core::Camera camera_in_our_world(const core::Camera& camera, const core::Mat3d& to_ours);

struct BoneLength {
  std::string name;       // "upper arm", "thigh", … (left and right pooled)
  double median_m = 0;    // over every frame and side where both ends were triangulated
  double spread = 0;      // (90th − 10th percentile) / 2 / median: how much the tracking's bone wobbles
  size_t samples = 0;
  double template_m = 0;  // the built-in skeleton's
};

struct SubjectSkeleton {
  std::vector<float> joint_rest;  // [55, 3] metres, our rest frame (+Y up, floor at 0, facing +Z)
  std::vector<BoneLength> bones;
  double scale = 1;               // the proportional scale the joints not measured took
};

/// The subject's skeleton: the built-in one (`core::standard_rest_joints`) scaled to the measured
/// leg length, then its torso, shoulder and hip widths and the eight limb bones set to the medians.
/// `to_ours` turns the triangulation's world into ours. Fails when a bone was never measured.
core::Result<SubjectSkeleton> fit_skeleton(const Triangulation& triangulation, const core::Mat3d& to_ours);

struct FittedCamera {
  std::string camera;
  std::vector<double> errors;  // source pixels: the fitted body's landmarks against the tracked ones
  double median = 0, p90 = 0;
  // The same over the views the triangulation kept (those it dropped disagree with the others by
  // more than --max-error): comparable with the triangulated points' own median.
  std::vector<double> kept_errors;
  double median_kept = 0;
};

struct BodyFit {
  std::vector<core::PoseParams> poses;      // one per recording frame, in our world
  std::vector<FittedCamera> cameras;
  double median_distance_m = 0;             // fitted body landmarks to the triangulated points
  double median_jitter_m = 0;               // their second difference from frame to frame (median)
  size_t frames_without_body = 0;           // no hips triangulated: the pose held/eased
};

struct BodyFitOptions {
  bool smooth = true;          // One Euro on the triangulated landmarks over time
  double smooth_min_cutoff_hz = 1.0, smooth_beta = 8.0;
  bool joint_limits = true;
  /// Then each frame refined by Gauss–Newton on the 69 body parameters: the fitted landmarks'
  /// distances to the triangulated points, with a pull of `refine_prior` (per radian or metre)
  /// towards the solver's pose for what the points leave free (the forearm's twist, the spine's share).
  bool refine = true;
  double refine_prior = 0.03;
  int refine_iterations = 6;
  /// Then each frame refined in the views: Levenberg–Marquardt on the 69 parameters against the
  /// cameras' tracked 2D landmarks (visibility ≥ `views_min_visibility`, weighted by it), the
  /// reprojection error in source pixels with a Huber kernel at `views_huber_px` (a view the
  /// tracker got wrong pulls linearly), and a pull of `views_prior_px` per radian or metre towards
  /// the pose before it. The triangulated points weigh depth like the image plane and drop views;
  /// the views are what the fit is judged on.
  bool refine_views = true;
  double views_prior_px = 10;
  double views_huber_px = 10;
  float views_min_visibility = 0.5f;
  bool views_kept_only = true;  // only the views the triangulation kept for that landmark
  /// Then, over time: the poses smoothed over `temporal_sigma_frames` (a Gaussian, zero phase;
  /// rotations as quaternions; 0: not smoothed) and, with `temporal_prior_px` > 0, every frame
  /// refined again in its views pulled towards its smoothed pose by that much per radian or metre.
  /// On the demo σ = 1 cuts the fitted landmarks' frame-to-frame jitter by three quarters for about
  /// half a pixel of reprojection.
  double temporal_sigma_frames = 1.0;
  double temporal_prior_px = 0;
  int views_iterations = 8;
};

/// Each frame's pose by the landmark solver on the subject's skeleton; `fps` for the smoothing.
BodyFit fit_poses(const Recording& recording, const std::vector<CameraTrack>& tracks, const Triangulation& triangulation,
                  const SubjectSkeleton& skeleton, const core::Mat3d& to_ours, double fps, const BodyFitOptions& options = {});

/// One frame of every camera side by side, each shrunk to `height` pixels: the recording's image,
/// the tracker's body landmarks (green) and the fitted skeleton's bones projected into it (red).
core::Status draw_fit(const Recording& recording, const std::vector<CameraTrack>& tracks, const BodyFit& fit, const SubjectSkeleton& skeleton,
                      const core::Mat3d& to_ours, int frame, int height, const std::filesystem::path& out_png);

struct FittedCaptureOptions {
  std::filesystem::path output;
  bool overwrite = false;
  double scale = 1;                        // of the recording's images
  std::vector<std::string> held_out_cameras;
  int held_out_frames = 0;                 // the last N frames
  double mask_margin = 0.15;               // of the fitted body's box, around it
  // Multi-view agreement of the masks (a visual hull): voxels of the fitted body's 3D box, grown by
  // `hull_margin_m`, that every view seeing them but `hull_misses` has inside its mask; each
  // view's mask keeps only the pixels near the hull's projection. Someone else inside a view's box
  // stands at another depth and falls outside the other views' masks there.
  bool hull = true;
  double hull_voxel_m = 0.02, hull_margin_m = 0.25;
  int hull_misses = 1;
};

struct FittedCapture {
  Capture capture;
  std::vector<double> hull_removed;  // per camera: the share of the person mask (inside the box) the hull cut away
};

/// Writes the capture the trainer reads (DESIGN §8, version 2): the recording's cameras in our
/// world, each frame's fitted pose, the subject's skeleton, and per camera and frame the image
/// composited on white by its mask and the mask — MediaPipe's segmentation of the tracked person
/// (person/<camera>/<frame>.png), cleared outside the fitted body's projected box grown by
/// `mask_margin` and cut to the multi-view hull (someone else in the picture does not enter it).
/// Temporary folder, then renamed.
core::Result<FittedCapture> write_fitted_capture(const Recording& recording, const BodyFit& fit, const SubjectSkeleton& skeleton, const core::Mat3d& to_ours,
                                           const FittedCaptureOptions& options);

}  // namespace splatcast::train
