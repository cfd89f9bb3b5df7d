// The EasyMocap / ZJU-MoCap importer (issue 24) on a fixture in that layout written here (the
// datasets themselves are not redistributable): a body of known skeleton and poses in a Z-up world
// as SMPL parameters (Rh, Th, 72 poses) and SMPL joints, three calibrated cameras (one with lens
// distortion) in intri.yml / extri.yml, JPEG images, CIHP-style label masks, a second person in one
// frame. The capture must put that body where the dataset says, on its own skeleton.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <random>

#include "core/test_support.h"
#include "train/opencv_yml.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/train/body_fit.h"
#include "splatcast/train/calibration.h"
#include "splatcast/train/easymocap.h"
#include "splatcast/train/video.h"

using namespace splatcast;
using namespace splatcast::train;
using core::Mat3d;
using core::Vec3d;
namespace fs = std::filesystem;

namespace {

constexpr int kFrames = 5, kWidth = 96, kHeight = 128;

using test::yml_matrix;

std::string list(const double* v, size_t n) {
  std::string s = "[[";
  for (size_t i = 0; i < n; ++i) s += fmt::format("{:.17g}{}", v[i], i + 1 < n ? ", " : "]]");
  return s;
}

struct Fixture {
  fs::path dir;
  std::vector<float> rest;  // the subject's rest joints in SMPL's frame (pelvis at the template's)
  std::vector<std::array<Vec3d, 22>> joints;  // per frame, the world (Z up)
  std::vector<std::array<double, 3>> rh, th;
  std::vector<std::array<double, 72>> poses;
  std::vector<core::Camera> cameras;  // the world's (Z up), OpenCV axes
  std::vector<LensDistortion> lenses;
};

// Where a world point lands in a fixture camera's picture (through its lens).
std::array<double, 2> project(const core::Camera& c, const LensDistortion& d, const Vec3d& p) {
  const auto& r = c.rotation;
  const double x = r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + c.translation[0];
  const double y = r[3] * p[0] + r[4] * p[1] + r[5] * p[2] + c.translation[1];
  const double z = r[6] * p[0] + r[7] * p[1] + r[8] * p[2] + c.translation[2];
  const auto n = distort_normalized(d, x / z, y / z);
  return {c.fx * n[0] + c.cx, c.fy * n[1] + c.cy};
}

Fixture write_fixture(const std::string& tag) {
  Fixture f;
  f.dir = test::temp_dir("easymocap-" + tag);
  // The subject: the built-in skeleton 8% taller, moved so its pelvis is SMPL's template pelvis.
  f.rest = core::standard_rest_joints();
  const Vec3d p0(f.rest[0], f.rest[1], f.rest[2]);
  for (size_t j = 0; j < f.rest.size() / 3; ++j) {
    for (int k = 0; k < 3; ++k) f.rest[3 * j + k] = static_cast<float>(1.08 * (f.rest[3 * j + k] - p0[k]) + kSmplTemplatePelvis[static_cast<size_t>(k)]);
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-0.3, 0.3);
  const Mat3d stand = core::rodrigues(Vec3d(M_PI / 2, 0, 0));  // SMPL's +Y up onto the world's +Z
  for (int i = 0; i < kFrames; ++i) {
    std::array<double, 72> pose{};
    pose[0] = 0.05;
    pose[1] = 0.1 * i;  // a global orientation on top of Rh: the two compose
    for (size_t k = 3; k < 66; ++k) pose[k] = angle(rng);
    const Vec3d rh = core::axis_angle_from_matrix(core::rodrigues(Vec3d(0, 0, 0.4 + 0.2 * i)) * stand);
    const std::array<double, 3> th = {0.3 + 0.05 * i, -0.2, 1.2};
    core::PoseParams fk{};
    for (size_t k = 0; k < 66; ++k) fk[3 + k] = static_cast<float>(pose[k]);
    std::vector<core::Affine34> skin(core::kNumJoints);
    std::vector<core::Mat34d> global(core::kNumJoints);
    core::forward_kinematics(fk, core::kSmplxParents, f.rest, skin, global);
    std::array<Vec3d, 22> world;
    for (size_t j = 0; j < 22; ++j) world[j] = core::rodrigues(rh) * global[j].col(3) + Vec3d(th[0], th[1], th[2]);
    f.joints.push_back(world);
    f.rh.push_back({rh[0], rh[1], rh[2]});
    f.th.push_back(th);
    f.poses.push_back(pose);
  }
  // Three cameras around the subject, built in our Y-up world and written in the dataset's Z-up one.
  const Mat3d to_ours = z_up_to_y_up();
  std::string intri = "%YAML:1.0\n---\nnames:\n", extri = "%YAML:1.0\n---\n";
  const char* names[] = {"01", "02", "03"};
  for (int c = 0; c < 3; ++c) {
    const double a = 2.1 * c;
    const Vec3d centre = to_ours * Vec3d(0.4, -0.2, 1.0);
    core::Camera cam = core::Camera::look_at({centre[0] + 3.2 * std::sin(a), 1.0, centre[2] + 3.2 * std::cos(a)}, {centre[0], centre[1], centre[2]},
                                             kWidth, kHeight, 42);
    Mat3d r;
    for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = cam.rotation[static_cast<size_t>(i)];
    const Mat3d in_file = r * to_ours;  // x_cam = R_ours·(M·x_file) + t
    for (int i = 0; i < 9; ++i) cam.rotation[static_cast<size_t>(i)] = in_file(i / 3, i % 3);
    LensDistortion lens;
    if (c == 1) lens.k1 = -0.12, lens.p1 = 0.002;
    f.cameras.push_back(cam);
    f.lenses.push_back(lens);
    intri += fmt::format("   - \"{}\"\n", names[c]);
    extri += yml_matrix(fmt::format("Rot_{}", names[c]), 3, 3, std::vector<double>(cam.rotation.begin(), cam.rotation.end()));
    extri += yml_matrix(fmt::format("T_{}", names[c]), 3, 1, {cam.translation[0], cam.translation[1], cam.translation[2]});
  }
  for (int c = 0; c < 3; ++c) {
    const auto& cam = f.cameras[static_cast<size_t>(c)];
    const auto& l = f.lenses[static_cast<size_t>(c)];
    intri += yml_matrix(fmt::format("K_{}", names[c]), 3, 3, {cam.fx, 0, cam.cx - 0.5, 0, cam.fy, cam.cy - 0.5, 0, 0, 1});
    intri += yml_matrix(fmt::format("dist_{}", names[c]), 1, 5, {l.k1, l.k2, l.p1, l.p2, l.k3});
  }
  std::ofstream(f.dir / "intri.yml") << intri;
  std::ofstream(f.dir / "extri.yml") << extri;
  // Pictures: a grey room, the body as coloured discs on its joints, a bystander in the corner.
  // Masks: label 14 (CIHP's) under the discs, 0 elsewhere — the bystander is not in them.
  for (int c = 0; c < 3; ++c) {
    fs::create_directories(f.dir / "images" / names[c]);
    fs::create_directories(f.dir / "mask_cihp" / names[c]);
    for (int i = 0; i < kFrames; ++i) {
      core::ImageRGB8 img{kWidth, kHeight, std::vector<uint8_t>(size_t{kWidth} * kHeight * 3, 90)};
      core::ImageRGB8 mask{kWidth, kHeight, std::vector<uint8_t>(size_t{kWidth} * kHeight * 3, 0)};
      auto disc = [&](std::array<double, 2> at, double radius, std::array<uint8_t, 3> colour, bool subject) {
        for (int v = 0; v < kHeight; ++v) {
          for (int u = 0; u < kWidth; ++u) {
            if (std::hypot(u + 0.5 - at[0], v + 0.5 - at[1]) > radius) continue;
            const size_t p = (size_t(v) * kWidth + u) * 3;
            for (int ch = 0; ch < 3; ++ch) img.pixels[p + ch] = colour[static_cast<size_t>(ch)];
            if (subject) mask.pixels[p] = mask.pixels[p + 1] = mask.pixels[p + 2] = 14;
          }
        }
      };
      for (size_t j = 0; j < 22; ++j) {
        disc(project(f.cameras[static_cast<size_t>(c)], f.lenses[static_cast<size_t>(c)], f.joints[static_cast<size_t>(i)][j]), 4.5,
             {static_cast<uint8_t>(40 + 9 * j), 200, static_cast<uint8_t>(220 - 8 * j)}, true);
      }
      disc({4, 4}, 6, {230, 30, 30}, false);
      const auto jpeg = write_jpeg(img, f.dir / "images" / names[c] / fmt::format("{:06d}.jpg", i));
      EXPECT_TRUE(jpeg) << jpeg.message();
      EXPECT_TRUE(core::write_png(f.dir / "mask_cihp" / names[c] / fmt::format("{:06d}.png", i), mask));
    }
  }
  // Parameters and joints, EasyMocap's files; frame 2 also holds a second person (id 1, listed first).
  fs::create_directories(f.dir / "output-smpl-3d" / "smpl");
  fs::create_directories(f.dir / "joints");
  for (int i = 0; i < kFrames; ++i) {
    const auto& pose = f.poses[static_cast<size_t>(i)];
    std::string people = "[\n";
    if (i == 2) {
      const double far_th[3] = {5, 5, 0}, zero[72] = {};
      people += fmt::format("{{\"id\": 1, \"Rh\": {}, \"Th\": {}, \"poses\": {}, \"shapes\": [[0]]}},\n", list(zero, 3), list(far_th, 3), list(zero, 72));
    }
    people += fmt::format("{{\"id\": 0, \"Rh\": {}, \"Th\": {}, \"poses\": {}, \"shapes\": {}}}\n]\n", list(f.rh[static_cast<size_t>(i)].data(), 3),
                          list(f.th[static_cast<size_t>(i)].data(), 3), list(pose.data(), 72), "[[0.1, -0.2, 0, 0, 0, 0, 0, 0, 0, 0]]");
    std::ofstream(f.dir / "output-smpl-3d" / "smpl" / fmt::format("{:06d}.json", i)) << people;
    std::string rows;
    for (size_t j = 0; j < 24; ++j) {  // SMPL's 24: the hands (22, 23) a little past the wrists
      const Vec3d& q = f.joints[static_cast<size_t>(i)][j < 22 ? j : j - 2];
      rows += fmt::format("[{:.17g}, {:.17g}, {:.17g}, 1.0]{}", q[0], q[1] + (j < 22 ? 0 : 0.08), q[2], j + 1 < 24 ? ", " : "");
    }
    std::ofstream(f.dir / "joints" / fmt::format("{:06d}.json", i)) << "[{\"id\": 0, \"keypoints3d\": [" << rows << "]}]\n";
  }
  return f;
}

bool has_warning(const EasyMocapReport& r, const std::string& text) {
  return std::any_of(r.warnings.begin(), r.warnings.end(), [&](const std::string& w) { return w.find(text) != std::string::npos; });
}

// The body's joints as our forward kinematics puts them for a capture frame.
std::vector<Vec3d> posed_joints(const core::PoseParams& pose, const std::vector<float>& rest) {
  std::vector<core::Affine34> skin(core::kNumJoints);
  std::vector<core::Mat34d> global(core::kNumJoints);
  core::forward_kinematics(pose, core::kSmplxParents, rest, skin, global);
  std::vector<Vec3d> out;
  for (int j = 0; j < 22; ++j) out.push_back(global[static_cast<size_t>(j)].col(3));
  return out;
}

std::array<double, 2> project_ours(const core::Camera& c, const Vec3d& p) {
  return project(c, LensDistortion{}, p);
}

}  // namespace

TEST(EasyMocap, TheDatasetsBodyLandsWhereItSaysOnItsOwnSkeleton) {
  const Fixture f = write_fixture("good");
  EasyMocapOptions o;
  o.dataset = f.dir;
  o.output = f.dir.parent_path() / (f.dir.filename().string() + "-capture");
  o.overwrite = true;
  o.scale = 1.0;
  o.held_out_cameras = {"03"};
  o.held_out_frames = 1;
  o.source = "a fixture written by test_easymocap";
  auto r = import_easymocap(o);
  ASSERT_TRUE(r) << r.message();
  EXPECT_EQ(r->cameras, 3u);
  EXPECT_EQ(r->frames, size_t{kFrames});
  EXPECT_TRUE(r->measured_skeleton);
  EXPECT_LT(r->joint_error_mm, 1.0);
  EXPECT_GT(r->upright, 0.8);
  EXPECT_TRUE(has_warning(*r, "1 frame(s) hold more than one person: person 0 is the subject"));

  auto cap = load_capture(o.output);
  ASSERT_TRUE(cap) << cap.message();
  EXPECT_EQ(cap->source, o.source);
  EXPECT_EQ(cap->held_out_cameras, std::set<std::string>{"03"});
  EXPECT_EQ(cap->held_out_frames, std::set<uint32_t>{kFrames - 1});
  ASSERT_EQ(cap->joint_rest.size(), size_t{3 * core::kNumJoints});
  // The subject's bones, measured from the joints: the fixture's (8% taller than the built-in).
  for (int j = 1; j < 22; ++j) {
    const int p = core::kSmplxParents[static_cast<size_t>(j)];
    auto bone = [&](const std::vector<float>& joints) {
      return Vec3d(joints[3 * j] - joints[3 * p], joints[3 * j + 1] - joints[3 * p + 1], joints[3 * j + 2] - joints[3 * p + 2]);
    };
    EXPECT_LT((bone(cap->joint_rest) - bone(f.rest)).norm(), 1e-4) << core::joint_name(j);
  }
  // On the floor as the built-in skeleton stands, scaled.
  const auto standard = core::standard_rest_joints();
  EXPECT_NEAR(std::min(cap->joint_rest[31], cap->joint_rest[34]), 1.08 * std::min(standard[31], standard[34]), 0.005);
  // Every frame's body (our forward kinematics on the capture's skeleton) is the dataset's, turned Y-up.
  const Mat3d to_ours = z_up_to_y_up();
  for (int i = 0; i < kFrames; ++i) {
    const auto ours = posed_joints(cap->frames[static_cast<size_t>(i)].pose, cap->joint_rest);
    for (size_t j = 0; j < 22; ++j) EXPECT_LT((ours[j] - to_ours * f.joints[static_cast<size_t>(i)][j]).norm(), 1e-3) << "frame " << i << " joint " << j;
    EXPECT_EQ(cap->frames[static_cast<size_t>(i)].pose[69], 0.0f);  // no expression
  }
  // The pictures: undistorted onto the capture's cameras (Y-up world), the subject inside its mask,
  // the bystander and the room outside it, on white.
  for (size_t c = 0; c < 3; ++c) {
    const auto& cam = cap->cameras[c].camera;
    EXPECT_EQ(cam.width, kWidth);
    for (int i = 0; i < kFrames; ++i) {
      auto img = core::read_png(cap->image_path(cap->cameras[c].id, static_cast<uint32_t>(i)));
      auto mask = core::read_png(cap->mask_path(cap->cameras[c].id, static_cast<uint32_t>(i)));
      ASSERT_TRUE(img && mask);
      int inside = 0;
      for (size_t j = 0; j < 22; ++j) {
        const auto uv = project_ours(cam, to_ours * f.joints[static_cast<size_t>(i)][j]);
        const int u = static_cast<int>(uv[0]), v = static_cast<int>(uv[1]);
        if (u < 0 || v < 0 || u >= cam.width || v >= cam.height) continue;
        const size_t p = (size_t(v) * cam.width + u) * 3;
        inside += mask->pixels[p] == 255 && img->pixels[p + 1] > 150 && img->pixels[p + 1] < 240;  // the discs' green, not white
      }
      EXPECT_GE(inside, 18) << "camera " << c << " frame " << i;
      for (int k : {0, 1, 2}) {
        EXPECT_EQ(mask->pixels[size_t(k) * 3], 0);   // the bystander's corner: not the subject
        EXPECT_EQ(img->pixels[size_t(k) * 3], 255);  // and white
      }
    }
  }
}

TEST(EasyMocap, WithoutJointsTheBuiltInSkeletonAndTheTemplatePelvis) {
  const Fixture f = write_fixture("nojoints");
  fs::create_directories(f.dir / "none");
  EasyMocapOptions o;
  o.dataset = f.dir;
  o.joints = f.dir / "none";
  o.output = f.dir / "capture";
  o.scale = 0.5;
  auto r = import_easymocap(o);
  ASSERT_TRUE(r) << r.message();
  EXPECT_FALSE(r->measured_skeleton);
  EXPECT_TRUE(has_warning(*r, "no SMPL joints in the dataset"));
  auto cap = load_capture(o.output);
  ASSERT_TRUE(cap) << cap.message();
  EXPECT_EQ(cap->cameras[0].camera.width, kWidth / 2);
  EXPECT_TRUE(cap->joint_rest.empty());  // version 1: the trainer keeps its skeleton
  // The pelvis is the template's, and the fixture's subject has it exactly there.
  for (int i = 0; i < kFrames; ++i) {
    const auto ours = posed_joints(cap->frames[static_cast<size_t>(i)].pose, core::standard_rest_joints());
    EXPECT_LT((ours[0] - z_up_to_y_up() * f.joints[static_cast<size_t>(i)][0]).norm(), 1e-3) << i;
  }
  // Told the wrong up axis, the body lies down: said, not silently trained on.
  o.up = "y";
  o.overwrite = true;
  auto lying = import_easymocap(o);
  ASSERT_TRUE(lying) << lying.message();
  EXPECT_LT(lying->upright, 0.5);
  EXPECT_TRUE(has_warning(*lying, "not upright"));
  o.up = "x";
  auto bad_up = import_easymocap(o);
  ASSERT_FALSE(bad_up);
  EXPECT_NE(bad_up.message().find("up axis must be z, y or -y"), std::string::npos) << bad_up.message();
}

TEST(EasyMocap, BadInputIsRefusedByNameAndLeavesNothingBehind) {
  const Fixture f = write_fixture("bad");
  EasyMocapOptions o;
  o.dataset = f.dir;
  o.output = f.dir / "capture";
  const auto refused = [&](const std::string& want) {
    auto r = import_easymocap(o);
    ASSERT_FALSE(r) << "accepted; wanted: " << want;
    EXPECT_NE(r.message().find(want), std::string::npos) << r.message();
    EXPECT_FALSE(fs::exists(o.output));
    for (const auto& e : fs::directory_iterator(f.dir)) EXPECT_EQ(e.path().filename().string().find(".capture"), std::string::npos) << e.path();
  };
  const fs::path params = f.dir / "output-smpl-3d" / "smpl";
  // A corrupt parameters file, then one whose poses are too short: named.
  std::ofstream(params / "000003.json") << "[{\"id\": 0, \"Rh\": [[0, 0";
  refused("000003.json: not valid JSON");
  std::ofstream(params / "000003.json") << "[{\"id\": 0, \"Rh\": [0, 0, 0], \"Th\": [0, 0, 0], \"poses\": [0, 0, 0]}]";
  refused("000003.json: person 0: 'poses' has 3 values");
  std::ofstream(params / "000003.json") << fmt::format("{{\"Rh\": [0, 0, 0], \"Th\": [1e9, 0, 0], \"poses\": {}}}", list(f.poses[3].data(), 72));
  refused("000003.json: person 0: 'Th' 1000000000 m is beyond 1000 m");
  // Restored, but a mask missing: the camera and the frame are named.
  {
    std::string people = fmt::format("[{{\"id\": 0, \"Rh\": {}, \"Th\": {}, \"poses\": {}}}]", list(f.rh[3].data(), 3), list(f.th[3].data(), 3), list(f.poses[3].data(), 72));
    std::ofstream(params / "000003.json") << people;
  }
  fs::rename(f.dir / "mask_cihp" / "02" / "000001.png", f.dir / "000001.png");
  refused("camera '02': no mask for 000001.jpg");
  fs::rename(f.dir / "000001.png", f.dir / "mask_cihp" / "02" / "000001.png");
  // A frame without its picture in one camera is left out, with a warning.
  fs::rename(f.dir / "images" / "01" / "000004.jpg", f.dir / "000004.jpg");
  auto short_of_one = import_easymocap(o);
  ASSERT_TRUE(short_of_one) << short_of_one.message();
  EXPECT_EQ(short_of_one->frames, size_t{kFrames - 1});
  EXPECT_TRUE(has_warning(*short_of_one, "1 parameter file(s) have no image in some camera"));
  // It exists now: not replaced unless asked.
  auto again = import_easymocap(o);
  ASSERT_FALSE(again);
  EXPECT_NE(again.message().find("already exists"), std::string::npos) << again.message();
  fs::remove_all(o.output);
  // A subject that is not there, an unknown camera, no masks, ZJU's pickled parameters.
  o.person = 7;
  refused("000000.json: no person with id 7");
  o.person.reset();
  o.cameras = {"01", "09"};
  refused("camera '09'");
  o.cameras.clear();
  fs::rename(f.dir / "mask_cihp", f.dir / "elsewhere");
  refused("no mask/ or mask_cihp/ folder");
  fs::rename(f.dir / "elsewhere", f.dir / "mask_cihp");
  fs::create_directories(f.dir / "npy");
  std::ofstream(f.dir / "npy" / "0.npy") << "\x93NUMPY";
  o.params = f.dir / "npy";
  refused(".npy parameters are pickled Python");
}

TEST(EasyMocap, ParametersFilesAreCheckedFieldByField) {
  std::string poses;
  for (int i = 0; i < 72; ++i) poses += (i ? ", " : "") + std::string("0.01");
  auto one = parse_smpl_json(R"({"Rh": [0.1, 0, 0], "Th": [[1, 2, 3]], "poses": [[)" + poses + "]]}", "x.json");
  ASSERT_TRUE(one) << one.message();
  ASSERT_EQ(one->size(), 1u);
  EXPECT_EQ((*one)[0].id, 0);
  EXPECT_DOUBLE_EQ((*one)[0].th[2], 3);
  EXPECT_EQ((*one)[0].poses.size(), 72u);
  const auto refused = [](const std::string& text, const std::string& want) {
    auto r = parse_smpl_json(text, "f.json");
    ASSERT_FALSE(r) << text;
    EXPECT_NE(r.message().find(want), std::string::npos) << r.message();
  };
  refused("[1, 2]", "f.json: a person is not an object");
  refused(R"({"Th": [0, 0, 0], "poses": [])", "not valid JSON");
  refused(R"({"Th": [0, 0, 0], "poses": []})", "f.json: person 0: no 'Rh'");
  refused(R"({"Rh": [0, 0], "Th": [0, 0, 0], "poses": []})", "'Rh' and 'Th' need 3 values each");
  refused(R"({"Rh": [0, 0, "a"], "Th": [0, 0, 0], "poses": []})", "'Rh': not a list of numbers");
  refused(R"({"id": -3, "Rh": [0, 0, 0], "Th": [0, 0, 0], "poses": []})", "'id' must be an integer");
  refused(R"({"Rh": [0, 0, 0], "Th": [0, 0, 0], "poses": [)" + poses + R"(], "joints": [[0, 0]]})", "'joints'[0]: needs x, y, z");
  refused(R"({"Rh": [0, 0, 0], "Th": [0, 0, 0], "poses": [)" + poses + R"(, 1e300]})", "not an axis-angle");
  auto joints = parse_joints_json(R"([{"id": 2, "keypoints3d": [[0, 0, 1, 0.9], [0, 1, 1, 0.8]]}])", "j.json");
  ASSERT_TRUE(joints) << joints.message();
  EXPECT_EQ((*joints)[0].id, 2);
  EXPECT_EQ((*joints)[0].joints.size(), 2u);
  EXPECT_FALSE(parse_joints_json(R"([{"id": 2}])", "j.json"));
}
