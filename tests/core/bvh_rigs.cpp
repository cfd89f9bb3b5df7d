// Rig construction: rest rotations per joint, source-world conjugation, Euler channels.
#include "core/bvh_rigs.h"

#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <map>

#include "splatcast/core/eigen.h"
#include "splatcast/core/skeleton.h"

namespace splatcast::test {
namespace {

using core::Mat3d;
using core::Vec3d;

constexpr double kPi = 3.14159265358979323846;
constexpr int kChild[22] = {3, 4, 5, 6, 7, 8, 9, 10, 11, 12, -1, -1, 15, 16, 17, -1, 18, 19, 20, 21, -1, -1};

const char* const kMixamo[22] = {"Hips",      "LeftUpLeg", "RightUpLeg",  "Spine",      "LeftLeg",     "RightLeg",
                                 "Spine1",    "LeftFoot",  "RightFoot",   "Spine2",     "LeftToeBase", "RightToeBase",
                                 "Neck",      "LeftShoulder", "RightShoulder", "Head",  "LeftArm",     "RightArm",
                                 "LeftForeArm", "RightForeArm", "LeftHand", "RightHand"};
const char* const kUnity[22] = {"Hips",       "UpperLeg_L", "UpperLeg_R", "Spine",      "LowerLeg_L", "LowerLeg_R",
                                "Chest",      "Foot_L",     "Foot_R",     "UpperChest", "Toes_L",     "Toes_R",
                                "Neck",       "Shoulder_L", "Shoulder_R", "Head",       "UpperArm_L", "UpperArm_R",
                                "LowerArm_L", "LowerArm_R", "Hand_L",     "Hand_R"};
const char* const kUnreal[22] = {"pelvis",     "l_thigh",    "r_thigh",   "spine_01",  "l_calf",    "r_calf",
                                 "spine_02",   "l_foot",     "r_foot",    "spine_03",  "l_ball",    "r_ball",
                                 "neck_01",    "l_clavicle", "r_clavicle", "head",     "l_upperarm", "r_upperarm",
                                 "l_forearm",  "r_forearm",  "l_hand",    "r_hand"};
const char* const kBlender[22] = {"Hips",       "Thigh.L",    "Thigh.R",  "Spine",     "Shin.L",  "Shin.R",
                                  "Spine.001",  "Foot.L",     "Foot.R",   "Spine.002", "Toe.L",   "Toe.R",
                                  "Neck",       "Shoulder.L", "Shoulder.R", "Head",    "UpperArm.L", "UpperArm.R",
                                  "Forearm.L",  "Forearm.R",  "Hand.L",   "Hand.R"};

const char* name_of(RigNaming naming, int j) {
  switch (naming) {
    case RigNaming::kMixamo: return kMixamo[j];
    case RigNaming::kUnity: return kUnity[j];
    case RigNaming::kUnreal: return kUnreal[j];
    case RigNaming::kBlender: return kBlender[j];
  }
  return "?";
}

Mat3d axis_rotation(char axis, double radians) {
  const Vec3d a = axis == 'X' ? Vec3d::UnitX() : axis == 'Y' ? Vec3d::UnitY() : Vec3d::UnitZ();
  return Eigen::AngleAxisd(radians, a).toRotationMatrix();
}

// R = R_a(x) R_b(y) R_c(z) for order "abc": the angles, in degrees.
Vec3d euler_degrees(const Mat3d& r, const std::string& order) {
  auto index = [](char c) { return c == 'X' ? 0 : c == 'Y' ? 1 : 2; };
  const Vec3d e = r.eulerAngles(index(order[0]), index(order[1]), index(order[2]));
  return e * (180.0 / kPi);
}

}  // namespace

std::vector<RigVariant> rig_variants() {
  std::vector<RigVariant> v;
  v.push_back({"mixamo-prefix_T-pose_Y-up_cm", RigNaming::kMixamo, "mixamorig:", false, 100.0, RigTrajectory::kNone,
               RigRest::kTPose, 0, "ZXY"});
  v.push_back({"LeftUpLeg_trajectory-heading_A-pose_cm", RigNaming::kMixamo, "", false, 100.0, RigTrajectory::kWithHeading,
               RigRest::kAPose, 0, "ZYX"});
  v.push_back({"UpperLeg_L_A-pose_Z-up_m", RigNaming::kUnity, "", true, 1.0, RigTrajectory::kNone, RigRest::kAPose, 0, "XYZ"});
  v.push_back({"joint-prefix_UpperLeg_L_trajectory-position-only_tilted-pelvis_m", RigNaming::kUnity, "joint_", false, 1.0,
               RigTrajectory::kPositionOnly, RigRest::kTPose, 20, "ZXY"});
  v.push_back({"l_thigh_arms-down-bent_trajectory-heading_Z-up_cm", RigNaming::kUnreal, "", true, 100.0,
               RigTrajectory::kWithHeading, RigRest::kArmsDownBent, 0, "YXZ"});
  v.push_back({"Thigh.L_arms-down-bent_tilted-pelvis_Z-up_m", RigNaming::kBlender, "", true, 1.0, RigTrajectory::kNone,
               RigRest::kArmsDownBent, 15, "ZXY"});
  v.push_back({"lying-rest_legs-along-X_trajectory-heading_6-channels_cm", RigNaming::kMixamo, "", false, 100.0,
               RigTrajectory::kWithHeading, RigRest::kTPose, 0, "ZXY", true, true});
  return v;
}

core::PoseSequence known_motion() {
  core::PoseSequence out;
  out.fps = 30.0;
  out.source = "known motion";
  auto walk = core::procedural_motion("walk", 2.0, 30.0);
  auto wave = core::procedural_motion("wave", 2.0, 30.0);
  std::vector<core::PoseParams> frames = walk->frames;
  frames.insert(frames.end(), wave->frames.begin(), wave->frames.end());
  for (size_t f = 0; f < frames.size(); ++f) {
    core::PoseParams p = frames[f];
    // Travel along a curve and turn with it, so the root path and the heading both matter.
    const double t = static_cast<double>(f) / out.fps;
    const double heading = 0.8 * std::sin(0.9 * t);
    const Mat3d orient = axis_rotation('Y', heading) * core::rodrigues(Vec3d(p[3], p[4], p[5]));
    const Vec3d aa = core::axis_angle_from_matrix(orient);
    for (int a = 0; a < 3; ++a) p[static_cast<size_t>(3 + a)] = static_cast<float>(aa[a]);
    p[0] = static_cast<float>(1.2 * std::sin(0.7 * t));
    p[2] = static_cast<float>(0.9 * t);
    out.frames.push_back(p);
  }
  return out;
}

BuiltRig build_rig(const RigVariant& v, const core::PoseSequence& motion, std::span<const float> target_rest) {
  auto joint = [&](int j) {
    return Vec3d(target_rest[static_cast<size_t>(3 * j)], target_rest[static_cast<size_t>(3 * j + 1)],
                 target_rest[static_cast<size_t>(3 * j + 2)]);
  };
  const auto& parents = core::kSmplxParents;
  // The source world: Y-up as ours, or Z-up (ours turned +90° about X: +Y becomes +Z).
  const Mat3d world = v.z_up ? axis_rotation('X', kPi / 2) : Mat3d::Identity();
  const double units = v.units_per_metre;

  // Rest rotations R_j (in our frame): each bone's rest direction is its parent's unless the rest
  // pose says otherwise, reached by the minimal arc from ours (a bone's own orientation).
  std::map<int, Vec3d> direction;  // desired rest direction of the bone j → child
  const double drop = v.rest == RigRest::kAPose ? 45.0 : v.rest == RigRest::kArmsDownBent ? 80.0 : 0.0;
  if (drop > 0) {
    const double a = drop * kPi / 180.0;
    direction[16] = Vec3d(std::cos(a), -std::sin(a), 0.0);   // left upper arm, down and out
    direction[17] = Vec3d(-std::cos(a), -std::sin(a), 0.0);
  }
  if (v.rest == RigRest::kArmsDownBent) {
    direction[18] = Vec3d(0.15, -0.55, 0.82).normalized();   // forearms bent forward
    direction[19] = Vec3d(-0.15, -0.55, 0.82).normalized();
  }
  std::array<Mat3d, 22> rest_rotation;
  // A lying rest: up the body becomes +X (−90° about Z).
  const Mat3d lie = v.lying_rest ? axis_rotation('Z', -kPi / 2) : Mat3d::Identity();
  for (int j = 0; j < 22; ++j) {
    const int parent = parents[static_cast<size_t>(j)];
    const Mat3d inherited = parent < 0 ? Mat3d::Identity() : rest_rotation[static_cast<size_t>(parent)];
    const int child = kChild[j];
    if (j == 0) {
      rest_rotation[0] = lie * axis_rotation('X', v.pelvis_tilt_degrees * kPi / 180.0);  // tilted forward
    } else if (parent == 0 && v.lying_rest) {
      // The spine turned onto +X; the legs, pointing down, onto +X as well. Their children follow.
      const Vec3d bone = (joint(child) - joint(j)).normalized();
      const Mat3d onto = j == 3 ? lie : Mat3d(lie * axis_rotation('Z', kPi));
      rest_rotation[static_cast<size_t>(j)] = Eigen::Quaterniond::FromTwoVectors(bone, onto * bone).toRotationMatrix();
    } else if (parent == 0) {
      rest_rotation[static_cast<size_t>(j)] = Mat3d::Identity();  // only the pelvis leans: legs and spine stand upright
    } else if (j == 9 || child < 0) {
      rest_rotation[static_cast<size_t>(j)] = inherited;  // the chest keeps its parent's frame; leaves too
    } else {
      const Vec3d bone = (joint(child) - joint(j)).normalized();
      const Vec3d want = direction.count(j) ? direction[j] : Vec3d((inherited * bone).normalized());
      rest_rotation[static_cast<size_t>(j)] = Eigen::Quaterniond::FromTwoVectors(bone, want).toRotationMatrix();
    }
  }
  auto name = [&](int j) { return v.prefix + name_of(v.naming, j); };
  auto fmt3 = [](const Vec3d& x) { return fmt::format("{:.6f} {:.6f} {:.6f}", x.x(), x.y(), x.z()); };
  const std::string rot_channels =
      fmt::format("{}rotation {}rotation {}rotation", v.rotation_order[0], v.rotation_order[1], v.rotation_order[2]);
  // Offsets in the source world and units: the child's rest offset turned by its parent's rest rotation.
  auto offset = [&](int j) {
    const int parent = parents[static_cast<size_t>(j)];
    return Vec3d(units * (world * (rest_rotation[static_cast<size_t>(parent)] * (joint(j) - joint(parent)))));
  };
  std::string text = "HIERARCHY\n";
  std::string indent;
  const bool trajectory = v.trajectory != RigTrajectory::kNone;
  if (trajectory) {
    text += "ROOT Trajectory\n{\n  OFFSET 0.000000 0.000000 0.000000\n";
    text += v.trajectory == RigTrajectory::kWithHeading ? "  CHANNELS 6 Xposition Yposition Zposition " + rot_channels + "\n"
                                                         : "  CHANNELS 3 Xposition Yposition Zposition\n";
    indent = "  ";
  }
  // The joints, depth first in SMPL-X order of children.
  std::function<void(int, const std::string&)> write = [&](int j, const std::string& in) {
    const bool root_like = j == 0;
    text += in + (root_like && !trajectory ? "ROOT " : "JOINT ") + name(j) + "\n" + in + "{\n";
    const Vec3d off = j == 0 ? (trajectory ? Vec3d(units * (world * Vec3d(0, joint(0).y(), 0))) : Vec3d::Zero()) : offset(j);
    text += in + "  OFFSET " + fmt3(off) + "\n";
    text += in + (root_like || v.six_channels ? "  CHANNELS 6 Xposition Yposition Zposition " : "  CHANNELS 3 ") + rot_channels + "\n";
    bool leaf = true;
    for (int c = 1; c < 22; ++c) {
      if (parents[static_cast<size_t>(c)] == j) {
        write(c, in + "  ");
        leaf = false;
      }
    }
    if (leaf) {
      const Vec3d tip = j == 15 ? Vec3d(0, 0.2, 0) : j >= 20 ? Vec3d(j == 20 ? 0.08 : -0.08, 0, 0) : Vec3d(0, 0, 0.08);
      text += in + "  End Site\n" + in + "  {\n" + in + "    OFFSET " + fmt3(units * (world * (rest_rotation[static_cast<size_t>(j)] * tip))) +
              "\n" + in + "  }\n";
    }
    text += in + "}\n";
  };
  write(0, indent);
  if (trajectory) text += "}\n";

  text += fmt::format("MOTION\nFrames: {}\nFrame Time: {:.9f}\n", motion.frames.size(), 1.0 / motion.fps);
  BuiltRig rig;
  rig.expected.fps = motion.fps;
  const Vec3d first_root(motion.frames[0][0], 0, motion.frames[0][2]);
  for (const core::PoseParams& p : motion.frames) {
    // Our global rotations, then the source's: G_s = G_t R_restᵀ, in the source world.
    std::array<Mat3d, 22> gt, gs;
    for (int j = 0; j < 22; ++j) {
      const size_t base = j == 0 ? core::kGlobalOrient : static_cast<size_t>(core::kBodyPose + 3 * (j - 1));
      const Mat3d local = core::rodrigues(Vec3d(p[base], p[base + 1], p[base + 2]));
      const int parent = parents[static_cast<size_t>(j)];
      gt[static_cast<size_t>(j)] = parent < 0 ? local : Mat3d(gt[static_cast<size_t>(parent)] * local);
      gs[static_cast<size_t>(j)] = world * gt[static_cast<size_t>(j)] * rest_rotation[static_cast<size_t>(j)].transpose() * world.transpose();
    }
    const Vec3d pelvis = units * (world * (Vec3d(p[0], p[1], p[2]) + joint(0)));
    std::string line;
    Mat3d above = Mat3d::Identity();
    Vec3d above_position = Vec3d::Zero();
    if (trajectory) {
      // The ground point under the pelvis, turned with the body's heading (or not at all).
      const Vec3d forward = gt[0] * Vec3d::UnitZ();
      const double heading = std::atan2(forward.x(), forward.z());
      above = v.trajectory == RigTrajectory::kWithHeading ? Mat3d(world * axis_rotation('Y', heading) * world.transpose())
                                                          : Mat3d::Identity();
      above_position = units * (world * Vec3d(p[0] + joint(0).x(), 0, p[2] + joint(0).z()));
      line += fmt3(above_position) + " ";
      if (v.trajectory == RigTrajectory::kWithHeading) line += fmt3(euler_degrees(above, v.rotation_order)) + " ";
    }
    // The pelvis: its translation in its parent's frame, and its local rotation.
    line += fmt3(above.transpose() * (pelvis - above_position)) + " " + fmt3(euler_degrees(above.transpose() * gs[0], v.rotation_order));
    std::function<void(int)> rotations = [&](int j) {
      for (int c = 1; c < 22; ++c) {
        if (parents[static_cast<size_t>(c)] != j) continue;
        line += " ";
        if (v.six_channels) line += fmt3(offset(c)) + " ";  // the position channels hold the offset
        line += fmt3(euler_degrees(gs[static_cast<size_t>(j)].transpose() * gs[static_cast<size_t>(c)], v.rotation_order));
        rotations(c);
      }
    };
    rotations(0);
    text += line + "\n";
    core::PoseParams expected = p;
    expected[0] = static_cast<float>(p[0] - first_root.x());
    expected[2] = static_cast<float>(p[2] - first_root.z());
    rig.expected.frames.push_back(expected);
  }
  rig.bvh = std::move(text);
  return rig;
}

}  // namespace splatcast::test
