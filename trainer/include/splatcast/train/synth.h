// The synthetic multi-view capture (no public one can be shipped): a procedurally clothed human
// whose appearance depends non-linearly on the pose, rendered from calibrated cameras around it
// and one from above, over motions from real BVH files and procedural ones.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "splatcast/core/result.h"

namespace splatcast::train {

/// How the ground truth is lit (see make_synthetic_capture).
enum class SynthLighting {
  kGlobal,  // a directional light on every Gaussian's posed normal: pose-dependent colour everywhere
  kStudio,  // ambient-dominated, with local effects only (occlusion, folds, sliding cloth, the face)
};

struct SynthOptions {
  SynthLighting lighting = SynthLighting::kGlobal;
  int width = 96, height = 128;     // per camera
  int ring_cameras = 8;             // around the subject at ~10° elevation (plus one from above)
  int ring_heights = 1;             // 2: a second ring of ring_cameras at ~35°, offset by half a step
  int held_out_cameras = 2;         // extra ring cameras between the training ones
  int frames = 300;                 // training frames
  int held_out_frames = 60;         // frames of a motion never trained on
  uint32_t gaussians = 120000;      // the ground truth's density (denser than what is trained)
  uint64_t seed = 11;
  std::filesystem::path shared_data;  // BVH files (walk_120fps, mixamo_rig, mocapbank_clip); empty: procedural only
};

/// Writes capture.json, images/ and masks/ into `dir`. The ground truth is a dense Gaussian body
/// posed by plain LBS and shaded per frame by a model outside the trained family.
/// kGlobal (the stress case): a directional light on each Gaussian's posed normal, fold shadows
/// that grow smoothly with the bend of elbows, knees, hips and shoulders, wrinkle stripes that
/// appear past a bend, and shirt stripes that slide with the arms' elevation.
/// kStudio (how clothed studio captures behave): soft ambient-dominated light; occlusion where
/// body parts meet (armpits with the arms down, the torso's sides, between the legs); folds only
/// near the bending joint; a shirt hem and sleeve cuffs whose stripes slide with the torso and
/// elbows; rigid parts that never change (shoes, hair, a belt buckle); and a face that follows the
/// expression (mouth, cheeks, brows), with expressions driven in every motion (held-out frames use
/// expressions never trained on).
core::Status make_synthetic_capture(const std::filesystem::path& dir, const SynthOptions& options,
                                    const std::function<void(const std::string&)>& progress = {});

/// The studio preset: kStudio, 256x342 images, two rings of 8 cameras and one above (17 training
/// views), 2 held-out cameras, 400 training and 60 held-out frames (the held-out wave at every 2nd frame).
SynthOptions studio_synth_options();

}  // namespace splatcast::train
