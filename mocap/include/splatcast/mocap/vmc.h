// VMC protocol ingest: the OSC-over-UDP messages that VSeeFace, Virtual Motion Capture, XR Animator,
// Warudo and Rokoko's relays send, turned into the 79 SMPL-X pose parameters.
//
// The sender's humanoid (Unity: left-handed, +Y up, +Z forward, local bone rotations, rest = the
// T-pose of a normalised VRM) becomes a rig of the BVH retarget's kind — /VMC/Ext/Root/Pos above
// Hips, the body bones below with their first-seen local positions as rest offsets — and every
// frame goes through core::RigRetarget, the same rest-pose alignment a BVH file gets. Fingers,
// eyes and the jaw are not in the SMPL-X body pose and are ignored. Blendshapes reach the
// expression parameters through an ExpressionMap on /VMC/Ext/Blend/Apply.
//
// A frame ends at /VMC/Ext/OK or /VMC/Ext/T (every frame of a VMC sender carries them), else — for
// senders that never send them — at the end of a bundle that moved a bone, else after a quiet gap.
// Bad input is counted and logged once per kind, never thrown: malformed OSC, unknown addresses or
// bones, NaN or absurd values (the last value is held), a bone missing from a frame (held).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "splatcast/core/bvh.h"
#include "splatcast/core/pose.h"
#include "splatcast/core/result.h"

namespace splatcast::mocap {

/// One expression parameter a blendshape drives: expression[index] += weight × value.
struct ExpressionTarget {
  int index = 0;  // 0..9
  float weight = 1.0f;
};

/// Blendshape name (compared case-insensitively) → the expression parameters it drives.
struct ExpressionMap {
  std::map<std::string, std::vector<ExpressionTarget>, std::less<>> by_name;  // lower-case keys
};

/// The documented default (docs/vmc.md): VRM 0.x and 1.0 presets and the ARKit names that have a
/// counterpart among the first FLAME expression coefficients.
ExpressionMap default_expression_map();
/// {"version": 1, "map": {"A": {"0": 2.0}, "Blink": {"5": 1.5, "6": 0.5}}} — keys are blendshape
/// names, inner keys expression indices 0..9, values weights (finite, |w| <= 10).
core::Result<ExpressionMap> parse_expression_map(std::string_view json);
core::Result<ExpressionMap> read_expression_map(const std::filesystem::path& path);
std::string expression_map_json(const ExpressionMap& map);

struct VmcOptions {
  int max_bundle_depth = 8;                      // nested bundles deeper than this are malformed
  int64_t max_timetag_skew_us = 600'000'000;     // a time tag further than this from receipt is not trusted
  int64_t quiet_gap_us = 8'000;                  // frame end for senders with neither OK/T nor bundles
  size_t max_listed_names = 64;                  // distinct unknown names listed in the log, per kind
};

/// What the receiver saw, cumulative.
struct VmcCounters {
  uint64_t datagrams = 0;
  uint64_t bytes = 0;
  uint64_t malformed = 0;          // datagrams that are not OSC (or bundles nested too deep)
  uint64_t messages = 0;
  uint64_t unknown_addresses = 0;  // messages with an address we do not read
  uint64_t bad_arguments = 0;      // a known address with the wrong argument types or count
  uint64_t non_finite = 0;         // NaN, infinite or absurd values (the last value held)
  uint64_t unknown_bones = 0;
  uint64_t ignored_bones = 0;      // fingers, eyes, jaw
  uint64_t frames = 0;
  uint64_t frames_without_rig = 0; // frame ends before the legs, spine and head had arrived
  uint64_t retarget_errors = 0;
  uint64_t rig_builds = 0;
};

struct VmcFrame {
  core::PoseParams pose{};
  int64_t capture_time_us = 0;  // the bundle's time tag where it is absolute and plausible, else receipt
  bool from_time_tag = false;
};

class VmcReceiver {
 public:
  /// Receives each first-time problem ("malformed OSC packet: ...") once; default: spdlog::warn.
  using Warn = std::function<void(const std::string&)>;

  VmcReceiver(std::span<const float> target_rest, ExpressionMap expressions, VmcOptions options = {}, Warn warn = {});

  /// One UDP datagram as received at `receive_time_us` (µs since the Unix epoch).
  void feed(std::span<const std::byte> datagram, int64_t receive_time_us);
  /// The newest finished frame, once; a frame still being received is finished by a quiet gap
  /// of options.quiet_gap_us before `now_us` when the sender marks no frame ends.
  std::optional<VmcFrame> take_frame(int64_t now_us);

  const VmcCounters& counters() const { return counters_; }
  bool rig_ready() const { return rig_.has_value(); }
  /// The body bones received so far, Unity names, for logs.
  std::vector<std::string> bones_seen() const;

 private:
  struct Bone {
    bool seen = false;
    core::Vec3d rest = core::Vec3d::Zero();      // first local position, ours
    core::Vec3d position = core::Vec3d::Zero();  // latest local position, ours
    core::Mat3d rotation = core::Mat3d::Identity();
  };

  void handle_packet(const char* data, size_t size, int depth, int64_t capture_us, bool from_tag);
  void handle_message(const void* message);  // osc::ReceivedMessage
  void end_frame();
  void build_rig();
  void warn_once(const std::string& key, const std::string& text);
  void list_once(std::set<std::string, std::less<>>& listed, std::string_view name, const char* what);

  std::vector<float> target_rest_;
  ExpressionMap expressions_;
  VmcOptions options_;
  Warn warn_;
  VmcCounters counters_;
  std::set<std::string, std::less<>> warned_;
  std::set<std::string, std::less<>> unknown_addresses_, unknown_bones_, unmapped_blends_;

  std::vector<Bone> bones_;  // by humanoid index
  bool root_seen_ = false;
  core::Vec3d root_position_ = core::Vec3d::Zero();
  core::Mat3d root_rotation_ = core::Mat3d::Identity();
  std::map<std::string, float, std::less<>> blend_values_;  // lower-case names, since the last apply
  std::array<float, core::kNumExpression> expression_{};

  std::optional<core::RigRetarget> rig_;
  std::vector<int> rig_bone_;  // rig joint → humanoid index (-1: the root)
  bool rig_has_root_ = false;
  bool loaded_ = true;           // /VMC/Ext/OK's "loaded"; a new avatar resets the rig
  bool sender_marks_frames_ = false;
  bool dirty_ = false;
  bool in_bundle_moved_ = false;
  int64_t frame_capture_us_ = 0;
  bool frame_from_tag_ = false;
  int64_t last_feed_us_ = 0;
  int64_t current_capture_us_ = 0;
  bool current_from_tag_ = false;
  std::optional<VmcFrame> ready_;
};

/// Unity's humanoid body bones (HumanBodyBones names), parents before children; -1: none.
struct HumanoidBone {
  const char* name;
  int parent;
};
std::span<const HumanoidBone> humanoid_bones();

}  // namespace splatcast::mocap
