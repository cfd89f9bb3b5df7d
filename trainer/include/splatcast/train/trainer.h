// Training (DESIGN.md §8): model initialisation on the template, stage 1 with the corrective
// constraint, variance pruning, stage 2, f16 export; evaluation on held-out cameras and poses.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <span>
#include <string>

#include "splatcast/core/model_data.h"
#include "splatcast/core/pose_track.h"
#include "splatcast/core/result.h"
#include "splatcast/train/capture.h"
#include "splatcast/train/diff_decoder.h"

namespace splatcast::train {

struct TrainOptions {
  // Model (the template is the demo avatar's body; its colours and correctives are not used).
  uint32_t gaussians = 20000, components = 256, features = 16, hidden = 32, nodes = 2000;
  // Optimisation.
  int stage1_iterations = 6000, stage2_iterations = 2000;
  uint32_t keep = 2000;             // kept blendshape rows per attribute after pruning; 0 = no pruning
  double lambda_ssim = 0.2;
  // Each component's MLP sees only the body-pose angles of the joints its Gaussians are skinned to
  // (hand and face joints count as their wrist, neck or head ancestor) and of their parents and
  // children; the other columns of its W0 stay zero. The file format is unchanged (W0 is stored
  // dense). The default since issue 24 (it gained 1.5 dB on held-out poses of the studio capture);
  // off (`--global-pose`): every component sees the whole 63-D pose, as DESIGN §4 first had it.
  bool local_pose = true;
  // No pose-dependent correctives (`--rigid`, the baseline of issue 24): every W0 entry is held at
  // zero, so the MLP features, the blendshapes and the node correctives are the same in every pose —
  // the rigid skinned Gaussians on a learned canonical shape. The file format is unchanged.
  bool rigid = false;
  // With a capture skeleton (a real subject): the template's eight limbs made as thick as the
  // masks show them (measure_girths, scale_girths). Off: girth scaled with the body only.
  bool girths_from_masks = true;
  // Pose refinement: each training frame's fitted pose gets a learned correction (root translation,
  // global orientation, the 21 body joints), optimised with the model through the skinning, never
  // through the MLPs' pose input; per frame bounded (max_pose_rotation per joint, max_pose_translation)
  // and zero in the mean over the frames (the correction fixes each frame's misfit; the body's mean
  // pose stays the fit's, so held-out frames, posed by the fit alone, match the canonical shape).
  // kAuto: on for captures with a subject skeleton (fitted poses), off for synthetic ones (exact).
  enum class Refine { kAuto, kOn, kOff };
  Refine refine_poses = Refine::kAuto;
  // The background behind each training view: a random colour per iteration, the target
  // recomposited over it from the capture's soft mask (target = image + (1 − α)(colour − the
  // capture's background)), or always the capture's background. A fixed background lets Gaussians
  // of that colour stand in for it at the silhouettes of the training views — from a camera the
  // model never saw they are streaks across the body; a random one makes the model cover exactly
  // what the masks cover. kAuto: random for captures with a subject skeleton (real recordings,
  // whose few views this matters for), fixed for synthetic ones (every earlier figure stands).
  enum class Background { kAuto, kRandom, kFixed };
  Background background = Background::kAuto;
  double refine_from = 0.2;          // fraction of stage 1 before the poses move (the shape forms first)
  double lr_pose_rotation = 1e-2;    // radians per update of a frame
  double lr_pose_translation = 3e-3;  // metres per update of a frame
  double max_pose_rotation = 0.15;   // radians, per joint
  double max_pose_translation = 0.05;  // metres
  double lambda_corrective = 1.0;   // weight of 0.02‖δq‖₁ + ‖δlog_s‖₁ + 0.002‖δc‖₁ (mean over Gaussians), stage 1
  double lambda_scale = 0.01;       // penalty on scales above max_scale
  double max_scale = 0.05;          // metres
  double lr_position = 1.5e-4, lr_rotation = 1e-3, lr_scale = 5e-3, lr_color = 5e-3, lr_opacity = 2e-2;
  double lr_mlp = 1e-3, lr_blendshape = 2e-3, lr_node = 2e-4;
  uint64_t seed = 3;
  // Files (empty: none).
  std::filesystem::path checkpoint;  // written every checkpoint_every iterations and at the end of each stage
  int checkpoint_every = 1000;
  bool resume = false;
  std::filesystem::path log_csv;
  std::filesystem::path plot_png;
  int log_every = 50;
  bool progress_bar = true;
};

/// Presets: "tiny" (tests), "small" (trains here on 2 cores in well under 30 minutes), "medium"
/// (60K Gaussians, 256 components, 5K nodes, K = 6K, 9,000 + 3,000 iterations: about 40 minutes
/// on the studio capture at 256x342 here) and "paper" (200K Gaussians, 256 components, 10K nodes,
/// K = 20K).
core::Result<TrainOptions> preset(const std::string& name);

/// The local-pose mask: [G, 73], 1 where component g's W0 may be non-zero (TrainOptions::local_pose);
/// the 10 expression columns are always 1.
std::vector<uint8_t> local_pose_mask(const core::ModelData& model);

/// An image composited over `from` through a soft mask (`alpha`, 255 = subject, one byte a pixel)
/// recomposited over `to`: rgb += (1 − α)(to − from), in place, rgb in [0, 1], three floats a pixel.
/// Exact where the image was composited with the same α (the importers write both).
void recomposite(std::span<const uint8_t> alpha, const std::array<float, 3>& from, const std::array<float, 3>& to, std::vector<float>& rgb);

/// The model training starts from: the template's Gaussians, components, nodes and skinning;
/// grey colours, zero blendshapes (every Gaussian kept), small random MLPs. With a subject's
/// `joint_rest` ([55, 3]; a capture's skeleton) the template is moved onto it (retarget_template)
/// and the model carries it.
core::Result<Params> initial_params(const TrainOptions& options, std::span<const float> joint_rest = {});

/// Moves a template built on one rest skeleton onto another: each Gaussian follows the joints it
/// is skinned to (weighted), stretched along each limb bone by the ratio of the bones' lengths and
/// scaled with the body elsewhere; its size scales with the body.
void retarget_template(core::ModelData& model, std::span<const float> joint_rest);

/// One limb's thickness: the subject's silhouette width across the bone's middle in the capture's
/// masks (a roughly round limb shows its diameter from any side), against the template's.
struct LimbGirth {
  int joint = 0;              // the bone's parent joint (16/17 upper arms, 18/19 forearms, 1/2 thighs, 4/5 shins)
  std::string name;
  double subject_m = 0;       // the 30th percentile over views and frames (what still merged with another part only widens it)
  double template_m = 0;      // the template's: twice the 80th percentile of its Gaussians' distances from the bone
  size_t samples = 0;         // views where the bone is seen side-on (at least 60 % of its length), its middle is in the
                              // mask and the run across it crosses no other bone (not an arm against the torso)
  double factor() const { return samples && template_m > 0 ? subject_m / template_m : 1.0; }
};

/// The eight limbs' girths of `model` (a template on the capture's skeleton) against the capture's
/// masks, over its training cameras and every `frame_stride`-th training frame.
core::Result<std::vector<LimbGirth>> measure_girths(const Capture& capture, const core::ModelData& model, int frame_stride = 4);

/// Scales each limb's Gaussians radially about its bone by its factor (clamped to [0.7, 1.5]),
/// blended by their skinning weights, so joints stay continuous; sizes follow.
void scale_girths(core::ModelData& model, const std::vector<LimbGirth>& girths);

struct TrainResult {
  core::ModelData model;     // f32, ready to export (opacity filled in)
  double seconds = 0;
  double final_loss = 0, final_psnr = 0;
  // With pose refinement: every frame of the capture's pose, the training frames' refined (the
  // held-out frames' as fitted), and the size of the corrections. Empty without.
  std::vector<core::PoseParams> refined_poses;
  double pose_rotation_median_deg = 0, pose_rotation_max_deg = 0;     // per joint and frame
  double pose_translation_median_mm = 0, pose_translation_max_mm = 0;  // the root, per frame
};

/// `capture` with its frames posed as `result` refined them (unchanged without refinement): what
/// the model was trained against, for evaluating it on the held-out cameras.
Capture with_refined_poses(const Capture& capture, const TrainResult& result);

/// The poses a model was trained on, for every frame of `capture`, as a pose track (`train
/// --poses-out`): the refined training frames, the rest as the capture has them.
core::PoseTrack refined_pose_track(const Capture& capture, const TrainResult& result);
/// `capture` with its training frames posed by such a track (the held-out frames keep their
/// poses); the error names the file when its frame count is not the capture's.
core::Result<Capture> with_poses_from(const Capture& capture, const std::filesystem::path& track);

/// Trains on `capture`'s training cameras and frames. `say` receives progress lines.
core::Result<TrainResult> train(const Capture& capture, const TrainOptions& options,
                                const std::function<void(const std::string&)>& say = {});

struct EvalResult {
  double psnr_heldout_camera = 0, ssim_heldout_camera = 0;
  double psnr_heldout_pose = 0, ssim_heldout_pose = 0;
  double psnr_subject_camera = 0, psnr_subject_pose = 0;  // over the mask's pixels only
  double ssim_subject_camera = 0, ssim_subject_pose = 0;  // the SSIM map's mean over the mask's pixels
  size_t views_camera = 0, views_pose = 0;
  size_t empty_views = 0;  // ground truth without the subject in view: not counted
  double decode_ms = 0;  // mean CPU-reference decode time of the model per frame
};

/// Renders the f16 model with the CPU reference decoder and rasterizer (what clients show) on the
/// held-out cameras (training frames, every `stride`-th) and the held-out frames (training
/// cameras), and writes side-by-side PNGs (ground truth | render | error × 4) into `out_dir` when
/// non-empty.
core::Result<EvalResult> evaluate(const Capture& capture, const std::filesystem::path& model_file, const std::filesystem::path& out_dir,
                                  int stride = 10);

}  // namespace splatcast::train
