// EasyMocap / ZJU-MoCap datasets → captures (see easymocap.h).
#include "splatcast/train/easymocap.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "splatcast/cli/args.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/core/text.h"
#include "splatcast/train/body_fit.h"
#include "splatcast/train/calibration.h"
#include "splatcast/train/import.h"
#include "splatcast/train/video.h"

namespace splatcast::train {

using core::make_error;
using core::Mat3d;
using core::Vec3d;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr int kBodyJoints = core::kNumPosedJoints;  // 22: SMPL's and SMPL-X's joints 0..21

// A value EasyMocap writes as [a, b, c] or [[a, b, c]]: the flat numbers, each finite.
core::Result<std::vector<double>> numbers(const json& v, const std::string& where, size_t max) {
  const json* list = &v;
  if (v.is_array() && v.size() == 1 && v[0].is_array()) list = &v[0];
  if (!list->is_array()) return make_error("{}: not a list of numbers", where);
  if (list->size() > max) return make_error("{}: {} values (at most {})", where, list->size(), max);
  std::vector<double> out;
  out.reserve(list->size());
  for (const auto& x : *list) {
    if (!x.is_number()) return make_error("{}: not a list of numbers", where);
    const double d = x.get<double>();
    if (!std::isfinite(d)) return make_error("{}: a value is not finite", where);
    out.push_back(d);
  }
  return out;
}

// Rows of [x, y, z] or [x, y, z, confidence], in metres.
core::Result<std::vector<std::array<double, 3>>> points(const json& v, const std::string& where, const SmplLimits& limits) {
  if (!v.is_array()) return make_error("{}: not a list of points", where);
  if (v.size() > limits.max_joints) return make_error("{}: {} points (at most {})", where, v.size(), limits.max_joints);
  std::vector<std::array<double, 3>> out;
  for (size_t i = 0; i < v.size(); ++i) {
    auto row = numbers(v[i], fmt::format("{}[{}]", where, i), 4);
    if (!row) return row.error();
    if (row->size() < 3) return make_error("{}[{}]: needs x, y, z", where, i);
    for (size_t k = 0; k < 3; ++k) {
      if (std::abs((*row)[k]) > limits.max_metres) return make_error("{}[{}]: {} m is beyond {} m", where, i, (*row)[k], limits.max_metres);
    }
    out.push_back({(*row)[0], (*row)[1], (*row)[2]});
  }
  return out;
}

core::Result<std::vector<const json*>> people_of(const json& j, const std::string& what, const SmplLimits& limits) {
  std::vector<const json*> out;
  if (j.is_object()) {
    out.push_back(&j);
  } else if (j.is_array()) {
    if (j.size() > limits.max_people) return make_error("{}: {} people (at most {})", what, j.size(), limits.max_people);
    for (const auto& p : j) {
      if (!p.is_object()) return make_error("{}: a person is not an object", what);
      out.push_back(&p);
    }
  } else {
    return make_error("{}: neither a person nor a list of people", what);
  }
  return out;
}

core::Result<int> person_id(const json& p, const std::string& where) {
  if (!p.contains("id")) return 0;
  if (!p["id"].is_number_integer() || p["id"].get<int64_t>() < 0 || p["id"].get<int64_t>() > 1'000'000) {
    return make_error("{}: 'id' must be an integer 0..1000000", where);
  }
  return static_cast<int>(p["id"].get<int64_t>());
}

core::Result<json> parse_bounded(std::string_view text, const std::string& what, const SmplLimits& limits) {
  if (text.size() > limits.max_bytes) return make_error("{}: {} bytes exceeds the limit of {}", what, text.size(), limits.max_bytes);
  json j = json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded()) return make_error("{}: not valid JSON", what);
  return j;
}

// A frame file's key: its number when the stem is digits (000012 and 12 are the same frame), else the stem.
std::string frame_key(const fs::path& file) {
  const std::string stem = file.stem().string();
  const bool digits = !stem.empty() && stem.size() <= 15 && std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; });
  return digits ? fmt::format("{:015d}", std::stoll(stem)) : "~" + stem;
}

bool has_ext(const fs::path& p, std::initializer_list<const char*> exts) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return std::any_of(exts.begin(), exts.end(), [&](const char* x) { return e == x; });
}

// key → file of a folder's frames with one of `exts`; an error when two files claim one frame.
core::Result<std::map<std::string, fs::path>> frame_files(const fs::path& dir, std::initializer_list<const char*> exts) {
  std::map<std::string, fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file() || !has_ext(e.path(), exts)) continue;
    auto [it, fresh] = out.emplace(frame_key(e.path()), e.path());
    if (!fresh) return make_error("{}: {} and {} are the same frame", dir.string(), it->second.filename().string(), e.path().filename().string());
    if (out.size() > 1'000'000) return make_error("{}: more than a million files", dir.string());
  }
  if (ec) return make_error("{}: cannot list ({})", dir.string(), ec.message());
  return out;
}

Mat3d rotation(const double* w) { return core::rodrigues(Vec3d(w[0], w[1], w[2])); }

// The global rotation of each body joint (0..21) in the dataset's world.
std::array<Mat3d, kBodyJoints> global_rotations(const SmplPerson& p) {
  std::array<Mat3d, kBodyJoints> g;
  g[0] = rotation(p.rh.data()) * rotation(&p.poses[0]);
  for (int j = 1; j < kBodyJoints; ++j) g[static_cast<size_t>(j)] = g[static_cast<size_t>(core::kSmplxParents[static_cast<size_t>(j)])] * rotation(&p.poses[static_cast<size_t>(3 * j)]);
  return g;
}

}  // namespace

namespace {

// One file's people, each filled by `fill(person json, where, person)` after its id.
template <class Fill>
core::Result<std::vector<SmplPerson>> parse_people(std::string_view text, const std::string& what, const SmplLimits& limits, Fill&& fill) try {
  auto j = parse_bounded(text, what, limits);
  if (!j) return j.error();
  auto people = people_of(*j, what, limits);
  if (!people) return people.error();
  std::vector<SmplPerson> out;
  for (size_t i = 0; i < people->size(); ++i) {
    const json& pj = *(*people)[i];
    const std::string where = fmt::format("{}: person {}", what, i);
    SmplPerson p;
    auto id = person_id(pj, where);
    if (!id) return id.error();
    p.id = *id;
    if (auto s = fill(pj, where, p); !s) return s.error();
    out.push_back(std::move(p));
  }
  return out;
} catch (const std::exception& e) {
  return make_error("{}: {}", what, e.what());
}

}  // namespace

core::Result<std::vector<SmplPerson>> parse_smpl_json(std::string_view text, const std::string& what, const SmplLimits& limits) {
  return parse_people(text, what, limits, [&](const json& pj, const std::string& where, SmplPerson& p) -> core::Status {
    for (const char* key : {"Rh", "Th", "poses"}) {
      if (!pj.contains(key)) return make_error("{}: no '{}'", where, key);
    }
    auto rh = numbers(pj["Rh"], where + ": 'Rh'", 3);
    auto th = numbers(pj["Th"], where + ": 'Th'", 3);
    auto poses = numbers(pj["poses"], where + ": 'poses'", limits.max_pose_values);
    if (!rh) return rh.error();
    if (!th) return th.error();
    if (!poses) return poses.error();
    if (rh->size() != 3 || th->size() != 3) return make_error("{}: 'Rh' and 'Th' need 3 values each", where);
    for (size_t k = 0; k < 3; ++k) {
      if (std::abs((*th)[k]) > limits.max_metres) return make_error("{}: 'Th' {} m is beyond {} m", where, (*th)[k], limits.max_metres);
      if (std::abs((*rh)[k]) > 100) return make_error("{}: 'Rh' is not an axis-angle (|{}| > 100)", where, (*rh)[k]);
    }
    if (poses->size() < 3 * kBodyJoints) {
      return make_error("{}: 'poses' has {} values; SMPL's 72 or SMPL-X's 66 or more (the global orientation and 21 body joints) are needed", where,
                        poses->size());
    }
    for (double v : *poses) {
      if (std::abs(v) > 100) return make_error("{}: 'poses' holds {}, not an axis-angle", where, v);
    }
    std::copy(rh->begin(), rh->end(), p.rh.begin());
    std::copy(th->begin(), th->end(), p.th.begin());
    p.poses = std::move(*poses);
    for (const char* key : {"joints", "keypoints3d"}) {
      if (!pj.contains(key)) continue;
      auto pts = points(pj[key], fmt::format("{}: '{}'", where, key), limits);
      if (!pts) return pts.error();
      p.joints = std::move(*pts);
      break;
    }
    return core::ok_status();
  });
}

core::Result<std::vector<SmplPerson>> parse_joints_json(std::string_view text, const std::string& what, const SmplLimits& limits) {
  return parse_people(text, what, limits, [&](const json& pj, const std::string& where, SmplPerson& p) -> core::Status {
    const char* key = pj.contains("keypoints3d") ? "keypoints3d" : "joints";
    if (!pj.contains(key)) return make_error("{}: no 'keypoints3d'", where);
    auto pts = points(pj[key], fmt::format("{}: '{}'", where, key), limits);
    if (!pts) return pts.error();
    p.joints = std::move(*pts);
    return core::ok_status();
  });
}

core::Result<Mat3d> world_to_ours(const std::string& up) {
  Mat3d m;
  if (up == "z") return z_up_to_y_up();
  if (up == "y") return Mat3d(Mat3d::Identity());
  if (up == "-y") {
    m << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // turned half a turn about x
    return m;
  }
  return make_error("the world's up axis must be z, y or -y (got '{}')", core::printable(up));
}

core::Result<EasyMocapReport> import_easymocap(const EasyMocapOptions& o, const std::function<void(const std::string&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  EasyMocapReport report;
  report.output = o.output;
  std::error_code ec;
  if (o.output.empty()) return make_error("easymocap: no output folder");
  if (!(o.scale > 0.01 && o.scale <= 1.0)) return make_error("easymocap: scale {} is outside (0.01, 1]", o.scale);
  if (o.step < 1 || o.first < 0 || o.count < 0) return make_error("easymocap: first, count and step must be non-negative (step at least 1)");
  if (fs::exists(o.output, ec) && !o.overwrite) return make_error("{}: already exists (choose another folder, or overwrite it)", o.output.string());
  auto to_ours = world_to_ours(o.up);
  if (!to_ours) return to_ours.error();
  const fs::path& d = o.dataset;
  if (!fs::is_directory(d, ec)) return make_error("{}: not a folder", d.string());

  // Where things are: the options', else the layout's first that exists.
  auto first_folder = [&](const fs::path& given, std::initializer_list<const char*> names) -> fs::path {
    if (!given.empty()) return given;
    for (const char* n : names) {
      if (fs::is_directory(d / n, ec)) return d / n;
    }
    return {};
  };
  const fs::path images_dir = d / "images";
  if (!fs::is_directory(images_dir, ec)) return make_error("{}: no images/ folder (images/<camera>/<frame>.jpg)", d.string());
  const fs::path masks_dir = first_folder(o.masks, {"mask", "mask_cihp", "masks"});
  if (masks_dir.empty()) return make_error("{}: no mask/ or mask_cihp/ folder: the subject's masks are needed (mask/<camera>/<frame>.png)", d.string());
  const fs::path params_dir =
      first_folder(o.params, {"output-smpl-3d/smpl", "output-smpl-3d/smplx", "output/smpl", "output/smplx", "smpl", "smplx", "params", "new_params"});
  if (params_dir.empty()) return make_error("{}: no SMPL parameters (output-smpl-3d/smpl/<frame>.json, or name the folder)", d.string());
  const fs::path joints_dir = first_folder(o.joints, {"joints"});
  for (const fs::path* given : {&o.params, &o.masks, &o.joints}) {
    if (!given->empty() && !fs::is_directory(*given, ec)) return make_error("{}: not a folder", given->string());
  }

  // Cameras: the calibration's, each with an image folder (sizes from its first image).
  std::map<std::string, std::map<std::string, fs::path>> images;  // camera → frame key → file
  ImageSizes sizes;
  for (const auto& e : fs::directory_iterator(images_dir, ec)) {
    if (!e.is_directory()) continue;
    const std::string id = e.path().filename().string();
    auto files = frame_files(e.path(), {".jpg", ".jpeg", ".png"});
    if (!files) return files.error();
    if (files->empty()) continue;
    auto first = read_image_file(files->begin()->second);
    if (!first) return first.error();
    sizes[id] = {first->width, first->height};
    images[id] = std::move(*files);
  }
  if (ec) return make_error("{}: cannot list ({})", images_dir.string(), ec.message());
  auto calibrated = read_calibration(d / "intri.yml", sizes);
  if (!calibrated) return calibrated.error();
  std::vector<const CalibratedCamera*> cams;
  for (const auto& c : *calibrated) {
    const bool wanted = o.cameras.empty() || std::find(o.cameras.begin(), o.cameras.end(), c.name) != o.cameras.end();
    if (!wanted) continue;
    if (!images.count(c.name)) {
      if (!o.cameras.empty()) return make_error("camera '{}' has no images in {}", core::printable(c.name), images_dir.string());
      report.warnings.push_back(fmt::format("camera '{}' is calibrated but has no images: left out", core::printable(c.name)));
      continue;
    }
    if (!valid_camera_id(c.name)) return make_error("camera name '{}' cannot be a folder name (1-64 of A-Z a-z 0-9 _ -)", core::printable(c.name));
    cams.push_back(&c);
  }
  for (const auto& id : o.cameras) {
    if (std::none_of(cams.begin(), cams.end(), [&](const CalibratedCamera* c) { return c->name == id; })) {
      return make_error("camera '{}' is not in {}", core::printable(id), (d / "intri.yml").string());
    }
  }
  for (const auto& entry : images) {
    const std::string& id = entry.first;
    if (std::none_of(calibrated->begin(), calibrated->end(), [&](const CalibratedCamera& c) { return c.name == id; })) {
      report.warnings.push_back(fmt::format("images/{} is not a calibrated camera: left out", core::printable(id)));
    }
  }
  if (cams.empty()) return make_error("{}: no calibrated camera has images", d.string());

  // Frames: those every camera and the parameters have, in order; then --frames/--step.
  auto params = frame_files(params_dir, {".json"});
  if (!params) return params.error();
  if (params->empty()) {
    auto npy = frame_files(params_dir, {".npy"});
    if (npy && !npy->empty()) {
      return make_error("{}: ZJU-MoCap's .npy parameters are pickled Python: convert them to EasyMocap's JSON (per frame [{{\"id\": 0, \"Rh\": …, \"Th\": …, \"poses\": …}}])",
                        params_dir.string());
    }
    return make_error("{}: no <frame>.json parameters", params_dir.string());
  }
  std::vector<std::string> keys;
  size_t dropped = 0;
  for (const auto& [key, file] : *params) {
    bool everywhere = true;
    for (const auto* c : cams) everywhere = everywhere && images[c->name].count(key);
    if (everywhere) keys.push_back(key);
    else ++dropped;
  }
  if (dropped) report.warnings.push_back(fmt::format("{} parameter file(s) have no image in some camera: those frames are left out", dropped));
  std::vector<std::string> chosen_keys;
  for (size_t k = static_cast<size_t>(o.first); k < keys.size(); k += static_cast<size_t>(o.step)) {
    if (o.count && chosen_keys.size() >= static_cast<size_t>(o.count)) break;
    chosen_keys.push_back(keys[k]);
  }
  if (chosen_keys.empty()) return make_error("{}: no frame has images in every camera and parameters (from frame {})", d.string(), o.first);
  if (o.held_out_frames < 0 || static_cast<size_t>(o.held_out_frames) >= chosen_keys.size()) {
    return make_error("{} held-out frames of {} leave none to train on", o.held_out_frames, chosen_keys.size());
  }

  // Each frame's person: parameters (and joints).
  std::vector<SmplPerson> body;
  std::optional<int> subject = o.person;
  size_t crowded = 0, body25 = 0;
  for (const auto& key : chosen_keys) {
    const fs::path file = params->at(key);
    auto bytes = core::read_file_bytes(file, SmplLimits{}.max_bytes, "parameters");
    if (!bytes) return bytes.error();
    auto people = parse_smpl_json(std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()), file.string());
    if (!people) return people.error();
    if (people->empty()) return make_error("{}: no person", file.string());
    if (!subject) subject = std::min_element(people->begin(), people->end(), [](const SmplPerson& a, const SmplPerson& b) { return a.id < b.id; })->id;
    if (people->size() > 1) ++crowded;
    auto it = std::find_if(people->begin(), people->end(), [&](const SmplPerson& p) { return p.id == *subject; });
    if (it == people->end()) return make_error("{}: no person with id {} (the subject)", file.string(), *subject);
    SmplPerson p = *it;
    if (p.joints.empty() && !joints_dir.empty()) {
      const fs::path jf = joints_dir / file.filename();
      if (fs::exists(jf, ec)) {
        auto jb = core::read_file_bytes(jf, SmplLimits{}.max_bytes, "joints");
        if (!jb) return jb.error();
        auto jp = parse_joints_json(std::string_view(reinterpret_cast<const char*>(jb->data()), jb->size()), jf.string());
        if (!jp) return jp.error();
        auto jt = std::find_if(jp->begin(), jp->end(), [&](const SmplPerson& q) { return q.id == *subject; });
        if (jt != jp->end()) p.joints = jt->joints;
      }
    }
    if (p.joints.size() == 25) {  // OpenPose BODY25 (EasyMocap's keypoints3d): not SMPL's joints
      ++body25;
      p.joints.clear();
    } else if (!p.joints.empty() && p.joints.size() != 22 && p.joints.size() != 24 && p.joints.size() != 55 && p.joints.size() != 127) {
      return make_error("{}: {} joints: SMPL's 24, SMPL-X's 55 (or 127) or the 22 body joints were expected", file.string(), p.joints.size());
    }
    body.push_back(std::move(p));
  }
  if (crowded) report.warnings.push_back(fmt::format("{} frame(s) hold more than one person: person {} is the subject", crowded, *subject));
  if (body25) report.warnings.push_back(fmt::format("{} frame(s) give OpenPose BODY25 keypoints, not SMPL joints: not used", body25));

  // The subject's rest skeleton: each bone in its parent's frame, median over the frames with joints.
  const Mat3d& m = *to_ours;
  const std::vector<float> standard = core::standard_rest_joints();
  std::vector<float> joint_rest;
  std::array<std::vector<double>, 3 * kBodyJoints> offsets;
  for (const auto& p : body) {
    if (p.joints.empty()) continue;
    const auto g = global_rotations(p);
    for (int j = 1; j < kBodyJoints; ++j) {
      const int parent = core::kSmplxParents[static_cast<size_t>(j)];
      const auto& a = p.joints[static_cast<size_t>(parent)];
      const auto& b = p.joints[static_cast<size_t>(j)];
      const Vec3d local = g[static_cast<size_t>(parent)].transpose() * Vec3d(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
      for (int k = 0; k < 3; ++k) offsets[static_cast<size_t>(3 * j + k)].push_back(local[k]);
    }
  }
  const size_t with_joints = offsets[3].size();
  if (with_joints) {
    std::vector<float> body22(3 * kBodyJoints, 0.0f);
    for (int j = 1; j < kBodyJoints; ++j) {
      const int parent = core::kSmplxParents[static_cast<size_t>(j)];
      for (int k = 0; k < 3; ++k) {
        body22[static_cast<size_t>(3 * j + k)] = body22[static_cast<size_t>(3 * parent + k)] + static_cast<float>(cli::percentile(offsets[static_cast<size_t>(3 * j + k)], 0.5));
      }
    }
    stand_on_floor(body22, leg_length(body22) / leg_length(standard));  // scaled by the legs
    joint_rest = complete_rest_skeleton(body22);
    report.measured_skeleton = true;
    if (with_joints < body.size()) report.warnings.push_back(fmt::format("{} of {} frames give joints: the skeleton is measured on those", with_joints, body.size()));
  } else {
    report.warnings.push_back(
        "no SMPL joints in the dataset: the built-in skeleton, and the pelvis placed by SMPL's mean template (a few cm off for other body shapes)");
  }
  const std::vector<float>& rest = joint_rest.empty() ? standard : joint_rest;
  const Vec3d pelvis_rest(rest[0], rest[1], rest[2]);

  // Each frame's pose in our world.
  Capture c;
  c.name = o.name.empty() ? d.filename().string() : o.name;
  c.source = o.source;
  c.joint_rest = joint_rest;
  std::vector<double> joint_errors;
  double upright = 0;
  for (size_t k = 0; k < body.size(); ++k) {
    const SmplPerson& p = body[k];
    CaptureFrame f;
    f.index = static_cast<uint32_t>(k);
    const Mat3d root = m * rotation(p.rh.data()) * rotation(&p.poses[0]);
    upright += root(1, 1);
    const Vec3d w = core::axis_angle_from_matrix(root);
    const Vec3d pelvis_world = p.joints.empty() ? Vec3d(rotation(p.rh.data()) * Vec3d(kSmplTemplatePelvis[0], kSmplTemplatePelvis[1], kSmplTemplatePelvis[2]) +
                                                        Vec3d(p.th[0], p.th[1], p.th[2]))
                                                : Vec3d(p.joints[0][0], p.joints[0][1], p.joints[0][2]);
    const Vec3d t = m * pelvis_world - pelvis_rest;
    f.pose.fill(0.0f);
    for (int i = 0; i < 3; ++i) {
      f.pose[static_cast<size_t>(i)] = static_cast<float>(t[i]);
      f.pose[static_cast<size_t>(3 + i)] = static_cast<float>(w[i]);
    }
    for (size_t i = 3; i < 3 * kBodyJoints; ++i) f.pose[3 + i] = static_cast<float>(p.poses[i]);
    if (!p.joints.empty()) {  // how well our skeleton and pose land on the dataset's joints
      std::vector<core::Affine34> skin(core::kNumJoints);
      std::vector<core::Mat34d> global(core::kNumJoints);
      core::forward_kinematics(f.pose, core::kSmplxParents, rest, skin, global);
      for (int j = 0; j < kBodyJoints; ++j) {
        const auto& q = p.joints[static_cast<size_t>(j)];
        joint_errors.push_back((global[static_cast<size_t>(j)].col(3) - m * Vec3d(q[0], q[1], q[2])).norm());
      }
    }
    c.frames.push_back(f);
    if (k + static_cast<size_t>(o.held_out_frames) >= body.size()) c.held_out_frames.insert(f.index);
  }
  report.upright = upright / static_cast<double>(body.size());
  report.joint_error_mm = 1000 * cli::percentile(joint_errors, 0.5);
  if (report.upright < 0.5) {
    report.warnings.push_back(fmt::format("the body is not upright in our world (its up axis {:.2f} along +Y on average): is the dataset's up axis --up {}?",
                                          report.upright, o.up == "z" ? "y or -y" : "z"));
  }

  // Cameras and pictures.
  for (const auto& id : o.held_out_cameras) {
    if (std::none_of(cams.begin(), cams.end(), [&](const CalibratedCamera* cc) { return cc->name == id; })) {
      return make_error("held-out camera '{}' is not among the imported cameras", core::printable(id));
    }
    c.held_out_cameras.insert(id);
  }
  if (c.held_out_cameras.size() >= cams.size()) return make_error("every camera is held out: nothing to train on");
  const fs::path tmp = temporary_folder_for(o.output, "writing");
  TemporaryFolder guard{tmp};
  c.dir = tmp;
  for (const auto* cal : cams) c.cameras.push_back({cal->name, camera_in_our_world(scaled_camera(cal->camera, o.scale), m)});
  for (size_t ci = 0; ci < cams.size(); ++ci) {
    const CalibratedCamera& cal = *cams[ci];
    const core::Camera& out_cam = c.cameras[ci].camera;
    const Undistorter undistort(cal.camera, cal.distortion, scaled_camera(cal.camera, o.scale));
    fs::create_directories(tmp / "images" / cal.name, ec);
    fs::create_directories(tmp / "masks" / cal.name, ec);
    if (ec) return make_error("{}: {}", tmp.string(), ec.message());
    auto mask_files = frame_files(masks_dir / cal.name, {".png", ".jpg", ".jpeg"});
    if (!mask_files) return mask_files.error();
    size_t empty_masks = 0;
    for (size_t k = 0; k < chosen_keys.size(); ++k) {
      const fs::path& image_file = images[cal.name].at(chosen_keys[k]);
      auto img = read_image_file(image_file);
      if (!img) return img.error();
      if (img->width != cal.camera.width || img->height != cal.camera.height) {
        return make_error("camera '{}', {}: {}x{}, its calibration's (or first image's) {}x{}", cal.name, image_file.string(), img->width, img->height,
                          cal.camera.width, cal.camera.height);
      }
      auto mf = mask_files->find(chosen_keys[k]);
      if (mf == mask_files->end()) return make_error("camera '{}': no mask for {} in {}", cal.name, image_file.filename().string(), (masks_dir / cal.name).string());
      std::string codec;
      auto mask = read_image_file(mf->second, &codec);
      if (!mask) return mask.error();
      if (mask->width != img->width || mask->height != img->height) {
        return make_error("camera '{}': {} is {}x{}, its image {}x{}", cal.name, mf->second.string(), mask->width, mask->height, img->width, img->height);
      }
      // Non-zero is the person (JPEG masks: above the middle, their edges ring).
      const int threshold = codec == "mjpeg" ? 127 : 0;
      for (size_t px = 0; px < mask->pixels.size(); px += 3) {
        const int v = std::max({mask->pixels[px], mask->pixels[px + 1], mask->pixels[px + 2]});
        mask->pixels[px] = mask->pixels[px + 1] = mask->pixels[px + 2] = v > threshold ? 255 : 0;
      }
      const core::ImageRGB8 picture = undistort.apply(*img);
      core::ImageRGB8 cover = undistort.apply(*mask);
      core::ImageRGB8 composite = picture;
      size_t covered = 0;
      for (size_t px = 0; px < cover.pixels.size(); px += 3) {
        const bool in = cover.pixels[px] >= 128;
        covered += in;
        for (size_t ch = 0; ch < 3; ++ch) {
          cover.pixels[px + ch] = in ? 255 : 0;
          if (!in) composite.pixels[px + ch] = 255;
        }
      }
      empty_masks += covered == 0;
      if (composite.width != out_cam.width || composite.height != out_cam.height) return make_error("camera '{}': internal size mismatch", cal.name);
      if (auto st = core::write_png(c.image_path(cal.name, static_cast<uint32_t>(k)), composite); !st) return make_error("camera '{}': {}", cal.name, st.message());
      if (auto st = core::write_png(c.mask_path(cal.name, static_cast<uint32_t>(k)), cover); !st) return make_error("camera '{}': {}", cal.name, st.message());
    }
    if (empty_masks) report.warnings.push_back(fmt::format("camera '{}': {} frame(s) with an empty mask (the subject out of view)", cal.name, empty_masks));
    say(fmt::format("easymocap: camera {} ({}x{} → {}x{}): {} frames", cal.name, cal.camera.width, cal.camera.height, out_cam.width, out_cam.height,
                    chosen_keys.size()));
  }
  if (auto st = write_capture_json(c); !st) return st.error();
  if (auto st = move_folder_into_place(tmp, o.output, o.overwrite); !st) return st.error();
  guard.release();
  report.cameras = c.cameras.size();
  report.frames = c.frames.size();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace splatcast::train
