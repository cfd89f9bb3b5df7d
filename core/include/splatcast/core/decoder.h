// Decoder: the CPU reference of DESIGN.md §4 — MLPs, node and per-Gaussian correctives, FK, LBS.
#pragma once

#include <span>
#include <vector>

#include "splatcast/core/gaussian_cloud.h"
#include "splatcast/core/model.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/core/thread_pool.h"

namespace splatcast::core {

struct DecodeTimings {
  double features_ms = 0;   // component MLPs
  double nodes_ms = 0;      // node correctives
  double gaussians_ms = 0;  // per-Gaussian correctives, LBS and covariance
  double total_ms = 0;
};

class Decoder {
 public:
  /// `model` must outlive the decoder. `pool` nullptr decodes on the calling thread only.
  explicit Decoder(const Model& model, ThreadPool* pool = &ThreadPool::shared());

  /// Decodes one frame: `pose` must hold 79 values (validate it at the boundary). `out` is resized
  /// to N once and reused; nothing is allocated per frame after the first call.
  void decode(std::span<const float> pose, GaussianCloud& out, DecodeTimings* timings = nullptr);

  /// Runs only the component MLPs (step 1) for `pose`; the result is features().
  void compute_features(std::span<const float> pose) { decode_features(pose); }

  /// e of the last frame: [G, B].
  const std::vector<float>& features() const { return features_; }
  /// δx of the last frame: [Ns, 4] metres, canonical (x, y, z, 0: padded for one vector load).
  const std::vector<float>& node_offsets() const { return node_delta_; }
  /// A_j of the last frame.
  const std::vector<Affine34>& skin_transforms() const { return skin_; }

 private:
  void decode_features(std::span<const float> pose);
  void decode_nodes();
  void decode_gaussians(size_t begin, size_t end, GaussianCloud& out) const;

  const Model& model_;
  ThreadPool* pool_;
  std::vector<float> features_;    // [G, B]
  std::vector<float> node_delta_;  // [Ns, 4]
  std::vector<Affine34> skin_;     // [J]
};

}  // namespace splatcast::core
