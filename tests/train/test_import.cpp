// Importing real recordings and triangulating their tracks (issue 24): the undistortion puts a
// distorted picture back on the pinhole camera; the pose2sim demo's cameras import (H.264 and VP9,
// two frame sizes, a folder of images) onto one clock, and every bad input is refused by name with
// nothing left behind; the triangulation recovers known points through the demo's own cameras,
// drops a view that disagrees and finds a camera's frame offset.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "core/test_support.h"
#include "splatcast/train/import.h"
#include "splatcast/train/multiview.h"

using namespace splatcast;
using namespace splatcast::train;
namespace fs = std::filesystem;

namespace {

// A smooth pattern on the ideal (undistorted) image plane.
double pattern(double x, double y, int ch) { return 127.5 + 90 * std::sin(9 * x + ch) * std::cos(7 * y - ch); }

core::Camera test_camera(int w, int h) {
  core::Camera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = 0.9 * w;
  c.cx = 0.52 * w;
  c.cy = 0.48 * h;
  return c;
}

// Mean absolute difference between an undistorted image and the pattern it should show.
double pattern_error(const core::ImageRGB8& img, const core::Camera& cam) {
  double s = 0;
  for (int v = 0; v < img.height; ++v) {
    for (int u = 0; u < img.width; ++u) {
      const double x = (u + 0.5 - cam.cx) / cam.fx, y = (v + 0.5 - cam.cy) / cam.fy;
      for (int ch = 0; ch < 3; ++ch) s += std::abs(img.pixels[(size_t(v) * img.width + u) * 3 + ch] - pattern(x, y, ch));
    }
  }
  return s / (3.0 * img.width * img.height);
}

fs::path demo(const char* name) { return test::shared_data(std::string("pose2sim_demo/") + name); }

ImportOptions demo_options(const fs::path& out) {
  ImportOptions o;
  o.calibration = demo("Calib.qca.txt");
  o.sources = {{"cam01", demo("cam01.mp4")}, {"cam02", demo("cam02.mp4")}};
  o.cameras = {"cam01", "cam02"};
  o.output = out;
  o.scale = 0.125;
  o.count = 3;
  return o;
}

// Nothing but `keep` in the folder: no temporary folder left by a failed import.
void expect_only(const fs::path& dir, const std::set<std::string>& keep) {
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_TRUE(keep.count(e.path().filename().string())) << "left behind: " << e.path();
}

}  // namespace

TEST(Import, UndistortionPutsADistortedPictureBackOnThePinholeCamera) {
  const core::Camera src = test_camera(240, 320);
  const LensDistortion lens{-0.25, 0.08, 0.0, 0.002, -0.003};
  // What a lens with `lens` shows: each source pixel sees the ideal plane where it undistorts to.
  core::ImageRGB8 distorted{src.width, src.height, std::vector<uint8_t>(size_t(src.width) * src.height * 3)};
  for (int v = 0; v < src.height; ++v) {
    for (int u = 0; u < src.width; ++u) {
      const auto p = undistort_normalized(lens, (u + 0.5 - src.cx) / src.fx, (v + 0.5 - src.cy) / src.fy);
      for (int ch = 0; ch < 3; ++ch) distorted.pixels[(size_t(v) * src.width + u) * 3 + ch] = static_cast<uint8_t>(std::lround(pattern(p[0], p[1], ch)));
    }
  }
  const core::Camera out = scaled_camera(src, 0.5);
  EXPECT_EQ(out.width, 120);
  EXPECT_EQ(out.height, 160);
  EXPECT_DOUBLE_EQ(out.fx, src.fx * 0.5);
  EXPECT_DOUBLE_EQ(out.cy, src.cy * 0.5);
  const Undistorter undistort(src, lens, out);
  EXPECT_EQ(undistort.samples_per_pixel(), 4);  // 2 x 2 source samples under each output pixel
  const core::ImageRGB8 fixed = undistort.apply(distorted);
  ASSERT_EQ(fixed.width, 120);
  const double err = pattern_error(fixed, out);
  // The same resize without removing the lens: the pattern stays bent.
  const double bent = pattern_error(Undistorter(src, LensDistortion{}, out).apply(distorted), out);
  EXPECT_LT(err, 3.0) << "undistorted";
  EXPECT_GT(bent, 4 * err) << "the lens left in (" << bent << " against " << err << ")";
}

TEST(Import, ScaledCamerasRoundTheirSizeAndScaleTheIntrinsicsByTheRoundedRatio) {
  const core::Camera c = test_camera(1088, 1920);
  const core::Camera s = scaled_camera(c, 0.3);
  EXPECT_EQ(s.width, 326);  // 326.4
  EXPECT_EQ(s.height, 576);
  EXPECT_NEAR(s.fx, c.fx * 326.0 / 1088.0, 1e-9);
  EXPECT_NEAR(s.cx, c.cx * 326.0 / 1088.0, 1e-9);
  EXPECT_NEAR(s.fy, c.fy * 576.0 / 1920.0, 1e-9);
}

TEST(Import, ThePose2simDemoImportsOntoOneClock) {
  const fs::path dir = test::temp_dir("import-demo");
  ImportOptions o = demo_options(dir / "rec");
  o.offsets = {{"cam02", 2}};
  std::vector<std::string> lines;
  auto r = import_recording(o, [&](const std::string& l) { lines.push_back(l); });
  ASSERT_TRUE(r) << r.message();
  ASSERT_EQ(r->cameras.size(), 2u);
  EXPECT_EQ(r->frames.size(), 3u);
  EXPECT_NEAR(r->fps, 60, 0.5);
  EXPECT_EQ(r->cameras[0].codec, "h264");
  EXPECT_EQ(r->cameras[1].codec.rfind("vp9", 0), 0u) << r->cameras[1].codec;
  EXPECT_EQ(r->cameras[1].offset, 2);
  // 1080-wide pictures of a 1088-wide calibration: the codec's padding, read as a crop.
  ASSERT_EQ(r->warnings.size(), 2u);
  EXPECT_NE(r->warnings[0].find("cropped by 8 column"), std::string::npos) << r->warnings[0];
  EXPECT_GE(lines.size(), 2u);  // a line per camera
  auto rec = load_recording(dir / "rec");
  ASSERT_TRUE(rec) << rec.message();
  EXPECT_EQ(rec->frames.size(), 3u);
  ASSERT_EQ(rec->cameras.size(), 2u);
  EXPECT_EQ(rec->cameras[0].id, "cam01");
  EXPECT_EQ(rec->cameras[0].camera.width, 135);  // 1080 / 8
  EXPECT_EQ(rec->cameras[0].camera.height, 240);
  EXPECT_NEAR(rec->cameras[0].scale, 0.125, 1e-9);
  for (const auto& c : rec->cameras) {
    for (int k = 0; k < 3; ++k) {
      auto img = core::read_png(rec->image_path(c.id, k));
      ASSERT_TRUE(img) << img.message();
      EXPECT_EQ(img->width, c.camera.width);
      EXPECT_EQ(img->height, c.camera.height);
    }
    EXPECT_FALSE(fs::exists(rec->image_path(c.id, 3)));
  }
  // The offset: cam02's frame 2 is the clock's frame 0, so the clock's frame 0 of cam02 is what
  // an import without the offset writes as its frame 2.
  ImportOptions plain = demo_options(dir / "plain");
  plain.cameras = {"cam02"};
  plain.sources = {{"cam02", demo("cam02.mp4")}};
  ASSERT_TRUE(import_recording(plain));
  const auto a = core::read_png(dir / "rec/images/cam02/00000.png"), b = core::read_png(dir / "plain/images/cam02/00002.png");
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->pixels, b->pixels);
  expect_only(dir, {"rec", "plain"});
}

TEST(Import, AFolderOfImagesIsACameraAndAScaledSizeIsReadAsSuch) {
  const fs::path dir = test::temp_dir("import-folder");
  // A quarter-size copy of cam03's pictures (272 x 480 of a 1088 x 1920 calibration), as images.
  fs::create_directories(dir / "media/cam03");
  for (int k = 0; k < 2; ++k) {
    core::ImageRGB8 img{272, 480, std::vector<uint8_t>(272 * 480 * 3, static_cast<uint8_t>(40 + 100 * k))};
    ASSERT_TRUE(core::write_png(dir / "media/cam03" / fmt::format("img_{:03}.png", k), img));
  }
  ImportOptions o;
  o.calibration = demo("Calib.qca.txt");
  o.media_dir = dir / "media";
  o.cameras = {"cam03"};
  o.output = dir / "rec";
  o.scale = 0.5;
  auto r = import_recording(o);
  ASSERT_TRUE(r) << r.message();
  EXPECT_EQ(r->frames.size(), 2u);
  EXPECT_EQ(r->cameras[0].codec, "png");
  EXPECT_EQ(r->cameras[0].camera.width, 136);
  ASSERT_EQ(r->warnings.size(), 1u);
  EXPECT_NE(r->warnings[0].find("intrinsics scaled by 0.25"), std::string::npos) << r->warnings[0];
  auto second = core::read_png(dir / "rec/images/cam03/00001.png");
  ASSERT_TRUE(second);
  EXPECT_EQ(second->pixels[(120 * 136 + 68) * 3], 140);  // the middle of the second picture (136 x 240)
}

TEST(Import, BadInputIsRefusedByNameAndLeavesNothingBehind) {
  const fs::path dir = test::temp_dir("import-bad");
  const auto refused = [&](ImportOptions o, const std::string& want) {
    auto r = import_recording(o);
    ASSERT_FALSE(r) << "accepted; wanted: " << want;
    EXPECT_NE(r.message().find(want), std::string::npos) << r.message();
    EXPECT_FALSE(fs::exists(o.output)) << o.output;
    expect_only(dir, {"junk.mp4", "exists", "media"});
  };
  // A calibrated camera without a video.
  ImportOptions o = demo_options(dir / "out");
  o.sources.erase("cam02");
  refused(o, "camera 'cam02' of");
  // A video for a camera the calibration does not have.
  o = demo_options(dir / "out");
  o.cameras.clear();
  o.sources = {{"cam01", demo("cam01.mp4")}, {"cam09", demo("cam02.mp4")}};
  refused(o, "camera 'cam02' of");  // every calibrated camera is wanted: cam02 is missing first
  o.cameras = {"cam01", "cam09"};
  refused(o, "camera 'cam09' is not in");
  o.cameras.clear();
  for (const char* c : {"cam02", "cam03", "cam04"}) o.sources[c] = demo((std::string(c) + ".mp4").c_str());
  refused(o, "no camera 'cam09' in");
  // A file that is not a video, named by the camera and the file.
  { std::ofstream(dir / "junk.mp4") << "this is not a video at all"; }
  o = demo_options(dir / "out");
  o.sources["cam02"] = dir / "junk.mp4";
  refused(o, "camera 'cam02'");
  refused(o, "junk.mp4");
  // Frames the video does not have.
  o = demo_options(dir / "out");
  o.first = 150;
  refused(o, "no frame at 150");
  // Pictures whose size is neither a codec's padding nor a scale of the calibration's.
  fs::create_directories(dir / "media/cam01");
  ASSERT_TRUE(core::write_png(dir / "media/cam01/0.png", core::ImageRGB8{300, 300, std::vector<uint8_t>(300 * 300 * 3, 9)}));
  o = demo_options(dir / "out");
  o.sources["cam01"] = dir / "media/cam01";
  refused(o, "neither a codec's padding");
  // An offset for a camera not imported.
  o = demo_options(dir / "out");
  o.offsets = {{"cam03", 1}};
  refused(o, "not a camera being imported");
  // An existing output is not replaced unless asked, and a replaced one only once complete.
  fs::create_directories(dir / "exists");
  { std::ofstream(dir / "exists/keep.txt") << "mine"; }
  o = demo_options(dir / "exists");
  auto r = import_recording(o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.message().find("already exists"), std::string::npos) << r.message();
  EXPECT_TRUE(fs::exists(dir / "exists/keep.txt"));
  o.overwrite = true;
  o.first = 150;  // fails: the old folder stays as it was
  ASSERT_FALSE(import_recording(o));
  EXPECT_TRUE(fs::exists(dir / "exists/keep.txt"));
  o.first = 0;
  ASSERT_TRUE(import_recording(o));
  EXPECT_FALSE(fs::exists(dir / "exists/keep.txt"));
  EXPECT_TRUE(fs::exists(dir / "exists/recording.json"));
  expect_only(dir, {"junk.mp4", "exists", "media"});
}

// --- tracks and triangulation, on the demo's own four cameras ---

namespace {

Recording demo_recording(size_t frames) {
  auto cams = read_calibration(demo("Calib.qca.txt"));
  EXPECT_TRUE(cams) << cams.message();
  Recording rec;
  rec.name = "synthetic";
  for (const auto& c : *cams) rec.cameras.push_back({c.name, scaled_camera(c.camera, 0.5), 0.5});
  for (size_t k = 0; k < frames; ++k) rec.frames.push_back(static_cast<int>(k));
  return rec;
}

// A person-sized cloud of moving points where the demo's cameras look (about (-0.9, 0, 0.6) m,
// Qualisys Z up), landmark l at frame k.
std::array<double, 3> moving_point(int l, size_t k) {
  const double t = static_cast<double>(k) / 10.0;
  return {-0.9 + 0.25 * std::sin(1.3 * l) + 0.3 * std::sin(t + l), 0.2 * std::cos(2.1 * l) + 0.2 * std::cos(0.7 * t), 0.1 + 0.05 * l};
}

std::vector<CameraTrack> project_tracks(const Recording& rec, double noise_px, std::mt19937& rng) {
  std::normal_distribution<double> n(0, noise_px);
  std::vector<CameraTrack> tracks;
  for (const auto& c : rec.cameras) {
    CameraTrack t{c.id, {}};
    for (size_t k = 0; k < rec.frames.size(); ++k) {
      FrameLandmarks f;
      for (int l = 0; l < kTrackedLandmarks; ++l) {
        const auto q = project(c.camera, moving_point(l, k));
        EXPECT_TRUE(q);
        f[size_t(l)] = {static_cast<float>((*q)[0] + n(rng)), static_cast<float>((*q)[1] + n(rng)), 0.9f};
      }
      t.frames.push_back(f);
    }
    tracks.push_back(std::move(t));
  }
  return tracks;
}

}  // namespace

TEST(Triangulation, RecoversKnownPointsAndDropsTheViewThatDisagrees) {
  const Recording rec = demo_recording(12);
  std::mt19937 rng(5);
  auto tracks = project_tracks(rec, 0.5, rng);
  // cam03 mistakes the left knee for something 40 px away in frame 4 (a bystander, a swap).
  tracks[2].frames[4]->at(25).x += 40;
  const Triangulation t = triangulate(rec, tracks);
  EXPECT_EQ(t.body_points, 12u * kBodyLandmarks.size());
  EXPECT_EQ(t.body_points_missing, 0u);
  double worst = 0;
  for (size_t k = 0; k < 12; ++k) {
    for (int l = 0; l < kTrackedLandmarks; ++l) {
      const auto& p = t.frames[k].points[size_t(l)];
      ASSERT_TRUE(p);
      const auto want = moving_point(l, k);
      worst = std::max(worst, std::hypot((*p)[0] - want[0], (*p)[1] - want[1], (*p)[2] - want[2]));
    }
  }
  EXPECT_LT(worst, 0.01) << "metres";
  EXPECT_EQ(t.frames[4].views[25], 0b1011u) << "cam03 dropped for the knee in frame 4";
  EXPECT_EQ(t.cameras[2].dropped, 1u);
  for (const auto& c : t.cameras) {
    EXPECT_LT(c.median, 2.0) << c.camera << ": source pixels (0.5 px noise at half size)";
    EXPECT_GT(c.median, 0.1) << c.camera;
  }
}

TEST(Triangulation, FindsACameraFramesOffset) {
  const Recording rec = demo_recording(40);
  std::mt19937 rng(9);
  auto tracks = project_tracks(rec, 0.5, rng);
  // cam02 started 3 frames early: its frame k + 3 shows the others' frame k.
  auto& t = tracks[1].frames;
  t.insert(t.begin(), 3, t.front());
  t.resize(rec.frames.size());
  const auto offsets = estimate_offsets(rec, tracks, 5);
  ASSERT_EQ(offsets.size(), 4u);
  EXPECT_EQ(offsets[1].camera, "cam02");
  EXPECT_EQ(offsets[1].best, 3);
  EXPECT_GT(offsets[1].error_at_zero, 5 * offsets[1].error_at_best);
  for (size_t c : {0u, 2u, 3u}) EXPECT_EQ(offsets[c].best, 0) << offsets[c].camera;
}

TEST(Triangulation, TrackFilesAreCheckedField_by_field) {
  const std::string good = R"({"format":"splatcast-track","version":1,"camera":"cam01","width":100,"height":200,"frames":[{"frame":0,"landmarks":null}]})";
  auto t = parse_track_json(good, "cam01", 1, 100, 200);
  ASSERT_TRUE(t) << t.message();
  EXPECT_FALSE(t->frames[0]);
  const auto refused = [](const std::string& text, size_t frames, const std::string& want) {
    auto r = parse_track_json(text, "cam01", frames, 100, 200);
    ASSERT_FALSE(r) << text;
    EXPECT_NE(r.message().find(want), std::string::npos) << r.message();
  };
  refused("[1,2]", 1, "not a JSON object");
  refused(R"({"format":"x","version":1})", 1, "splatcast-track");
  refused(R"({"format":"splatcast-track","version":1,"camera":"cam02"})", 1, "camera 'cam02'");
  refused(R"({"format":"splatcast-track","version":1,"camera":"cam01","width":50,"height":200})", 1, "tracked at 50x200");
  refused(good, 2, "1 frames tracked, the recording has 2");
  std::string pts;
  for (int i = 0; i < 33; ++i) pts += std::string(i ? "," : "") + "[1,2,0.5]";
  const auto with = [&](const std::string& landmarks) {
    return R"({"format":"splatcast-track","version":1,"camera":"cam01","width":100,"height":200,"frames":[{"frame":0,"landmarks":)" + landmarks + "}]}";
  };
  EXPECT_TRUE(parse_track_json(with("[" + pts + "]"), "cam01", 1, 100, 200));
  refused(with("[[1,2,0.5]]"), 1, "33 [x, y, visibility]");
  refused(with("[" + pts.substr(0, pts.size() - 9) + "[1e9,2,0.5]]"), 1, "far outside");
  refused(with("[" + pts.substr(0, pts.size() - 9) + "[1,2,1.5]]"), 1, "visibility 1.5");
  refused(with("[" + pts.substr(0, pts.size() - 9) + "[1,\"a\",1]]"), 1, "must be [x, y, visibility]");
  refused(R"({"format":"splatcast-track","version":1,"camera":"cam01","width":100,"height":200,"frames":[{"frame":"0"}]})", 1, "'frame': 0");
}
