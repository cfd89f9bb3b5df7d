// Datasets people already have (issue 24): the EasyMocap / ZJU-MoCap layout straight to a capture,
// with no tracking — the dataset's own SMPL or SMPL-X fits give the poses, its masks the subject.
//
//   intri.yml, extri.yml            OpenCV FileStorage calibration (calibration.h)
//   images/<camera>/<frame>.jpg     (or .png)
//   mask/<camera>/<frame>.png       or mask_cihp/<camera>/<frame>.png: non-zero is the person (0/1,
//                                   0/255 or CIHP part labels; a JPEG mask is read as above 127)
//   output-smpl-3d/smpl/<frame>.json  (or smplx/, output/smpl, smpl/, params/ …): EasyMocap's
//                                   per-frame parameters, a list of people {"id", "Rh", "Th",
//                                   "poses", "shapes"} (or one object); Rh the axis-angle of the
//                                   body in the world, Th its translation, poses SMPL's 72 or
//                                   SMPL-X's 66+ values (the first 3 the global orientation, the
//                                   next 63 the body joints 1–21, which are SMPL-X's 1–21 too)
//   joints/<frame>.json             optional: the SMPL(-X) joints in the world, as "keypoints3d"
//                                   (EasyMocap's keypoints3d file: [{"id", "keypoints3d": [[x, y,
//                                   z(, c)], …]}]) with 22, 24, 55 or 127 rows; a params object
//                                   may carry them as "joints" too
//
// With the joints the subject's rest skeleton is measured from them (each bone in its parent's
// frame, median over frames) and the pelvis is placed where they say; without them the capture
// keeps the built-in skeleton and places the pelvis by SMPL's mean template (a few centimetres
// off for other body shapes), and says so. Formats in docs/capture-format.md, "EasyMocap".
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "splatcast/core/eigen.h"
#include "splatcast/core/result.h"
#include "splatcast/train/capture.h"

namespace splatcast::train {

/// One person's parameters in one frame (an EasyMocap params file holds a list of them).
struct SmplPerson {
  int id = 0;
  std::array<double, 3> rh{}, th{};   // axis-angle and translation of the body in the world
  std::vector<double> poses;           // ≥ 66: global orientation, then body joints 1..21
  std::vector<std::array<double, 3>> joints;  // the world joints when the file gives them (≥ 22), else empty
};

struct SmplLimits {
  size_t max_bytes = 4u << 20;
  size_t max_people = 64;
  size_t max_pose_values = 512;
  size_t max_joints = 256;
  double max_metres = 1000;
};

/// Parses one EasyMocap parameters file (a list of people, or one person object; each value a
/// flat list or a list of one list). Errors name `what` (the file), the person and the field.
core::Result<std::vector<SmplPerson>> parse_smpl_json(std::string_view text, const std::string& what, const SmplLimits& limits = {});
/// One keypoints3d/joints file: the people's joints ([{"id", "keypoints3d": [[x, y, z(, c)], …]}]).
core::Result<std::vector<SmplPerson>> parse_joints_json(std::string_view text, const std::string& what, const SmplLimits& limits = {});

/// SMPL's mean template pelvis, in SMPL's own frame (metres): where the pelvis is placed when a
/// dataset gives no joints.
inline constexpr std::array<double, 3> kSmplTemplatePelvis = {-0.0018, -0.2233, 0.0282};

struct EasyMocapOptions {
  std::filesystem::path dataset;      // the folder with intri.yml, extri.yml, images/, the masks and parameters
  std::filesystem::path params, masks, joints;  // override where they are (empty: the layout's defaults)
  std::filesystem::path output;       // the capture folder
  bool overwrite = false;
  double scale = 1.0;                 // the capture's images over the dataset's
  std::vector<std::string> cameras;   // a subset (empty: every calibrated camera with images)
  int first = 0, count = 0, step = 1; // frames, in name order (count 0: all from `first`)
  std::optional<int> person;          // the person's id (default: the lowest in the first frame)
  std::string up = "z";               // the dataset world's up axis: z (EasyMocap, ZJU-MoCap), y or -y
  std::vector<std::string> held_out_cameras;
  int held_out_frames = 0;            // the last N frames
  std::string name, source;           // the capture's name (default: the dataset folder's) and provenance
};

struct EasyMocapReport {
  std::filesystem::path output;
  size_t cameras = 0, frames = 0;
  bool measured_skeleton = false;     // the rest skeleton came from the dataset's joints
  double joint_error_mm = 0;          // median: the fitted joints (our FK) against the dataset's
  double upright = 0;                 // mean of the body's up axis along the world's up (1: standing)
  std::vector<std::string> warnings;
  double seconds = 0;
};

/// The world turned into ours (+Y up) for an `up` of "z", "y" or "-y".
core::Result<core::Mat3d> world_to_ours(const std::string& up);

/// Imports an EasyMocap / ZJU-MoCap dataset as a capture (version 2 with the measured skeleton,
/// else version 1): images undistorted, resized and composited on white by their masks. Written in
/// a temporary folder and renamed into place.
core::Result<EasyMocapReport> import_easymocap(const EasyMocapOptions& options, const std::function<void(const std::string&)>& progress = {});

}  // namespace splatcast::train
