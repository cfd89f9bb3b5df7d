// VMC (OSC over UDP) to SMPL-X: parsing with oscpack, the humanoid rig, expressions.
#include "splatcast/core/text.h"
#include "splatcast/mocap/vmc.h"

#include <osc/OscReceivedElements.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>

#include "splatcast/core/file_io.h"

namespace splatcast::mocap {
namespace {

// OSC's layout checked before oscpack sees it: a fuzzed message crashed oscpack 1.1's
// ReceivedMessage::Init (a read past the datagram), so oscpack only ever parses bytes whose every
// string, blob and argument lies inside the packet. Returns what is wrong, or nullptr.
const char* osc_layout_error(const char* data, size_t size) {
  if (size == 0 || size % 4 != 0) return "size not a positive multiple of 4";
  // A padded, NUL-terminated string starting at `at`: the offset after it, or 0.
  auto string_end = [&](size_t at) -> size_t {
    for (size_t i = at; i < size; ++i) {
      if (data[i] == '\0') return (i / 4 + 1) * 4 <= size ? (i / 4 + 1) * 4 : 0;
    }
    return 0;
  };
  auto int32_at = [&](size_t at) {
    return static_cast<uint32_t>(static_cast<unsigned char>(data[at])) << 24 | static_cast<uint32_t>(static_cast<unsigned char>(data[at + 1])) << 16 |
           static_cast<uint32_t>(static_cast<unsigned char>(data[at + 2])) << 8 | static_cast<uint32_t>(static_cast<unsigned char>(data[at + 3]));
  };
  if (data[0] == '#') {  // "#bundle", a time tag, then elements: a size and that many bytes each
    if (size < 16 || std::string_view(data, 8) != std::string_view("#bundle\0", 8)) return "bad bundle header";
    for (size_t at = 16; at < size;) {
      if (size - at < 4) return "bundle element size cut off";
      const uint32_t n = int32_at(at);
      if (n == 0 || n % 4 != 0 || n > size - at - 4) return "bundle element size out of bounds";
      at += 4 + n;
    }
    return nullptr;  // the elements are checked as they are parsed
  }
  if (data[0] != '/') return "address does not start with '/'";
  size_t at = string_end(0);
  if (at == 0) return "address not terminated";
  if (at == size) return nullptr;  // no type tags: no arguments
  if (data[at] != ',') return "type tags do not start with ','";
  const size_t tags = at + 1;
  size_t arg = string_end(at);
  if (arg == 0) return "type tags not terminated";
  for (size_t t = tags; data[t] != '\0'; ++t) {
    size_t need = 0;
    switch (data[t]) {
      case 'i': case 'f': case 'c': case 'r': case 'm': need = 4; break;
      case 'h': case 't': case 'd': need = 8; break;
      case 'T': case 'F': case 'N': case 'I': case '[': case ']': break;
      case 's': case 'S': {
        if (arg >= size) return "string argument past the end";
        const size_t e = string_end(arg);
        if (e == 0) return "string argument not terminated";
        arg = e;
        continue;
      }
      case 'b': {
        if (size - arg < 4) return "blob size past the end";
        const uint32_t n = int32_at(arg);
        const size_t padded = (static_cast<size_t>(n) + 3) / 4 * 4;
        if (n > size || padded > size - arg - 4) return "blob past the end";
        arg += 4 + padded;
        continue;
      }
      default: return "unknown type tag";
    }
    if (need > size - arg) return "argument past the end";
    arg += need;
  }
  return nullptr;
}


using core::Mat3d;
using core::Vec3d;

constexpr HumanoidBone kBones[] = {
    {"Hips", -1},          {"LeftUpperLeg", 0},  {"RightUpperLeg", 0},  {"LeftLowerLeg", 1},  {"RightLowerLeg", 2},
    {"LeftFoot", 3},       {"RightFoot", 4},     {"Spine", 0},          {"Chest", 7},         {"UpperChest", 8},
    {"Neck", 9},           {"Head", 10},         {"LeftShoulder", 9},   {"RightShoulder", 9}, {"LeftUpperArm", 12},
    {"RightUpperArm", 13}, {"LeftLowerArm", 14}, {"RightLowerArm", 15}, {"LeftHand", 16},     {"RightHand", 17},
    {"LeftToes", 5},       {"RightToes", 6},
};
constexpr int kNumBones = static_cast<int>(std::size(kBones));
constexpr int kHips = 0;
// What the rig cannot do without: the pelvis, both upper legs, a spine bone and the head.
constexpr int kRequired[] = {0, 1, 2, 7, 11};

// Ignored quietly (counted): humanoid bones with no SMPL-X body counterpart.
bool is_ignored_bone(std::string_view name) {
  for (const char* part : {"Thumb", "Index", "Middle", "Ring", "Little", "Eye", "Jaw"}) {
    if (name.find(part) != std::string_view::npos) return true;
  }
  return false;
}

int bone_index(std::string_view name) {
  for (int i = 0; i < kNumBones; ++i) {
    if (name == kBones[i].name) return i;
  }
  return -1;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Printable, bounded: names from the network go into logs.
using core::printable;

// Unity is left-handed (+X right, +Y up, +Z forward); ours is right-handed (+X the body's left).
// The mirror M = diag(-1, 1, 1) maps positions p → Mp and rotations R → M R M, which for a
// quaternion (x, y, z, w) is (x, -y, -z, w).
Vec3d from_unity_position(double x, double y, double z) { return Vec3d(-x, y, z); }
std::optional<Mat3d> from_unity_rotation(double x, double y, double z, double w) {
  const double n = std::sqrt(x * x + y * y + z * z + w * w);
  if (!(n > 1e-6) || !std::isfinite(n)) return std::nullopt;
  return core::Quatd(w / n, x / n, -y / n, -z / n).toRotationMatrix();
}

constexpr double kMaxPosition = 1000.0;  // metres: beyond this a position is not a performer's

// The numeric arguments of a message, read as doubles (f, d and i accepted); nullopt when a
// string or other type sits where a number should, or there are fewer than `count`.
std::optional<std::vector<double>> numbers(osc::ReceivedMessageArgumentIterator it, osc::ReceivedMessageArgumentIterator end,
                                           size_t count) {
  std::vector<double> out;
  for (; it != end && out.size() < count; ++it) {
    if (it->IsFloat()) {
      out.push_back(it->AsFloat());
    } else if (it->IsDouble()) {
      out.push_back(it->AsDouble());
    } else if (it->IsInt32()) {
      out.push_back(it->AsInt32());
    } else {
      return std::nullopt;
    }
  }
  if (out.size() < count) return std::nullopt;
  return out;
}

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x) && std::fabs(x) <= kMaxPosition; });
}

// NTP time tag (seconds since 1900 in the high word, 2^-32 s in the low) → µs since 1970.
int64_t unix_us_of_time_tag(uint64_t tag) {
  constexpr int64_t kNtpToUnix = 2'208'988'800;
  const auto seconds = static_cast<int64_t>(tag >> 32) - kNtpToUnix;
  const auto fraction = static_cast<int64_t>(((tag & 0xffffffffull) * 1'000'000ull) >> 32);
  return seconds * 1'000'000 + fraction;
}

}  // namespace

std::span<const HumanoidBone> humanoid_bones() { return kBones; }

// ---- expression map ----------------------------------------------------------------------------

ExpressionMap default_expression_map() {
  ExpressionMap m;
  auto add = [&](std::initializer_list<const char*> names, std::vector<ExpressionTarget> targets) {
    for (const char* n : names) m.by_name[lower(n)] = targets;
  };
  // e0 mouth open, e1 smile, e2 lips rounded, e3 brows up (down when negative), e4 lips
  // stretched, e5 eyes closed: the first FLAME coefficients as our trained avatars read them.
  add({"A", "aa", "jawOpen"}, {{0, 2.0f}});
  add({"I", "ih"}, {{4, 1.5f}});
  add({"U", "ou", "mouthPucker"}, {{2, 1.5f}});
  add({"E", "ee"}, {{4, 1.0f}, {0, 0.8f}});
  add({"O", "oh", "mouthFunnel"}, {{0, 1.2f}, {2, 1.0f}});
  add({"Joy", "happy"}, {{1, 2.0f}});
  add({"Fun", "relaxed"}, {{1, 1.0f}});
  add({"mouthSmileLeft", "mouthSmileRight"}, {{1, 1.0f}});
  add({"Angry", "browDownLeft", "browDownRight"}, {{3, -1.5f}});
  add({"Sorrow", "sad"}, {{3, 1.0f}, {1, -1.0f}});
  add({"Surprised"}, {{3, 1.5f}, {0, 0.8f}});
  add({"browInnerUp"}, {{3, 1.0f}});
  add({"Blink", "blink"}, {{5, 1.5f}});
  add({"Blink_L", "blinkLeft", "eyeBlinkLeft", "Blink_R", "blinkRight", "eyeBlinkRight"}, {{5, 0.75f}});
  return m;
}

core::Result<ExpressionMap> parse_expression_map(std::string_view text) {
  const auto json = nlohmann::json::parse(text, nullptr, false);
  if (json.is_discarded() || !json.is_object()) return core::make_error("expression map: not a JSON object");
  if (!json.contains("version") || json["version"] != 1) return core::make_error("expression map: \"version\" must be 1");
  if (!json.contains("map") || !json["map"].is_object()) return core::make_error("expression map: no \"map\" object");
  if (json["map"].size() > 4096) return core::make_error("expression map: more than 4096 names");
  ExpressionMap m;
  for (const auto& [name, targets] : json["map"].items()) {
    if (name.empty() || name.size() > 128) return core::make_error("expression map: name '{}' is empty or too long", printable(name));
    if (!targets.is_object()) return core::make_error("expression map: '{}' must map indices to weights", name);
    std::vector<ExpressionTarget> list;
    for (const auto& [index, weight] : targets.items()) {
      int i = -1;
      if (index.size() == 1 && index[0] >= '0' && index[0] <= '9') i = index[0] - '0';
      if (i < 0 || i >= core::kNumExpression) {
        return core::make_error("expression map: '{}' names expression index '{}' (0..{} only)", name, printable(index),
                                core::kNumExpression - 1);
      }
      if (!weight.is_number() || !std::isfinite(weight.get<double>()) || std::fabs(weight.get<double>()) > core::kMaxExpression) {
        return core::make_error("expression map: '{}' index {}: the weight must be a number within ±{}", name, i, core::kMaxExpression);
      }
      list.push_back({i, weight.get<float>()});
    }
    m.by_name[lower(name)] = std::move(list);
  }
  return m;
}

core::Result<ExpressionMap> read_expression_map(const std::filesystem::path& path) {
  auto bytes = core::read_file_bytes(path, 1u << 20, "expression map");
  if (!bytes) return bytes.error();
  auto m = parse_expression_map(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()));
  if (!m) return core::make_error("{}: {}", path.string(), m.message());
  return m;
}

std::string expression_map_json(const ExpressionMap& map) {
  nlohmann::ordered_json out;
  out["version"] = 1;
  out["map"] = nlohmann::ordered_json::object();
  for (const auto& [name, targets] : map.by_name) {
    auto& t = out["map"][name];
    t = nlohmann::ordered_json::object();
    for (const auto& target : targets) t[std::to_string(target.index)] = target.weight;
  }
  return out.dump(2);
}

// ---- receiver -----------------------------------------------------------------------------------

VmcReceiver::VmcReceiver(std::span<const float> target_rest, ExpressionMap expressions, VmcOptions options, Warn warn)
    : target_rest_(target_rest.begin(), target_rest.end()),
      expressions_(std::move(expressions)),
      options_(options),
      warn_(warn ? std::move(warn) : Warn([](const std::string& s) { spdlog::warn("vmc: {}", s); })),
      bones_(static_cast<size_t>(kNumBones)) {}

void VmcReceiver::warn_once(const std::string& key, const std::string& text) {
  if (warned_.insert(key).second) warn_(text);
}

void VmcReceiver::list_once(std::set<std::string, std::less<>>& listed, std::string_view name, const char* what) {
  if (listed.count(name) > 0) return;
  if (listed.size() >= options_.max_listed_names) {
    warn_once(std::string("too-many-") + what, fmt::format("more than {} distinct {}: no more listed", options_.max_listed_names, what));
    return;
  }
  listed.emplace(name);
  warn_(fmt::format("ignored {}: '{}' (listed once)", what, printable(name)));
}

std::vector<std::string> VmcReceiver::bones_seen() const {
  std::vector<std::string> out;
  for (int i = 0; i < kNumBones; ++i) {
    if (bones_[static_cast<size_t>(i)].seen) out.emplace_back(kBones[i].name);
  }
  return out;
}

void VmcReceiver::feed(std::span<const std::byte> datagram, int64_t receive_time_us) {
  ++counters_.datagrams;
  counters_.bytes += datagram.size();
  last_feed_us_ = receive_time_us;
  const char* data = reinterpret_cast<const char*>(datagram.data());
  try {
    // A datagram that is a bundle takes its time tag as the capture time, where it is absolute
    // (not "immediately") and within the skew of receipt; anything else was captured on receipt.
    current_capture_us_ = receive_time_us;
    current_from_tag_ = false;
    handle_packet(data, datagram.size(), 0, receive_time_us, false);
  } catch (const osc::Exception& e) {
    ++counters_.malformed;
    warn_once(std::string("malformed:") + e.what(), fmt::format("malformed OSC packet ({} bytes): {} (dropped)", datagram.size(), e.what()));
  }
  // Senders that mark no frame ends send a frame per bundle.
  const bool bundle = !datagram.empty() && data[0] == '#';
  if (bundle && in_bundle_moved_ && !sender_marks_frames_) end_frame();
  in_bundle_moved_ = false;
}

void VmcReceiver::handle_packet(const char* data, size_t size, int depth, int64_t capture_us, bool from_tag) {
  if (depth > options_.max_bundle_depth) throw osc::MalformedBundleException("bundles nested too deeply");
  if (const char* error = osc_layout_error(data, size)) {
    throw osc::MalformedPacketException(error);
  }
  osc::ReceivedPacket packet(data, size);
  if (!packet.IsBundle()) {
    osc::ReceivedMessage message(packet);
    current_capture_us_ = capture_us;
    current_from_tag_ = from_tag;
    handle_message(&message);
    return;
  }
  osc::ReceivedBundle bundle(packet);
  const uint64_t tag = bundle.TimeTag();
  if (tag != 1 && depth == 0) {
    const int64_t t = unix_us_of_time_tag(tag);
    if (std::llabs(t - capture_us) <= options_.max_timetag_skew_us) {
      capture_us = t;
      from_tag = true;
    } else {
      warn_once("timetag-skew", fmt::format("bundle time tags are {:.1f} s from this machine's clock: frames are stamped on receipt",
                                            static_cast<double>(t - capture_us) * 1e-6));
    }
  }
  for (auto it = bundle.ElementsBegin(); it != bundle.ElementsEnd(); ++it) {
    handle_packet(it->Contents(), static_cast<size_t>(it->Size()), depth + 1, capture_us, from_tag);
  }
}

void VmcReceiver::handle_message(const void* raw) {
  const auto& message = *static_cast<const osc::ReceivedMessage*>(raw);
  ++counters_.messages;
  const std::string_view address = message.AddressPattern();
  auto bad = [&](const char* what) {
    ++counters_.bad_arguments;
    const char* tags = message.TypeTags();  // null for a message without a type tag string
    warn_once(std::string("args:") + std::string(address),
              fmt::format("{}: {} (ignored; type tags '{}')", printable(address), what, printable(tags ? tags : "")));
  };
  auto begin = message.ArgumentsBegin();
  const auto end = message.ArgumentsEnd();
  // A frame's capture time is that of the first message that moves something after the last frame end.
  auto moved = [&] {
    if (!dirty_) {
      frame_capture_us_ = current_capture_us_;
      frame_from_tag_ = current_from_tag_;
    }
    dirty_ = true;
    in_bundle_moved_ = true;
  };

  if (address == "/VMC/Ext/Bone/Pos" || address == "/VMC/Ext/Root/Pos") {
    if (begin == end || !begin->IsString()) return bad("the first argument must be the bone name");
    const std::string_view name = begin->AsString();
    ++begin;
    const auto v = numbers(begin, end, 7);
    if (!v) return bad("needs a name and 7 numbers (position, rotation quaternion)");
    const auto rotation = from_unity_rotation((*v)[3], (*v)[4], (*v)[5], (*v)[6]);
    if (!all_finite(*v) || !rotation) {
      ++counters_.non_finite;
      warn_once("nonfinite", fmt::format("'{}': a non-finite, absurd or zero-length value (the last value is held; listed once)",
                                         printable(name)));
      return;
    }
    const Vec3d position = from_unity_position((*v)[0], (*v)[1], (*v)[2]);
    if (address == "/VMC/Ext/Root/Pos") {
      root_seen_ = true;
      root_position_ = position;
      root_rotation_ = *rotation;
      moved();
      return;
    }
    const int b = bone_index(name);
    if (b < 0) {
      if (is_ignored_bone(name)) {
        ++counters_.ignored_bones;
        warn_once("ignored-bones", "fingers, eyes and jaw have no SMPL-X body joint: ignored");
      } else {
        ++counters_.unknown_bones;
        list_once(unknown_bones_, name, "bones");
      }
      return;
    }
    Bone& bone = bones_[static_cast<size_t>(b)];
    if (!bone.seen) {
      bone.seen = true;
      bone.rest = position;
      if (rig_) build_rig();  // a bone that arrives late joins the rig
    }
    bone.position = position;
    bone.rotation = *rotation;
    moved();
    return;
  }
  if (address == "/VMC/Ext/Blend/Val") {
    if (begin == end || !begin->IsString()) return bad("the first argument must be the blendshape name");
    const std::string name = lower(begin->AsString());
    ++begin;
    const auto v = numbers(begin, end, 1);
    if (!v) return bad("needs a name and a value");
    if (!std::isfinite((*v)[0])) {
      ++counters_.non_finite;
      warn_once("nonfinite-blend", fmt::format("blendshape '{}': a non-finite value (the last value is held; listed once)", printable(name)));
      return;
    }
    if (expressions_.by_name.count(name) == 0) {
      list_once(unmapped_blends_, name, "blendshapes (no expression counterpart)");
      return;
    }
    blend_values_[name] = static_cast<float>(std::clamp((*v)[0], -10.0, 10.0));
    return;
  }
  if (address == "/VMC/Ext/Blend/Apply") {
    std::array<float, core::kNumExpression> e{};
    for (const auto& [name, value] : blend_values_) {
      for (const auto& t : expressions_.by_name.find(name)->second) e[static_cast<size_t>(t.index)] += t.weight * value;
    }
    for (float& x : e) x = std::clamp(x, -core::kMaxExpression, core::kMaxExpression);
    if (e != expression_) {
      expression_ = e;
      moved();
    }
    return;
  }
  if (address == "/VMC/Ext/OK") {
    sender_marks_frames_ = true;
    const auto v = numbers(begin, end, 1);
    if (v) {
      const bool loaded = (*v)[0] != 0;
      if (loaded && !loaded_) {
        // A new avatar on the sender's side: new bone lengths, so a new rig from what comes next.
        warn_once("reloaded", "the sender loaded an avatar: the rig is rebuilt from its bones (logged once)");
        for (Bone& b : bones_) b.seen = false;
        root_seen_ = false;
        rig_.reset();
      }
      loaded_ = loaded;
    }
    end_frame();
    return;
  }
  if (address == "/VMC/Ext/T") {
    sender_marks_frames_ = true;
    end_frame();
    return;
  }
  if (address.rfind("/VMC/Ext/", 0) == 0) {
    // The rest of the protocol (cameras, trackers, devices, settings): known, not ours to read.
    return;
  }
  ++counters_.unknown_addresses;
  list_once(unknown_addresses_, address, "OSC addresses");
}

void VmcReceiver::build_rig() {
  for (int b : kRequired) {
    if (!bones_[static_cast<size_t>(b)].seen) return;
  }
  std::vector<core::BvhJoint> joints;
  std::vector<int> rig_bone;
  std::vector<int> joint_of(static_cast<size_t>(kNumBones), -1);
  rig_has_root_ = root_seen_;
  if (rig_has_root_) {
    core::BvhJoint root;
    root.name = "VmcRoot";
    joints.push_back(root);
    rig_bone.push_back(-1);
  }
  for (int b = 0; b < kNumBones; ++b) {
    const Bone& bone = bones_[static_cast<size_t>(b)];
    if (!bone.seen) continue;
    core::BvhJoint j;
    j.name = kBones[b].name;
    int p = kBones[b].parent;
    while (p >= 0 && joint_of[static_cast<size_t>(p)] < 0) p = kBones[p].parent;
    j.parent = p >= 0 ? joint_of[static_cast<size_t>(p)] : (rig_has_root_ ? 0 : -1);
    for (int a = 0; a < 3; ++a) j.offset[static_cast<size_t>(a)] = bone.rest[a];
    joint_of[static_cast<size_t>(b)] = static_cast<int>(joints.size());
    joints.push_back(std::move(j));
    rig_bone.push_back(b);
  }
  core::BvhRetargetReport report;
  auto rig = core::RigRetarget::create(joints, target_rest_, &report);
  ++counters_.rig_builds;
  if (!rig) {
    warn_once("rig:" + rig.message(), fmt::format("the sender's skeleton cannot be retargeted: {}", rig.message()));
    return;
  }
  if (rig_) rig->continue_from(*rig_);
  for (const auto& w : report.warnings) warn_once("rigwarn:" + w, "skeleton: " + w);
  spdlog::info("vmc: skeleton of {} bones{} ({}, scale {:.3f})", rig_bone.size() - (rig_has_root_ ? 1 : 0),
               rig_has_root_ ? " under a root transform" : "", report.facing, report.scale);
  rig_ = std::move(*rig);
  rig_bone_ = std::move(rig_bone);
}

void VmcReceiver::end_frame() {
  if (!dirty_ || !loaded_) return;
  dirty_ = false;
  if (!rig_) build_rig();
  if (!rig_) {
    ++counters_.frames_without_rig;
    std::string missing;
    for (int b : kRequired) {
      if (!bones_[static_cast<size_t>(b)].seen) missing += fmt::format("{}{}", missing.empty() ? "" : ", ", kBones[b].name);
    }
    if (!missing.empty()) warn_once("waiting", fmt::format("waiting for the bones {} before the first frame (logged once)", missing));
    return;
  }
  if (root_seen_ && !rig_has_root_) build_rig();  // the root transform arrived after the bones
  const size_t n = rig_bone_.size();
  std::vector<Mat3d> rotation(n);
  std::vector<Vec3d> translation(n);
  for (size_t i = 0; i < n; ++i) {
    const int b = rig_bone_[i];
    if (b < 0) {
      rotation[i] = root_rotation_;
      translation[i] = root_position_;
    } else {
      const Bone& bone = bones_[static_cast<size_t>(b)];
      rotation[i] = bone.rotation;
      // The hips move; every other bone keeps its rest offset (senders repeat constant lengths).
      translation[i] = b == kHips ? bone.position : bone.rest;
    }
  }
  auto pose = rig_->pose(rotation, translation);
  if (!pose) {
    ++counters_.retarget_errors;
    warn_once("retarget", fmt::format("a frame could not be retargeted: {} (dropped; logged once)", pose.message()));
    return;
  }
  for (int e = 0; e < core::kNumExpression; ++e) (*pose)[static_cast<size_t>(core::kExpression + e)] = expression_[static_cast<size_t>(e)];
  ++counters_.frames;
  ready_ = VmcFrame{*pose, frame_capture_us_, frame_from_tag_};
}

std::optional<VmcFrame> VmcReceiver::take_frame(int64_t now_us) {
  if (dirty_ && !sender_marks_frames_ && now_us - last_feed_us_ >= options_.quiet_gap_us) end_frame();
  std::optional<VmcFrame> out;
  out.swap(ready_);
  return out;
}

}  // namespace splatcast::mocap
