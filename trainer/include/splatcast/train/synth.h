// The synthetic multi-view capture (no public one can be shipped): a procedurally clothed human
// whose appearance depends non-linearly on the pose, rendered from calibrated cameras around it
// and one from above, over motions from real BVH files and procedural ones.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "splatcast/core/result.h"

namespace splatcast::train {

struct SynthOptions {
  int width = 96, height = 128;     // per camera
  int ring_cameras = 8;             // around the subject at ~10° elevation (plus one from above)
  int held_out_cameras = 2;         // extra ring cameras between the training ones
  int frames = 300;                 // training frames
  int held_out_frames = 60;         // frames of a motion never trained on
  uint32_t gaussians = 120000;      // the ground truth's density (denser than what is trained)
  uint64_t seed = 11;
  std::filesystem::path shared_data;  // BVH files (walk_120fps, mixamo_rig, mocapbank_clip); empty: procedural only
};

/// Writes capture.json, images/ and masks/ into `dir`. The ground truth is a dense Gaussian body
/// posed by plain LBS and shaded per frame by a model outside the trained family: a directional
/// light on each Gaussian's posed normal, fold shadows that grow smoothly with the bend of
/// elbows, knees, hips and shoulders, wrinkle stripes that appear past a bend, and shirt stripes
/// that slide with the arms' elevation.
core::Status make_synthetic_capture(const std::filesystem::path& dir, const SynthOptions& options,
                                    const std::function<void(const std::string&)>& progress = {});

}  // namespace splatcast::train
