// BVH motion capture: parsing (with limits and line numbers) and retargeting onto the 79 SMPL-X
// pose parameters by joint name, with rest-pose alignment of bone directions.
#pragma once

#include <array>
#include <optional>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "splatcast/core/eigen.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/result.h"

namespace splatcast::core {

enum class BvhChannel : uint8_t { kXpos, kYpos, kZpos, kXrot, kYrot, kZrot };

struct BvhJoint {
  std::string name;
  int parent = -1;
  std::array<double, 3> offset{};
  std::vector<BvhChannel> channels;
  size_t first_channel = 0;  // index of this joint's first value in a frame
  bool has_end_site = false;
  std::array<double, 3> end_site{};
};

struct BvhFile {
  std::vector<BvhJoint> joints;  // parents before children
  size_t channels_per_frame = 0;
  size_t frame_count = 0;
  double frame_time = 0;     // seconds
  std::vector<float> motion; // [frames, channels_per_frame], degrees and file units
};

struct BvhLimits {
  size_t max_joints = 1024;
  size_t max_depth = 128;
  size_t max_frames = 1'000'000;
  size_t max_values = 64u << 20;  // frames × channels
  uint64_t max_file_bytes = 512ull << 20;
};

Result<BvhFile> parse_bvh(std::string_view text, const BvhLimits& limits = {});
Result<BvhFile> read_bvh(const std::filesystem::path& path, const BvhLimits& limits = {});

/// How a retarget read the rig (for logs and the `splatcast bvh` report).
struct BvhRetargetReport {
  std::array<int, 22> source_of_joint{};  // SMPL-X joint 0..21 → BVH joint, -1 when unmapped
  double scale = 1.0;                     // target metres per source unit
  std::string facing;                     // how the source basis was turned onto +Y up, +Z forward
  std::string up_axis;                    // the source's up, e.g. "+Y" or "+Z"
  std::vector<int> above_pelvis;          // joints above the pelvis (a trajectory node), root first
  double arm_drop_degrees = 0;            // the rest upper arms' angle below horizontal (0: a T-pose)
  double pelvis_tilt_degrees = 0;         // the rest pelvis → spine direction's angle from up
  std::vector<std::string> warnings;      // what a user should look at: rest pose, unmapped joints, confidence
};

/// A source rig read once — how retarget_bvh reads a BVH's joints — then applied frame by frame to
/// local rotations and translations: live mocap (VMC) retargets this way, one frame as it comes.
class RigRetarget {
 public:
  /// `joints`: parents before children, their offsets the rest pose (every rotation zero);
  /// channels are not read. Refuses what retarget_bvh refuses.
  /// `world`: the source world's up and left (unit vectors, found from the motion), when the rest
  /// offsets do not give them (a rig whose rest pose lies down); else they come from the rest.
  struct World {
    Vec3d up, left;
  };
  static Result<RigRetarget> create(std::span<const BvhJoint> joints, std::span<const float> target_rest,
                                    BvhRetargetReport* report = nullptr, const std::optional<World>& world = std::nullopt);

  /// The source world's up as the rest pose gives it (the basis's second axis).
  Vec3d source_up() const { return w_.row(1).transpose(); }
  /// The BVH joint read as SMPL-X joint `smplx` (0..21), -1 when none.
  int source_of(int smplx) const { return src_[static_cast<size_t>(smplx)]; }

  /// One frame from each source joint's local rotation and its translation from its parent
  /// (the rest offset, or where a moving joint is). The first frame fixes the floor origin
  /// (x and z count from where it stood) and whether its heights are absolute.
  Result<PoseParams> pose(std::span<const Mat3d> local_rotation, std::span<const Vec3d> local_translation);

  /// Takes the floor origin of an earlier retarget of the same performer (a rig rebuilt when
  /// a live source reveals more joints), so the root does not jump.
  void continue_from(const RigRetarget& previous);

  size_t joint_count() const { return parent_.size(); }

 private:
  RigRetarget() = default;
  std::vector<int> parent_;
  std::array<int, 22> src_{};
  int pelvis_ = 0;
  Mat3d w_ = Mat3d::Identity();
  double scale_ = 1.0;
  std::array<Mat3d, 22> correction_{};
  double pelvis_height_ = 0;
  bool have_origin_ = false;
  bool absolute_height_ = true;
  Vec3d first_root_ = Vec3d::Zero();
  std::vector<Mat3d> global_;  // scratch of pose()
  std::vector<Vec3d> position_;
};

/// Retargets every frame onto a skeleton with rest joints `target_rest` ([55, 3], SMPL-X order).
/// The rig is read from its structure, not from a convention: the pelvis is the joint where
/// both legs and the spine branch (whatever its name, wherever it sits), the root translation
/// is the composed translation of every joint above and including it, up and forward come from
/// the skeleton (head above the feet, left from the legs' sides), snapped to the nearest axis,
/// and rest-pose differences (an A-pose, arms down, a tilted pelvis) are corrected per bone.
/// Where the motion disagrees with the rest pose about up (a rig whose zero-rotation rest lies
/// along a joint axis while its hierarchy and rotations stand it upright), the motion decides:
/// up from the feet to the head over the clip, left from the hips at the first frame.
/// Refuses a rig whose legs (both upper legs), head or spine cannot be found.
Result<PoseSequence> retarget_bvh(const BvhFile& bvh, std::span<const float> target_rest,
                                  BvhRetargetReport* report = nullptr);

}  // namespace splatcast::core
