// A VMC sender for tests: plays SMPL-X poses as the humanoid bones a VRM avatar in Unity would
// send (left-handed, local rotations, T-pose rest), encoded with oscpack like a real sender.
#pragma once

#include <osc/OscOutboundPacketStream.h>

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "splatcast/core/eigen.h"
#include "splatcast/core/pose.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/mocap/vmc.h"

namespace splatcast::test {

/// The humanoid bone standing for each SMPL-X body joint 0..21 (Unity HumanBodyBones names).
inline constexpr const char* kHumanoidOfJoint[22] = {
    "Hips",     "LeftUpperLeg", "RightUpperLeg", "Spine",        "LeftLowerLeg", "RightLowerLeg", "Chest",        "LeftFoot",
    "RightFoot", "UpperChest",  "LeftToes",      "RightToes",    "Neck",         "LeftShoulder",  "RightShoulder", "Head",
    "LeftUpperArm", "RightUpperArm", "LeftLowerArm", "RightLowerArm", "LeftHand", "RightHand"};

struct VmcSendOptions {
  double scale = 1.0;                  // the sender's avatar size relative to ours
  bool root = true;                    // send /VMC/Ext/Root/Pos
  double root_x = 0.25;                // where the root transform stands (Unity metres)
  bool mark_frames = true;             // /VMC/Ext/OK and /VMC/Ext/T after the bones
  uint64_t time_tag = 1;               // the bundle's OSC time tag (1: immediately)
  std::vector<int> skip_joints;        // SMPL-X joints whose bones this frame leaves out
  std::vector<std::pair<std::string, float>> blends;  // /VMC/Ext/Blend/Val, then Apply
};

/// One frame of `pose` as one OSC bundle.
inline std::vector<char> vmc_bundle(const core::PoseParams& pose, const VmcSendOptions& o = {}) {
  static const std::vector<float> rest = core::standard_rest_joints();
  auto joint = [&](int j) { return core::Vec3d(rest[3 * static_cast<size_t>(j)], rest[3 * static_cast<size_t>(j) + 1], rest[3 * static_cast<size_t>(j) + 2]); };
  std::vector<char> buffer(16384);
  osc::OutboundPacketStream p(buffer.data(), buffer.size());
  p << osc::BeginBundle(o.time_tag);
  if (o.root) {
    p << osc::BeginMessage("/VMC/Ext/Root/Pos") << "root" << static_cast<float>(o.root_x) << 0.0f << 0.0f << 0.0f << 0.0f << 0.0f
      << 1.0f << osc::EndMessage;
  }
  for (int j = 0; j < 22; ++j) {
    if (std::find(o.skip_joints.begin(), o.skip_joints.end(), j) != o.skip_joints.end()) continue;
    const int parent = core::kSmplxParents[static_cast<size_t>(j)];
    core::Vec3d local = parent < 0 ? core::Vec3d(joint(0) + core::Vec3d(pose[0], pose[1], pose[2])) : core::Vec3d(joint(j) - joint(parent));
    local *= o.scale;
    const size_t base = j == 0 ? core::kGlobalOrient : static_cast<size_t>(core::kBodyPose + 3 * (j - 1));
    const core::Quatd q(core::rodrigues(core::Vec3d(pose[base], pose[base + 1], pose[base + 2])));
    // Ours → Unity: mirror x; a rotation's quaternion (x, y, z, w) becomes (x, -y, -z, w).
    p << osc::BeginMessage("/VMC/Ext/Bone/Pos") << kHumanoidOfJoint[j] << static_cast<float>(-local.x())
      << static_cast<float>(local.y()) << static_cast<float>(local.z()) << static_cast<float>(q.x()) << static_cast<float>(-q.y())
      << static_cast<float>(-q.z()) << static_cast<float>(q.w()) << osc::EndMessage;
  }
  for (const auto& [name, value] : o.blends) p << osc::BeginMessage("/VMC/Ext/Blend/Val") << name.c_str() << value << osc::EndMessage;
  if (!o.blends.empty()) p << osc::BeginMessage("/VMC/Ext/Blend/Apply") << osc::EndMessage;
  if (o.mark_frames) {
    p << osc::BeginMessage("/VMC/Ext/OK") << 1 << osc::EndMessage;
    p << osc::BeginMessage("/VMC/Ext/T") << 1.0f << osc::EndMessage;
  }
  p << osc::EndBundle;
  buffer.resize(p.Size());
  return buffer;
}

/// An OSC time tag for µs since the Unix epoch.
inline uint64_t osc_time_tag(int64_t unix_us) {
  const auto seconds = static_cast<uint64_t>(unix_us / 1'000'000 + 2'208'988'800);
  const auto fraction = (static_cast<uint64_t>(unix_us % 1'000'000) << 32) / 1'000'000;
  return (seconds << 32) | fraction;
}

/// The largest per-joint rotation difference, degrees, between two poses (joints 0..21).
inline double max_joint_error_degrees(const core::PoseParams& a, const core::PoseParams& b) {
  double worst = 0;
  for (int j = 0; j < 22; ++j) {
    const size_t base = j == 0 ? core::kGlobalOrient : static_cast<size_t>(core::kBodyPose + 3 * (j - 1));
    const core::Mat3d ra = core::rodrigues(core::Vec3d(a[base], a[base + 1], a[base + 2]));
    const core::Mat3d rb = core::rodrigues(core::Vec3d(b[base], b[base + 1], b[base + 2]));
    worst = std::max(worst, core::axis_angle_from_matrix(ra.transpose() * rb).norm() * 180.0 / 3.14159265358979323846);
  }
  return worst;
}

}  // namespace splatcast::test
