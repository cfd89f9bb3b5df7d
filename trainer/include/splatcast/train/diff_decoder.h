// The trainer's differentiable decoder: DESIGN.md §4 on f32 parameters (a ModelData, with the
// opacity as a logit) and its backward — LBS, the covariance, the per-Gaussian correctives, the
// node correctives, the blendshapes and the component MLPs. Poses are inputs; their gradient
// through the skinning (not the MLPs) is there for the trainer's pose refinement.
#pragma once

#include <span>
#include <vector>

#include "splatcast/core/model_data.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/core/thread_pool.h"
#include "splatcast/train/diff_raster.h"

namespace splatcast::train {

/// What the trainer optimises: the model's f32 tensors plus opacity logits (o = sigmoid).
struct Params {
  core::ModelData model;            // opacity is ignored while training (see logit)
  std::vector<float> opacity_logit;  // [N]
  std::vector<uint32_t> row_rotation, row_scale, row_color;  // [N] kept row of Gaussian k, or kNoRow

  static constexpr uint32_t kNoRow = 0xffffffffu;
  void index_rows();  // fills the row maps from the kept index lists
};

/// A_k = Σ_m w_km A_joint(km) (DESIGN §4 step 5): Gaussian k's blended 3x4 skinning transform.
void blend_skinning(const core::ModelData& model, std::span<const core::Affine34> skin, size_t k, float out[12]);

/// Gradients, same shapes as Params' tensors.
/// One vector per trained tensor of the contract (contract.def's train=), in its order; `opacity`
/// holds dL/d(opacity logit).
struct Grads {
#define SPLATCAST_GRAD(name, group) std::vector<float> name;
  SPLATCAST_TRAINED_TENSORS(SPLATCAST_GRAD)
#undef SPLATCAST_GRAD
  void zero_like(const Params& p);
};

/// The f32 vector the trainer optimises for a trained tensor: the model's, or for opacity the logit.
inline std::vector<float>& trained(Params& p, std::vector<float>& model_tensor) {
  return &model_tensor == &p.model.opacity ? p.opacity_logit : model_tensor;
}
inline const std::vector<float>& trained(const Params& p, const std::vector<float>& model_tensor) {
  return &model_tensor == &p.model.opacity ? p.opacity_logit : model_tensor;
}

/// The per-Gaussian correctives of the last forward (for the stage-1 constraint and pruning).
struct Correctives {
  std::vector<float> dq, dlog_s, dc;  // [N, 4], [N, 3], [N, 3]
};

class DiffDecoder {
 public:
  explicit DiffDecoder(core::ThreadPool* pool = nullptr) : pool_(pool) {}

  /// Decodes `params` at `pose` into `cloud` and keeps the intermediates for backward.
  void forward(const Params& params, std::span<const float> pose, Cloud<float>& cloud);
  /// dL/dcloud → dL/dparams (added into `grad`), plus optional extra gradients on the
  /// correctives (`dcorr`, same layout as correctives(); empty spans skip). With `dskin` ([J, 12],
  /// zeroed by the caller) it also adds dL/dA_j, the gradient on each joint's skinning transform.
  void backward(const Params& params, const Cloud<float>& dcloud, Grads& grad, const Correctives* dcorr = nullptr,
                std::span<float> dskin = {});

  const Correctives& correctives() const { return corr_; }
  const std::vector<float>& features() const { return features_; }

 private:
  core::ThreadPool* pool_;
  std::vector<float> theta_;        // 73
  std::vector<float> pre_;          // [G, H] hidden pre-activations
  std::vector<float> features_;     // [G, B]
  std::vector<float> node_delta_;   // [Ns, 3]
  std::vector<core::Affine34> skin_;
  std::vector<float> blend_;        // [N, 12] A_k
  std::vector<float> x_;            // [N, 3] x' canonical
  std::vector<float> q_raw_;        // [N, 4] q̄ + δq
  std::vector<float> q_;            // [N, 4] normalised
  std::vector<float> log_s_;        // [N, 3]
  std::vector<float> c_raw_;        // [N, 3] c̄ + δc before the clamp
  Correctives corr_;
};

/// The pose parameters the trainer's refinement corrects: the root translation, the global
/// orientation and the 21 body joints (pose[0, 69)); the expression is not refined.
inline constexpr size_t kRefinedPoseParams = 69;

/// dL/dpose[0, 69) from dL/dA_j (`dskin`, [J, 12], as DiffDecoder::backward gives it), through
/// forward kinematics by central differences in double precision (138 evaluations of a 55-joint
/// chain: a fraction of a millisecond, against the hundreds an iteration costs). The path through
/// the MLPs' pose input is not included: a refined pose moves the body, not its correctives.
void pose_gradient(std::span<const float> pose, std::span<const int32_t> parents, std::span<const float> joint_rest,
                   std::span<const float> dskin, std::span<float, kRefinedPoseParams> dpose);

}  // namespace splatcast::train
