// Camera calibrations of real recordings (issue 24): the pose2sim demo's Qualisys file read into
// cameras that all look at the subject, the conventions checked by geometry, lens distortion
// round trips, and refusals that name the camera and the attribute.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <fstream>

#include <fmt/format.h>

#include "core/test_support.h"
#include "train/opencv_yml.h"
#include "splatcast/train/calibration.h"

using namespace splatcast;
using namespace splatcast::train;

namespace {

// One camera in the file's layout; fields replaced by the tests.
std::string qca(const std::string& camera_attributes, const std::string& fov, const std::string& transform, const std::string& intrinsic,
                const std::string& extra = "") {
  return "<?xml version='1.0' encoding='ASCII'?>\n<!-- written by the test -->\n<calibration type=\"regular\">\n  <cameras>\n"
         "    <camera " + camera_attributes + ">\n      <fov_video " + fov + "/>\n      <transform " + transform + "/>\n      <intrinsic " +
         intrinsic + "/>\n" + extra + "    </camera>\n  </cameras>\n</calibration>\n";
}
const std::string kAttrs = "active=\"1\" avg-residual=\"0.4\" serial=\"camA\" viewrotation=\"0\"";
const std::string kFov = "left=\"0\" top=\"0\" right=\"639\" bottom=\"479\"";
const std::string kTransform = "r11=\"1\" r12=\"0\" r13=\"0\" r21=\"0\" r22=\"0\" r23=\"1\" r31=\"0\" r32=\"-1\" r33=\"0\" x=\"0\" y=\"-3000\" z=\"1000\"";
const std::string kIntrinsic = "centerPointU=\"20480\" centerPointV=\"15360\" focalLengthU=\"38400\" focalLengthV=\"38400\" radialDistortion1=\"-0.05\" "
                               "radialDistortion2=\"0.1\" radialDistortion3=\"0\" tangentalDistortion1=\"0.0006\" tangentalDistortion2=\"0.0007\"";

Eigen::Vector3d centre_of(const core::Camera& c) {
  Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(c.rotation.data());
  return -R.transpose() * Eigen::Vector3d(c.translation[0], c.translation[1], c.translation[2]);
}
Eigen::Vector3d axis_of(const core::Camera& c) { return Eigen::Vector3d(c.rotation[6], c.rotation[7], c.rotation[8]); }

}  // namespace

TEST(Calibration, ReadsTheUnitsAndAxesOfAQualisysFile) {
  auto cams = parse_qualisys_calibration(qca(kAttrs, kFov, kTransform, kIntrinsic));
  ASSERT_TRUE(cams) << cams.message();
  ASSERT_EQ(cams->size(), 1u);
  const auto& c = (*cams)[0];
  EXPECT_EQ(c.name, "camA");
  EXPECT_TRUE(c.active);
  EXPECT_DOUBLE_EQ(c.residual_mm, 0.4);
  EXPECT_EQ(c.camera.width, 640);
  EXPECT_EQ(c.camera.height, 480);
  EXPECT_DOUBLE_EQ(c.camera.fx, 600);    // 38400 / 64
  EXPECT_DOUBLE_EQ(c.camera.cx, 320.5);  // 20480 / 64, +0.5: our pixel centres
  EXPECT_DOUBLE_EQ(c.distortion.k1, -0.05);
  EXPECT_DOUBLE_EQ(c.distortion.p2, 0.0007);
  // This camera stands 3 m back along −Y at 1 m height (Z up) and looks along +Y: its r maps world
  // +Y onto the Qualisys camera's −Z. In OpenCV axes it looks along world +Y, its image "down" is world −Z.
  EXPECT_NEAR((centre_of(c.camera) - Eigen::Vector3d(0, -3, 1)).norm(), 0, 1e-12);
  EXPECT_NEAR((axis_of(c.camera) - Eigen::Vector3d(0, 1, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(c.camera.rotation[3] * 0 + c.camera.rotation[4] * 0 + c.camera.rotation[5] * -1, 1, 1e-12);  // world −Z is image down
  // A point in front of it projects where a pinhole says.
  const Eigen::Vector3d p(0.5, 0, 1.25);  // 3 m ahead, 0.5 m right, 0.25 m up
  Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(c.camera.rotation.data());
  const Eigen::Vector3d q = R * p + Eigen::Vector3d(c.camera.translation[0], c.camera.translation[1], c.camera.translation[2]);
  EXPECT_NEAR(q.z(), 3, 1e-12);
  EXPECT_NEAR(c.camera.fx * q.x() / q.z() + c.camera.cx, 320.5 + 100, 1e-9);
  EXPECT_NEAR(c.camera.fy * q.y() / q.z() + c.camera.cy, 240.5 - 50, 1e-9);
}

// The real file: four cameras round one person; every optical axis passes within a few
// decimetres of one point, at a standing person's middle height, in front of every camera.
TEST(Calibration, ThePose2simCamerasAllLookAtTheSubject) {
  auto cams = read_calibration(test::shared_data("pose2sim_demo/Calib.qca.txt"));
  ASSERT_TRUE(cams) << cams.message();
  ASSERT_EQ(cams->size(), 4u);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& c : *cams) {
    EXPECT_TRUE(c.active);
    EXPECT_EQ(c.camera.height, 1920) << c.name;  // portrait
    EXPECT_GE(c.camera.width, 1080) << c.name;
    EXPECT_GT(c.camera.fx, 1000) << c.name;
    EXPECT_LT(c.camera.fx, 3000) << c.name;
    EXPECT_FALSE(c.distortion.none()) << c.name;
    const Eigen::Vector3d o = centre_of(c.camera), d = axis_of(c.camera).normalized();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * o;
  }
  const Eigen::Vector3d meet = A.ldlt().solve(b);
  for (const auto& c : *cams) {
    const Eigen::Vector3d o = centre_of(c.camera), d = axis_of(c.camera).normalized();
    const double along = (meet - o).dot(d);
    const double off = ((meet - o) - along * d).norm();
    EXPECT_GT(along, 1.0) << c.name << ": the subject is behind the camera";
    EXPECT_LT(off, 0.5) << c.name << ": its axis misses the others' meeting point by " << off << " m";
    std::printf("%s: %.2f m from the meeting point, its axis %.2f m off; fx %.1f px, k1 %.4f\n", c.name.c_str(), along, off, c.camera.fx,
                c.distortion.k1);
  }
  EXPECT_GT(meet.z(), 0.3) << "the meeting point is at a person's middle height (Z up)";
  EXPECT_LT(meet.z(), 1.5);
  std::printf("the optical axes meet at (%.2f, %.2f, %.2f) m\n", meet.x(), meet.y(), meet.z());
}

TEST(Calibration, DistortionRoundTrips) {
  const LensDistortion d{-0.046, 0.14, 0.01, 0.0006, 0.0007};
  for (double x : {-0.3, -0.05, 0.0, 0.12, 0.28}) {
    for (double y : {-0.4, 0.0, 0.2}) {
      const auto [dx, dy] = distort_normalized(d, x, y);
      const auto [ux, uy] = undistort_normalized(d, dx, dy);
      EXPECT_NEAR(ux, x, 1e-9);
      EXPECT_NEAR(uy, y, 1e-9);
    }
  }
  const auto [x0, y0] = distort_normalized({}, 0.2, -0.1);
  EXPECT_DOUBLE_EQ(x0, 0.2);
  EXPECT_DOUBLE_EQ(y0, -0.1);
}

TEST(Calibration, RefusalsNameTheCameraAndTheAttribute) {
  auto refused = [](const std::string& text, const std::string& needle) {
    auto r = parse_qualisys_calibration(text);
    ASSERT_FALSE(r) << "accepted: " << text.substr(0, 200);
    EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
  };
  refused("", "no XML element");
  refused("<notes/>", "not <calibration>");
  refused("<calibration><cameras></cameras></calibration>", "no <cameras><camera");
  refused(qca(kAttrs, kFov, kTransform, "focalLengthU=\"38400\""), "camera camA: <intrinsic> has no focalLengthV");
  refused(qca(kAttrs, kFov, kTransform, std::string(kIntrinsic).replace(kIntrinsic.find("38400"), 5, "nan")), "camera camA: <intrinsic focalLengthU=\"nan\"> is not a finite number");
  refused(qca(kAttrs, kFov, kTransform, std::string(kIntrinsic).replace(kIntrinsic.find("38400"), 5, "1e400")), "not a finite number");
  refused(qca(kAttrs, "left=\"10\" top=\"0\" right=\"5\" bottom=\"479\"", kTransform, kIntrinsic), "camera camA: <fov_video>");
  refused(qca(kAttrs, kFov, std::string(kTransform).replace(0, 7, "r11=\"2\""), kIntrinsic), "camera camA");  // not a rotation
  refused(qca("serial=\"camA\" viewrotation=\"90\"", kFov, kTransform, kIntrinsic), "viewrotation=\"90\" (a rotated view) is not supported");
  refused(qca("serial=\"camA\" viewrotation=\"45\"", kFov, kTransform, kIntrinsic), "is not 0, 90, 180 or 270");
  refused(qca(kAttrs, kFov, kTransform, kIntrinsic, "      <fov_video " + kFov + "/>\n"), "<fov_video> appears twice");
  refused(qca(kAttrs, kFov, kTransform, std::string(kIntrinsic).replace(kIntrinsic.find("-0.05"), 5, "5e9")), "radialDistortion1=5000000000 is not a lens");
  refused("<calibration><cameras><camera serial=\"a\"></cameras></calibration>", "</cameras> closes <camera>");
  refused("<calibration><cameras>", "is never closed");
  refused("<!DOCTYPE x [<!ENTITY a \"b\">]><calibration/>", "DTD");
  refused("<calibration a=\"&bomb;\"/>", "unknown entity &bomb;");
  refused("<calibration a=b/>", "must be quoted");
  refused("<calibration a=\"1\" a=\"2\"/>", "repeats attribute a");
  refused("<calibration/><calibration/>", "a second root");
  refused("<calibration a=\"" + std::string(300, 'x') + "\"/>", "longer than 256");
  std::string deep;
  for (int i = 0; i < 40; ++i) deep += "<calibration>";
  refused(deep, "nested deeper than 32");
  std::string twice = qca(kAttrs, kFov, kTransform, kIntrinsic);
  const size_t at = twice.find("    <camera ");
  const size_t end = twice.find("</camera>") + 10;
  twice.insert(end, twice.substr(at, end - at));
  refused(twice, "camera camA appears twice");
  CalibrationLimits small;
  small.max_bytes = 100;
  auto big = parse_qualisys_calibration(qca(kAttrs, kFov, kTransform, kIntrinsic), small);
  ASSERT_FALSE(big);
  EXPECT_EQ(big.error().code, core::ErrorCode::kLimit);
  auto wrong_name = read_calibration("/nonexistent/calib.yml");
  ASSERT_FALSE(wrong_name);
  EXPECT_NE(wrong_name.message().find("Qualisys *.qca.txt"), std::string::npos);
  auto missing = read_calibration("/nonexistent/Calib.qca.txt");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("/nonexistent/Calib.qca.txt"), std::string::npos) << missing.message();
  // Entities and character references decode; comments and the declaration are skipped.
  auto ok = parse_qualisys_calibration(qca("serial=\"cam&amp;&#65;\"", kFov, kTransform, kIntrinsic));
  ASSERT_TRUE(ok) << ok.message();
  EXPECT_EQ((*ok)[0].name, "cam&A");
}

namespace {

using test::yml_matrix;

}  // namespace

// The demo's cameras written as EasyMocap writes its intri.yml / extri.yml (K_, dist_ as k1 k2
// p1 p2 k3, R_ as a Rodrigues vector for two cameras and Rot_ for the others, T_), read back:
// the same cameras.
TEST(Calibration, OpenCvYamlReadsBackTheSameCameras) {
  auto qualisys = read_calibration(test::shared_data("pose2sim_demo/Calib.qca.txt"));
  ASSERT_TRUE(qualisys) << qualisys.message();
  std::string intri = "%YAML:1.0\n---\nnames:\n", extri = "%YAML:1.0\n---\n";
  ImageSizes sizes;
  for (const auto& c : *qualisys) intri += "   - \"" + c.name + "\"\n";
  for (size_t i = 0; i < qualisys->size(); ++i) {
    const auto& q = (*qualisys)[i];
    const auto& c = q.camera;
    intri += yml_matrix("K_" + q.name, 3, 3, {c.fx, 0, c.cx - 0.5, 0, c.fy, c.cy - 0.5, 0, 0, 1});
    intri += yml_matrix("dist_" + q.name, 1, 5, {q.distortion.k1, q.distortion.k2, q.distortion.p1, q.distortion.p2, q.distortion.k3});
    if (i == 0) intri += fmt::format("H_{}: {}\nW_{}: {}\n", q.name, c.height, q.name, c.width);
    else sizes[q.name] = {c.width, c.height};
    const Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(c.rotation.data());
    if (i % 2 == 0) {
      const Eigen::AngleAxisd aa(R);
      const Eigen::Vector3d v = aa.angle() * aa.axis();
      extri += yml_matrix("R_" + q.name, 3, 1, {v.x(), v.y(), v.z()});
    } else {
      extri += yml_matrix("Rot_" + q.name, 3, 3, std::vector<double>(c.rotation.begin(), c.rotation.end()));
    }
    extri += yml_matrix("T_" + q.name, 3, 1, {c.translation[0], c.translation[1], c.translation[2]});
  }
  auto back = parse_opencv_calibration(intri, extri, sizes);
  ASSERT_TRUE(back) << back.message();
  ASSERT_EQ(back->size(), qualisys->size());
  for (size_t i = 0; i < back->size(); ++i) {
    const auto& a = (*qualisys)[i].camera;
    const auto& b = (*back)[i].camera;
    EXPECT_EQ((*back)[i].name, (*qualisys)[i].name);
    EXPECT_EQ(b.width, a.width);
    EXPECT_EQ(b.height, a.height);
    EXPECT_NEAR(b.fx, a.fx, 1e-9);
    EXPECT_NEAR(b.cx, a.cx, 1e-9);
    EXPECT_NEAR(b.cy, a.cy, 1e-9);
    for (size_t k = 0; k < 9; ++k) EXPECT_NEAR(b.rotation[k], a.rotation[k], 1e-9) << i << " " << k;
    for (size_t k = 0; k < 3; ++k) EXPECT_NEAR(b.translation[k], a.translation[k], 1e-9);
    EXPECT_DOUBLE_EQ((*back)[i].distortion.k2, (*qualisys)[i].distortion.k2);
    EXPECT_DOUBLE_EQ((*back)[i].distortion.p1, (*qualisys)[i].distortion.p1);
  }
  // Read from files: a folder, or its intri.yml.
  const auto dir = std::filesystem::temp_directory_path() / "splatcast-test-calibration";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "intri.yml") << intri;
  std::ofstream(dir / "extri.yml") << extri;
  auto from_dir = read_calibration(dir, sizes);
  ASSERT_TRUE(from_dir) << from_dir.message();
  EXPECT_EQ(from_dir->size(), 4u);
  auto from_file = read_calibration(dir / "intri.yml", sizes);
  ASSERT_TRUE(from_file) << from_file.message();
  auto no_sizes = read_calibration(dir);
  ASSERT_FALSE(no_sizes);
  EXPECT_NE(no_sizes.message().find("camera cam02 has no H_/W_"), std::string::npos) << no_sizes.message();
  std::filesystem::remove(dir / "extri.yml");
  auto no_extri = read_calibration(dir, sizes);
  ASSERT_FALSE(no_extri);
  EXPECT_NE(no_extri.message().find("extri.yml"), std::string::npos) << no_extri.message();
  std::filesystem::remove_all(dir);
}

TEST(Calibration, OpenCvYamlRefusalsNameTheFileLineAndCamera) {
  const std::string K = "K_1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1000., 0., 320., 0., 1000., 240., 0., 0., 1. ]\n";
  const std::string T = "T_1: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ 0., 0., 3. ]\n";
  const std::string R = "R_1: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ 0., 0., 0. ]\n";
  const ImageSizes sizes = {{"1", {640, 480}}};
  auto ok = parse_opencv_calibration("names: [ \"1\" ]\n" + K, R + T, sizes);
  ASSERT_TRUE(ok) << ok.message();
  EXPECT_DOUBLE_EQ((*ok)[0].camera.cx, 320.5);
  EXPECT_TRUE((*ok)[0].distortion.none());
  auto refused = [&](const std::string& intri, const std::string& extri, const std::string& needle) {
    auto r = parse_opencv_calibration(intri, extri, sizes);
    ASSERT_FALSE(r) << "accepted:\n" << intri << "\n--\n" << extri;
    EXPECT_NE(r.message().find(needle), std::string::npos) << r.message();
  };
  refused("", R + T, "no cameras");
  refused("names: [ \"1\" ]\n", R + T, "intri.yml: no K_1");
  refused("names: [ \"1\" ]\n" + K, T, "neither Rot_1 nor R_1");
  refused("names: [ \"1\" ]\n" + K, R, "extri.yml: no T_1");
  refused("names: [ \"1\", \"1\" ]\n" + K, R + T, "camera 1 is listed twice");
  refused("names: [ \"2\" ]\n" + K, R + T, "no K_2");
  refused(std::string(K).replace(K.find("1000."), 5, "nan"), R + T, "intri.yml line 1 (K_1): 'nan' is not a finite number");
  refused(std::string(K).replace(K.find("rows: 3"), 7, "rows: 2"), R + T, "is 2x3 but has 9 values");
  refused(std::string(K).replace(K.find("rows: 3"), 7, "rows: 99"), R + T, "99 is not 1..16");
  refused(std::string(K).replace(K.find("0., 320."), 2, "5."), R + T, "not a pinhole matrix");
  refused(std::string(K).replace(K.find("dt: d"), 5, "dt: u"), R + T, "dt 'u'");
  refused(std::string(K).replace(K.find(" ]"), 2, ""), R + T, "never closed");
  refused(K + K, R + T, "K_1 appears twice (first on line 1)");
  refused("  indented: 1\n" + K, R + T, "line 1: an indented line outside an entry");
  refused("just words\n" + K, R + T, "'key: value' expected");
  refused("x: !!binary abc\n" + K, R + T, "only !!opencv-matrix");
  refused(K + "dist_1: !!opencv-matrix\n   rows: 1\n   cols: 3\n   dt: d\n   data: [ 0., 0., 0. ]\n", R + T, "dist_1 is 1x3, not 1x5 or 5x1 or 1x4 or 4x1");
  refused(K + "H_1: 0\nW_1: 640\n", R + T, "is 640x0");
  refused(K, "R_1: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ 1e9, 0., 0. ]\n" + T, "a rotation of 1000000000 radians");
  refused(K, "Rot_1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 2., 0., 0., 0., 1., 0., 0., 0., 1. ]\n" + T, "camera 1");
  auto unsized = parse_opencv_calibration(K, R + T);
  ASSERT_FALSE(unsized);
  EXPECT_NE(unsized.message().find("no image size was given"), std::string::npos);
}
