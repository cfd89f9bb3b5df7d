// BVH parsing and retargeting.
//
// Retargeting works on global joint rotations: with Gs_j the source joint's world rotation at a
// frame (rest = identity in BVH), W the rotation taking the source basis (left, up, forward) onto
// ours (+X, +Y, +Z), and C_j the rest correction that turns our rest bone direction onto the
// source's, the target's world rotation is Gt_j = W Gs_j Wᵀ C_j and its local rotation
// R_j = Gt_parent(j)ᵀ Gt_j. Unmapped joints keep their parent's world rotation (local identity).
#include "splatcast/core/bvh.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>

#include "splatcast/core/eigen.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/skeleton.h"

namespace splatcast::core {
namespace {

class Tokenizer {
 public:
  explicit Tokenizer(std::string_view text) : text_(text) {}

  // Next whitespace-separated token, or empty at the end.
  std::string_view next() {
    skip_space();
    const size_t start = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return text_.substr(start, pos_ - start);
  }
  std::string_view peek() {
    const size_t p = pos_, l = line_;
    auto t = next();
    pos_ = p, line_ = l;
    return t;
  }
  // The rest of the current line up to a '{' (joint names may hold spaces).
  std::string_view rest_of_line() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
    const size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r' && text_[pos_] != '{') ++pos_;
    auto s = text_.substr(start, pos_ - start);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
  }
  size_t line() const { return line_; }

 private:
  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string_view text_;
  size_t pos_ = 0;
  size_t line_ = 1;
};

bool to_double(std::string_view s, double& out) {
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(out);
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  }
  return true;
}

std::optional<BvhChannel> channel_of(std::string_view s) {
  static constexpr std::pair<const char*, BvhChannel> kNames[] = {
      {"Xposition", BvhChannel::kXpos}, {"Yposition", BvhChannel::kYpos}, {"Zposition", BvhChannel::kZpos},
      {"Xrotation", BvhChannel::kXrot}, {"Yrotation", BvhChannel::kYrot}, {"Zrotation", BvhChannel::kZrot}};
  for (const auto& [name, ch] : kNames) {
    if (iequals(s, name)) return ch;
  }
  return std::nullopt;
}

struct Parser {
  Tokenizer tok;
  const BvhLimits& limits;
  BvhFile out;

  Status expect(std::string_view word) {
    const size_t line = tok.line();
    const auto t = tok.next();
    if (!iequals(t, word)) {
      return make_error("bvh line {}: expected '{}', found '{}'", line, word, t.empty() ? "end of file" : t);
    }
    return ok_status();
  }

  Status read_offset(std::array<double, 3>& offset) {
    if (auto s = expect("OFFSET"); !s) return s;
    for (double& v : offset) {
      const size_t line = tok.line();
      const auto t = tok.next();
      if (!to_double(t, v)) return make_error("bvh line {}: OFFSET value '{}' is not a finite number", line, t);
    }
    return ok_status();
  }

  Status read_joint(int parent, size_t depth) {
    if (depth > limits.max_depth) return make_error("bvh line {}: hierarchy deeper than {}", tok.line(), limits.max_depth);
    if (out.joints.size() >= limits.max_joints) return make_error("bvh line {}: more than {} joints", tok.line(), limits.max_joints);
    BvhJoint j;
    j.parent = parent;
    j.name = std::string(tok.rest_of_line());
    if (j.name.empty()) return make_error("bvh line {}: joint without a name", tok.line());
    if (j.name.size() > 256) return make_error("bvh line {}: joint name longer than 256 bytes", tok.line());
    if (auto s = expect("{"); !s) return s;
    if (auto s = read_offset(j.offset); !s) return s;
    if (auto s = expect("CHANNELS"); !s) return s;
    const size_t line = tok.line();
    const auto count_tok = tok.next();
    double count = 0;
    if (!to_double(count_tok, count) || count < 0 || count > 6 || count != std::floor(count)) {
      return make_error("bvh line {}: CHANNELS count '{}' must be 0..6", line, count_tok);
    }
    for (int c = 0; c < static_cast<int>(count); ++c) {
      const auto t = tok.next();
      const auto ch = channel_of(t);
      if (!ch) return make_error("bvh line {}: unknown channel '{}' in joint '{}'", tok.line(), t, j.name);
      j.channels.push_back(*ch);
    }
    j.first_channel = out.channels_per_frame;
    out.channels_per_frame += j.channels.size();
    const int index = static_cast<int>(out.joints.size());
    out.joints.push_back(std::move(j));
    for (;;) {
      const size_t l = tok.line();
      const auto t = tok.next();
      if (t == "}") return ok_status();
      if (iequals(t, "JOINT")) {
        if (auto s = read_joint(index, depth + 1); !s) return s;
      } else if (iequals(t, "End")) {
        if (auto s = expect("Site"); !s) return s;
        if (auto s = expect("{"); !s) return s;
        std::array<double, 3> end{};
        if (auto s = read_offset(end); !s) return s;
        if (auto s = expect("}"); !s) return s;
        out.joints[static_cast<size_t>(index)].has_end_site = true;
        out.joints[static_cast<size_t>(index)].end_site = end;
      } else {
        return make_error("bvh line {}: expected JOINT, End Site or '}}' in joint '{}', found '{}'", l,
                          out.joints[static_cast<size_t>(index)].name, t.empty() ? "end of file" : t);
      }
    }
  }

  Status parse() {
    if (auto s = expect("HIERARCHY"); !s) return s;
    if (auto s = expect("ROOT"); !s) return s;
    if (auto s = read_joint(-1, 0); !s) return s;
    if (iequals(tok.peek(), "ROOT")) return make_error("bvh line {}: more than one ROOT is not supported", tok.line());
    if (auto s = expect("MOTION"); !s) return s;
    if (auto s = expect("Frames:"); !s) return s;
    size_t line = tok.line();
    auto t = tok.next();
    double frames = 0;
    if (!to_double(t, frames) || frames < 0 || frames != std::floor(frames)) {
      return make_error("bvh line {}: frame count '{}' is not a whole number", line, t);
    }
    if (frames > static_cast<double>(limits.max_frames)) {
      return make_error("bvh line {}: {} frames, above the limit of {}", line, frames, limits.max_frames);
    }
    out.frame_count = static_cast<size_t>(frames);
    if (out.frame_count == 0) return make_error("bvh line {}: the motion has 0 frames", line);
    if (out.channels_per_frame > 0 && out.frame_count > limits.max_values / out.channels_per_frame) {
      return make_error("bvh: {} frames × {} channels is above the limit of {} values", out.frame_count,
                        out.channels_per_frame, limits.max_values);
    }
    if (auto s = expect("Frame"); !s) return s;
    if (auto s = expect("Time:"); !s) return s;
    line = tok.line();
    t = tok.next();
    if (!to_double(t, out.frame_time) || out.frame_time <= 0 || out.frame_time > 10) {
      return make_error("bvh line {}: Frame Time '{}' must be in (0, 10] seconds", line, t);
    }
    out.motion.resize(out.frame_count * out.channels_per_frame);
    for (size_t f = 0; f < out.frame_count; ++f) {
      for (size_t c = 0; c < out.channels_per_frame; ++c) {
        line = tok.line();
        t = tok.next();
        if (t.empty()) {
          return make_error("bvh: truncated motion: frame {} of {} ends after {} of {} values", f, out.frame_count, c,
                            out.channels_per_frame);
        }
        double v = 0;
        if (!to_double(t, v) || std::fabs(v) > 1e7) {
          return make_error("bvh line {}: frame {} value {} '{}' is not a finite number", line, f, c, t);
        }
        out.motion[f * out.channels_per_frame + c] = static_cast<float>(v);
      }
    }
    if (!tok.next().empty()) return make_error("bvh line {}: more values than {} frames", tok.line(), out.frame_count);
    return ok_status();
  }
};

// ---- name mapping ----------------------------------------------------------------------------

enum class Side { kNone, kLeft, kRight };

struct NameInfo {
  Side side = Side::kNone;
  std::string base;  // lower-case, alphanumerics only, side removed
};

NameInfo analyse_name(std::string_view raw) {
  if (const size_t colon = raw.rfind(':'); colon != std::string_view::npos) raw.remove_prefix(colon + 1);
  if (const size_t bar = raw.rfind('|'); bar != std::string_view::npos) raw.remove_prefix(bar + 1);
  // Exporter prefixes: "joint_Hips", "jnt_l_knee", "DEF-thigh.L" (Rigify), "Bip01 L Thigh" (3ds Max).
  for (bool stripped = true; stripped;) {
    stripped = false;
    for (const char* prefix : {"joint", "jnt", "bone", "def", "bip001", "bip01"}) {
      const size_t n = std::char_traits<char>::length(prefix);
      if (raw.size() > n + 1 && iequals(raw.substr(0, n), prefix) && std::string_view("_ .-").find(raw[n]) != std::string_view::npos) {
        raw.remove_prefix(n + 1);
        stripped = true;
      }
    }
  }
  std::string lower;
  for (char c : raw) {
    if (std::isalnum(static_cast<unsigned char>(c))) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  NameInfo info;
  auto strip = [&](std::string_view word, Side side) {
    if (lower.size() > word.size() && lower.compare(0, word.size(), word) == 0) {
      info.side = side, info.base = lower.substr(word.size());
      return true;
    }
    if (lower.size() > word.size() && lower.compare(lower.size() - word.size(), word.size(), word) == 0) {
      info.side = side, info.base = lower.substr(0, lower.size() - word.size());
      return true;
    }
    return false;
  };
  if (strip("left", Side::kLeft) || strip("right", Side::kRight)) return info;
  // Suffixes like "_L", ".R", " l".
  if (raw.size() >= 3) {
    const char sep = raw[raw.size() - 2], s = static_cast<char>(std::tolower(static_cast<unsigned char>(raw.back())));
    if ((sep == '_' || sep == '.' || sep == ' ' || sep == '-') && (s == 'l' || s == 'r')) {
      info.side = s == 'l' ? Side::kLeft : Side::kRight;
      info.base = lower.substr(0, lower.size() - 1);
      return info;
    }
  }
  // Prefixes like "L_", "l_", CMU "lShldr", "LHipJoint".
  if (raw.size() >= 3) {
    const char s = static_cast<char>(std::tolower(static_cast<unsigned char>(raw[0])));
    const char next = raw[1];
    if ((s == 'l' || s == 'r') && (next == '_' || next == '.' || next == ' ' || std::isupper(static_cast<unsigned char>(next)))) {
      info.side = s == 'l' ? Side::kLeft : Side::kRight;
      info.base = lower.substr(1);
      return info;
    }
  }
  info.base = lower;
  return info;
}

bool base_is(const std::string& base, std::initializer_list<const char*> names) {
  return std::any_of(names.begin(), names.end(), [&](const char* n) { return base == n; });
}

enum Role { kUpLeg, kKnee, kAnkle, kToe, kCollar, kUpperArm, kElbow, kWrist, kNumRoles };

// SMPL-X joints of each sided role: {left, right}.
constexpr int kRoleJoint[kNumRoles][2] = {{1, 2}, {4, 5}, {7, 8}, {10, 11}, {13, 14}, {16, 17}, {18, 19}, {20, 21}};

std::optional<Role> sided_role(const std::string& b, bool shoulder_is_collar) {
  if (base_is(b, {"upleg", "thigh", "hip", "upperleg", "legupper", "femur", "uparm_leg"})) return kUpLeg;
  if (base_is(b, {"leg", "knee", "shin", "calf", "lowerleg", "leglower", "tibia", "lowleg"})) return kKnee;
  if (base_is(b, {"foot", "ankle"})) return kAnkle;
  if (base_is(b, {"toebase", "toe", "toes", "ball", "footend"})) return kToe;
  if (base_is(b, {"collar", "clavicle", "clav"})) return kCollar;
  if (b == "shoulder") return shoulder_is_collar ? kCollar : kUpperArm;
  if (base_is(b, {"arm", "upperarm", "shldr", "armupper", "humerus", "uparm"})) return kUpperArm;
  if (base_is(b, {"forearm", "elbow", "lowerarm", "armlower", "radius", "lowarm"})) return kElbow;
  if (base_is(b, {"hand", "wrist"})) return kWrist;
  return std::nullopt;
}

Mat3d channel_rotation(BvhChannel ch, double degrees) {
  const double a = degrees * (3.14159265358979323846 / 180.0);
  switch (ch) {
    case BvhChannel::kXrot: return Eigen::AngleAxisd(a, Vec3d::UnitX()).toRotationMatrix();
    case BvhChannel::kYrot: return Eigen::AngleAxisd(a, Vec3d::UnitY()).toRotationMatrix();
    case BvhChannel::kZrot: return Eigen::AngleAxisd(a, Vec3d::UnitZ()).toRotationMatrix();
    default: return Mat3d::Identity();
  }
}

// The rotation taking unit vector a onto unit vector b (minimal arc).
Mat3d rotation_between(const Vec3d& a, const Vec3d& b) {
  return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix();
}

Vec3d offset_of(const BvhJoint& j) { return Vec3d(j.offset[0], j.offset[1], j.offset[2]); }

}  // namespace

Result<BvhFile> parse_bvh(std::string_view text, const BvhLimits& limits) {
  Parser p{Tokenizer(text), limits, {}};
  if (auto s = p.parse(); !s) return s.error();
  return std::move(p.out);
}

Result<BvhFile> read_bvh(const std::filesystem::path& path, const BvhLimits& limits) {
  auto bytes = read_file_bytes(path, limits.max_file_bytes, "bvh");
  if (!bytes) return bytes.error();
  const std::string_view text(reinterpret_cast<const char*>(bytes->data()), bytes->size());
  auto bvh = parse_bvh(text, limits);
  if (!bvh) return make_error("{}: {}", path.string(), bvh.message());
  return bvh;
}

namespace {

constexpr double kDegrees = 180.0 / 3.14159265358979323846;

// Our child of each body joint whose direction defines its rest correction (-1: none).
constexpr int kChild[22] = {3, 4, 5, 6, 7, 8, 9, 10, 11, 12, -1, -1, 15, 16, 17, -1, 18, 19, 20, 21, -1, -1};

// The nearest of ±X, ±Y, ±Z when `v` lies within 30° of it, else `v` itself (normalised).
Vec3d snap_to_axis(const Vec3d& v, bool& snapped) {
  const Vec3d u = v.normalized();
  int best = 0;
  for (int a = 1; a < 3; ++a) {
    if (std::fabs(u[a]) > std::fabs(u[best])) best = a;
  }
  snapped = std::fabs(u[best]) >= std::cos(30.0 / kDegrees);
  if (!snapped) return u;
  Vec3d axis = Vec3d::Zero();
  axis[best] = u[best] > 0 ? 1.0 : -1.0;
  return axis;
}

std::string axis_name(const Vec3d& a) {
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(std::fabs(a[i]) - 1.0) < 1e-12) return fmt::format("{}{}", a[i] > 0 ? '+' : '-', "XYZ"[i]);
  }
  return fmt::format("({:.2f}, {:.2f}, {:.2f})", a.x(), a.y(), a.z());
}

// The rotation taking the frame (primary, secondary) of `from` onto that of `to`: the primary
// directions coincide exactly, the secondary ones as nearly as they can.
Mat3d align_frames(const Vec3d& from_primary, const Vec3d& from_secondary, const Vec3d& to_primary, const Vec3d& to_secondary) {
  auto frame = [](const Vec3d& p, const Vec3d& s) {
    Mat3d f;
    f.col(0) = p.normalized();
    f.col(1) = (s - s.dot(f.col(0)) * f.col(0)).normalized();
    f.col(2) = f.col(0).cross(f.col(1));
    return f;
  };
  return frame(to_primary, to_secondary) * frame(from_primary, from_secondary).transpose();
}

}  // namespace

Result<RigRetarget> RigRetarget::create(std::span<const BvhJoint> joints, std::span<const float> target_rest, BvhRetargetReport* report,
                                        const std::optional<World>& world) {
  if (target_rest.size() != 3 * kNumJoints) return make_error("bvh retarget: target skeleton needs {} joints", kNumJoints);
  const size_t nj = joints.size();
  std::vector<NameInfo> names(nj);
  for (size_t i = 0; i < nj; ++i) names[i] = analyse_name(joints[i].name);
  auto parent_of = [&](int j) { return joints[static_cast<size_t>(j)].parent; };
  auto is_ancestor = [&](int a, int b) {
    for (int p = parent_of(b); p >= 0; p = parent_of(p)) {
      if (p == a) return true;
    }
    return false;
  };
  auto name_of = [&](int j) -> const std::string& { return joints[static_cast<size_t>(j)].name; };
  std::vector<std::string> warnings;

  // "Shoulder" is the collar when the same rig also has an upper-arm joint (Mixamo), else the arm.
  bool shoulder_is_collar = false;
  for (const auto& n : names) {
    if (n.side != Side::kNone && base_is(n.base, {"arm", "upperarm", "shldr", "armupper", "uparm"})) shoulder_is_collar = true;
  }

  // Joints by name: the sided limbs, the neck and the head.
  std::array<int, 22> src{};
  src.fill(-1);
  for (size_t i = 0; i < nj; ++i) {
    const NameInfo& n = names[i];
    if (n.side != Side::kNone) {
      if (const auto role = sided_role(n.base, shoulder_is_collar)) {
        int& slot = src[static_cast<size_t>(kRoleJoint[*role][n.side == Side::kLeft ? 0 : 1])];
        if (slot < 0) slot = static_cast<int>(i);
      }
    } else if (base_is(n.base, {"neck", "neck1", "neck01"}) && src[12] < 0) {
      src[12] = static_cast<int>(i);
    } else if (base_is(n.base, {"head"}) && src[15] < 0) {
      src[15] = static_cast<int>(i);
    }
  }
  for (int need : {1, 2, 15}) {
    if (src[static_cast<size_t>(need)] < 0) {
      return make_error("bvh retarget: no joint recognised as {} (rig joint names not understood; the legs and the head are needed)",
                        joint_name(need));
    }
  }

  // The pelvis is where the legs branch: the lowest common ancestor of the two upper legs.
  int pelvis = src[1];
  while (pelvis >= 0 && !is_ancestor(pelvis, src[2])) pelvis = parent_of(pelvis);
  if (pelvis < 0) return make_error("bvh retarget: the upper legs '{}' and '{}' share no joint above them", name_of(src[1]), name_of(src[2]));
  if (!is_ancestor(pelvis, src[15])) {
    return make_error("bvh retarget: the head '{}' is not below '{}', where the legs branch: no pelvis to retarget from",
                      name_of(src[15]), name_of(pelvis));
  }
  src[0] = pelvis;
  // The spine: the joints between the pelvis and the neck (or the head), in hierarchy order.
  if (src[12] >= 0 && !(is_ancestor(pelvis, src[12]) && is_ancestor(src[12], src[15]))) {
    warnings.push_back(fmt::format("'{}' looks like a neck but is not between the pelvis and the head: not used", name_of(src[12])));
    src[12] = -1;
  }
  std::vector<int> spine;
  for (int j = parent_of(src[12] >= 0 ? src[12] : src[15]); j != pelvis; j = parent_of(j)) spine.insert(spine.begin(), j);
  if (spine.empty()) {
    return make_error("bvh retarget: no spine joint between the pelvis '{}' and the {} '{}'", name_of(pelvis),
                      src[12] >= 0 ? "neck" : "head", name_of(src[12] >= 0 ? src[12] : src[15]));
  }
  {
    const size_t k = spine.size();
    src[3] = spine[0];
    src[6] = spine[k <= 2 ? 0 : (k - 1) / 2];
    src[9] = spine[k - 1];
  }
  // A limb joint must hang below the joint it follows (a knee below its hip, and so on).
  for (int j = 1; j < 22; ++j) {
    const int sj = src[static_cast<size_t>(j)];
    if (sj < 0 || j == 3 || j == 6 || j == 9) continue;
    int above = kSmplxParents[static_cast<size_t>(j)];
    while (above >= 0 && src[static_cast<size_t>(above)] < 0) above = kSmplxParents[static_cast<size_t>(above)];
    if (above >= 0 && !is_ancestor(src[static_cast<size_t>(above)], sj)) {
      warnings.push_back(fmt::format("'{}' (as {}) is not below '{}': not used", name_of(sj), joint_name(j),
                                     name_of(src[static_cast<size_t>(above)])));
      src[static_cast<size_t>(j)] = -1;
    }
  }
  std::vector<int> above_pelvis;
  for (int p = parent_of(pelvis); p >= 0; p = parent_of(p)) above_pelvis.insert(above_pelvis.begin(), p);

  // Rest positions of the source in its own frame (all rotations zero, offsets as given).
  std::vector<Vec3d> rest(nj);
  for (size_t i = 0; i < nj; ++i) {
    const auto& j = joints[i];
    rest[i] = j.parent < 0 ? Vec3d::Zero() : Vec3d(rest[static_cast<size_t>(j.parent)] + offset_of(j));
  }
  auto rest_of = [&](int smplx) { return rest[static_cast<size_t>(src[static_cast<size_t>(smplx)])]; };
  auto tgt = [&](int j) {
    return Vec3d(target_rest[static_cast<size_t>(3 * j)], target_rest[static_cast<size_t>(3 * j + 1)],
                 target_rest[static_cast<size_t>(3 * j + 2)]);
  };

  // Up: from the feet (or the pelvis) to the head; left: from the right upper leg to the left one.
  // Both snap to the nearest axis, so a rest pose that leans does not tilt the whole motion.
  const bool have_feet = src[7] >= 0 && src[8] >= 0;
  const Vec3d bottom = have_feet ? Vec3d(0.5 * (rest_of(7) + rest_of(8))) : rest_of(0);
  const Vec3d up_raw = rest_of(15) - bottom;
  Vec3d left_raw = rest_of(1) - rest_of(2);
  if (up_raw.norm() < 1e-9 || left_raw.norm() < 1e-9 || !up_raw.allFinite()) {
    return make_error("bvh retarget: degenerate rest pose (the legs, feet and head coincide)");
  }
  bool up_snapped = false, left_snapped = false;
  const Vec3d up_s = world ? world->up : snap_to_axis(up_raw, up_snapped);
  if (world) {
    up_snapped = true;
    left_raw = world->left;
  }
  left_raw -= left_raw.dot(up_s) * up_s;
  if (left_raw.norm() < 1e-9) return make_error("bvh retarget: degenerate rest pose (the upper legs lie along the up axis)");
  Vec3d left_s = snap_to_axis(left_raw, left_snapped);
  if (!left_snapped || std::fabs(left_s.dot(up_s)) > 1e-9) left_s = left_raw.normalized();
  if (!up_snapped || !left_snapped) {
    warnings.push_back(fmt::format("low confidence: the rig's up ({:.2f}, {:.2f}, {:.2f}) or left is more than 30° from every axis",
                                   up_raw.normalized().x(), up_raw.normalized().y(), up_raw.normalized().z()));
  }
  Mat3d source_basis;
  source_basis.col(0) = left_s;
  source_basis.col(1) = up_s;
  source_basis.col(2) = left_s.cross(up_s);
  const Mat3d w = source_basis.transpose();  // maps the source basis onto (+X, +Y, +Z)

  // Scale: target leg length over source leg length (else the pelvis-to-head height).
  auto leg = [&](auto pos, int hip, int knee, int ankle) { return (pos(hip) - pos(knee)).norm() + (pos(knee) - pos(ankle)).norm(); };
  double scale = 0;
  if (src[4] >= 0 && src[7] >= 0) {
    const double s_leg = leg(rest_of, 1, 4, 7);
    if (s_leg > 1e-9) scale = leg(tgt, 1, 4, 7) / s_leg;
  }
  if (scale == 0) scale = (tgt(15) - tgt(0)).norm() / (rest_of(15) - rest_of(0)).norm();

  // Rest corrections C_j, per bone: our rest bone direction onto the source's (in our basis).
  // The pelvis and the chest have two directions (up the spine, and across the hips or the
  // collars), so their twist is corrected too; limbs have one.
  std::array<Mat3d, 22> correction;
  auto source_dir = [&](int from, int to) -> Vec3d { return w * (rest_of(to) - rest_of(from)); };
  auto mapped = [&](int j) { return src[static_cast<size_t>(j)] >= 0; };
  for (int j = 0; j < 22; ++j) {
    const int parent = kSmplxParents[static_cast<size_t>(j)];
    Mat3d& c = correction[static_cast<size_t>(j)];
    c = parent < 0 ? Mat3d::Identity() : correction[static_cast<size_t>(parent)];
    const int child = kChild[j];
    if (child < 0 || !mapped(j) || !mapped(child) || src[static_cast<size_t>(child)] == src[static_cast<size_t>(j)]) continue;
    const Vec3d ds = source_dir(j, child), dt = tgt(child) - tgt(j);
    if (ds.norm() < 1e-9 || dt.norm() < 1e-9) continue;
    // Across the body: the hips for the pelvis; the collars (or shoulders) for the chest.
    std::pair<int, int> across{-1, -1};
    if (j == 0) across = {1, 2};
    if (j == 9) across = mapped(13) && mapped(14) ? std::pair{13, 14} : std::pair{16, 17};
    if (across.first >= 0 && mapped(across.first) && mapped(across.second)) {
      const Vec3d as = source_dir(across.second, across.first), at = tgt(across.first) - tgt(across.second);
      if (as.cross(ds).norm() > 1e-9 * as.norm() * ds.norm() && at.cross(dt).norm() > 1e-9 * at.norm() * dt.norm()) {
        c = align_frames(dt, at, ds, as);
        continue;
      }
    }
    c = rotation_between(dt.normalized(), ds.normalized());
  }

  // What the rest pose is, in our basis: the arms' drop below horizontal and the pelvis tilt.
  double arm_drop = 0, pelvis_tilt = 0, elbow_bend = 0;
  for (int side = 0; side < 2; ++side) {
    const int shoulder = 16 + side, elbow = 18 + side, wrist = 20 + side;
    if (mapped(shoulder) && mapped(elbow)) {
      const Vec3d d = source_dir(shoulder, elbow).normalized();
      arm_drop = std::max(arm_drop, std::asin(std::clamp(-d.y(), -1.0, 1.0)) * kDegrees);
      if (mapped(wrist)) {
        const Vec3d f = source_dir(elbow, wrist).normalized();
        elbow_bend = std::max(elbow_bend, std::acos(std::clamp(d.dot(f), -1.0, 1.0)) * kDegrees);
      }
    }
  }
  // The pelvis tilt: how far its rest correction turns it from ours.
  pelvis_tilt = Eigen::AngleAxisd(correction[0]).angle() * kDegrees;
  if (arm_drop > 20 || elbow_bend > 20 || pelvis_tilt > 15) {
    warnings.push_back(fmt::format("rest pose is not a T-pose (upper arms {:.0f}° below horizontal, elbows bent {:.0f}°, "
                                   "pelvis tilted {:.0f}°): corrected per bone",
                                   arm_drop, elbow_bend, pelvis_tilt));
  }
  std::string unmapped;
  for (int j = 0; j < 22; ++j) {
    if (!mapped(j)) unmapped += fmt::format("{}{}", unmapped.empty() ? "" : ", ", joint_name(j));
  }
  if (!unmapped.empty()) warnings.push_back("joints unmapped (they follow their parent): " + unmapped);

  RigRetarget rig;
  rig.parent_.resize(nj);
  for (size_t i = 0; i < nj; ++i) rig.parent_[i] = joints[i].parent;
  rig.src_ = src;
  rig.pelvis_ = pelvis;
  rig.w_ = w;
  rig.scale_ = scale;
  rig.correction_ = correction;
  rig.pelvis_height_ = tgt(0).y();
  rig.global_.resize(nj);
  rig.position_.resize(nj);
  if (report) {
    report->source_of_joint = src;
    report->scale = scale;
    report->up_axis = axis_name(up_s);
    report->above_pelvis = above_pelvis;
    report->arm_drop_degrees = arm_drop;
    report->pelvis_tilt_degrees = pelvis_tilt;
    report->warnings = warnings;
    const bool flipped = source_basis.col(2).dot(Vec3d::UnitZ()) < 0;
    report->facing = fmt::format("source up {}, left {}, forward {}{}", axis_name(up_s), axis_name(left_s),
                                 axis_name(source_basis.col(2)), flipped ? ", turned to face +Z" : "");
  }
  return rig;
}

void RigRetarget::continue_from(const RigRetarget& previous) {
  have_origin_ = previous.have_origin_;
  absolute_height_ = previous.absolute_height_;
  first_root_ = previous.first_root_;
}

Result<PoseParams> RigRetarget::pose(std::span<const Mat3d> local_rotation, std::span<const Vec3d> local_translation) {
  const size_t nj = parent_.size();
  if (local_rotation.size() != nj || local_translation.size() != nj) {
    return make_error("retarget: {} rotations and {} translations for a rig of {} joints", local_rotation.size(),
                      local_translation.size(), nj);
  }
  for (size_t i = 0; i < nj; ++i) {
    if (parent_[i] < 0) {
      global_[i] = local_rotation[i];
      position_[i] = local_translation[i];
    } else {
      const auto p = static_cast<size_t>(parent_[i]);
      global_[i] = global_[p] * local_rotation[i];
      position_[i] = position_[p] + global_[p] * local_translation[i];
    }
  }
  const Vec3d root_pos = scale_ * (w_ * position_[static_cast<size_t>(pelvis_)]);
  if (!have_origin_) {
    have_origin_ = true;
    first_root_ = root_pos;
    // Root heights far from a standing pelvis mean the channels are relative to the rest pose.
    absolute_height_ = root_pos.y() > 0.3 * pelvis_height_ && root_pos.y() < 1.7 * pelvis_height_;
  }
  PoseParams p;
  p.fill(0.0f);
  p[0] = static_cast<float>(root_pos.x() - first_root_.x());
  p[1] = static_cast<float>(absolute_height_ ? root_pos.y() - pelvis_height_ : root_pos.y() - first_root_.y());
  p[2] = static_cast<float>(root_pos.z() - first_root_.z());
  std::array<Mat3d, 22> gt;
  for (int j = 0; j < 22; ++j) {
    const int parent = kSmplxParents[static_cast<size_t>(j)];
    const int sj = src_[static_cast<size_t>(j)];
    if (sj < 0) {
      gt[static_cast<size_t>(j)] = gt[static_cast<size_t>(parent)];
    } else {
      gt[static_cast<size_t>(j)] = w_ * global_[static_cast<size_t>(sj)] * w_.transpose() * correction_[static_cast<size_t>(j)];
    }
    const Mat3d local = parent < 0 ? gt[0] : Mat3d(gt[static_cast<size_t>(parent)].transpose() * gt[static_cast<size_t>(j)]);
    const Vec3d aa = axis_angle_from_matrix(local);
    const size_t base = j == 0 ? kGlobalOrient : static_cast<size_t>(kBodyPose + 3 * (j - 1));
    for (int a = 0; a < 3; ++a) p[base + static_cast<size_t>(a)] = static_cast<float>(aa[a]);
  }
  if (auto s = validate_pose(p); !s) return s.error();
  return p;
}

Result<PoseSequence> retarget_bvh(const BvhFile& bvh, std::span<const float> target_rest, BvhRetargetReport* report) {
  auto rig = RigRetarget::create(bvh.joints, target_rest, report);
  if (!rig) return rig.error();
  const size_t nj = bvh.joints.size();
  PoseSequence seq;
  seq.fps = 1.0 / bvh.frame_time;
  seq.frames.resize(bvh.frame_count);
  std::vector<Mat3d> rotation(nj);
  std::vector<Vec3d> translation(nj);
  // A joint's translation is its offset, or the values of its position channels where it has them.
  auto read_frame = [&](size_t f) {
    const float* values = &bvh.motion[f * bvh.channels_per_frame];
    for (size_t i = 0; i < nj; ++i) {
      const auto& j = bvh.joints[i];
      rotation[i] = Mat3d::Identity();
      translation[i] = offset_of(j);
      for (size_t c = 0; c < j.channels.size(); ++c) {
        const BvhChannel ch = j.channels[c];
        const double v = values[j.first_channel + c];
        if (ch <= BvhChannel::kZpos) {
          translation[i][static_cast<int>(ch)] = v;
        } else {
          rotation[i] = rotation[i] * channel_rotation(ch, v);
        }
      }
    }
  };

  // Up as the body moves: from the feet (or the pelvis) to the head, over up to 200 frames spread
  // over the clip, snapped to an axis. Where it disagrees with the rest pose's up, the rest pose
  // lies (some exporters' zero-rotation rest has every bone along a joint axis) and the motion
  // decides; left then comes from the hips at the first frame.
  if (bvh.frame_count > 0) {
    std::vector<Vec3d> world(nj);
    std::vector<Mat3d> global(nj);
    auto forward_kinematics = [&] {
      for (size_t i = 0; i < nj; ++i) {
        const int p = bvh.joints[i].parent;
        if (p < 0) {
          global[i] = rotation[i];
          world[i] = translation[i];
        } else {
          global[i] = global[static_cast<size_t>(p)] * rotation[i];
          world[i] = world[static_cast<size_t>(p)] + global[static_cast<size_t>(p)] * translation[i];
        }
      }
    };
    auto at = [&](int smplx) { return world[static_cast<size_t>(rig->source_of(smplx))]; };
    const bool have_feet = rig->source_of(7) >= 0 && rig->source_of(8) >= 0;
    Vec3d up_sum = Vec3d::Zero(), left_first = Vec3d::Zero();
    const size_t step = std::max<size_t>(1, bvh.frame_count / 200);
    for (size_t f = 0; f < bvh.frame_count; f += step) {
      read_frame(f);
      forward_kinematics();
      const Vec3d bottom = have_feet ? Vec3d(0.5 * (at(7) + at(8))) : at(0);
      const Vec3d up = at(15) - bottom;
      if (up.norm() > 1e-9 && up.allFinite()) up_sum += up.normalized();
      if (f == 0) left_first = at(1) - at(2);
    }
    bool snapped = false;
    const Vec3d moving_up = up_sum.norm() > 1e-9 ? snap_to_axis(up_sum, snapped) : rig->source_up();

    if (snapped && moving_up.dot(rig->source_up()) < 0.5 && left_first.allFinite() &&
        (left_first - left_first.dot(moving_up) * moving_up).norm() > 1e-9) {
      bool left_snapped = false;
      Vec3d left = left_first - left_first.dot(moving_up) * moving_up;
      const Vec3d left_s = snap_to_axis(left, left_snapped);
      if (left_snapped && std::fabs(left_s.dot(moving_up)) < 1e-9) left = left_s;
      const std::string rest_up = axis_name(rig->source_up());
      auto upright = RigRetarget::create(bvh.joints, target_rest, report, RigRetarget::World{moving_up, left.normalized()});
      if (!upright) return upright.error();
      rig = std::move(upright);
      if (report) {
        report->warnings.push_back(fmt::format("the rest pose lies along {} but the motion stands along {}: up and facing taken from the "
                                               "motion (feet lowest, head highest over the clip; the hips at the first frame)",
                                               rest_up, axis_name(moving_up)));
      }
    }
  }

  for (size_t f = 0; f < bvh.frame_count; ++f) {
    read_frame(f);
    auto pose = rig->pose(rotation, translation);
    if (!pose) return make_error("bvh retarget: frame {}: {}", f, pose.message());
    seq.frames[f] = *pose;
  }
  return seq;
}

}  // namespace splatcast::core
