// The subject's body from a tracked recording (issue 24): a person of known build, posed frame by
// frame and seen through the pose2sim demo's four cameras, comes back from the 2D landmarks alone —
// bones within millimetres, poses whose landmarks reproject within a pixel — and a view whose
// tracker swapped the legs is put right.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <optional>
#include <random>

#include "core/test_support.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/mocap/landmarks.h"
#include "splatcast/train/body_fit.h"

using namespace splatcast;
using namespace splatcast::train;

namespace {

struct Scene {
  Recording rec;
  std::vector<CameraTrack> tracks;
  std::vector<float> rest;                 // the person's skeleton
  std::vector<mocap::Landmarks> truth;     // their landmarks per frame, our world
};

// A person 8 % taller than the built-in skeleton with 10 % longer forearms, in 12 poses that keep
// the landmark solver's conventions (each made by solving a random pose's own landmarks), standing
// where the demo's cameras look.
Scene make_scene(bool motion = false) {
  Scene s;
  auto cams = read_calibration(test::shared_data("pose2sim_demo/Calib.qca.txt"));
  EXPECT_TRUE(cams) << cams.message();
  for (const auto& c : *cams) s.rec.cameras.push_back({c.name, scaled_camera(c.camera, 0.5), 0.5});
  s.rest = core::standard_rest_joints();
  for (float& v : s.rest) v *= 1.08f;
  for (int side = 0; side < 2; ++side) {
    const int elbow = 18 + side, wrist = 20 + side;
    for (int a = 0; a < 3; ++a) {
      const float d = 0.1f * (s.rest[size_t(3 * wrist + a)] - s.rest[size_t(3 * elbow + a)]);
      for (int j = 0; j < core::kNumJoints; ++j) {
        for (int p = j; p >= 0; p = core::kSmplxParents[size_t(p)]) {
          if (p == wrist) { s.rest[size_t(3 * j + a)] += d; break; }
        }
      }
    }
  }
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> angle(-0.35, 0.35);
  mocap::LandmarkSolverOptions so;
  so.filter = false;
  mocap::LandmarkSolver conventions(s.rest, so);
  const core::Mat3d to_world = z_up_to_y_up().transpose();
  // Or (motion) 40 frames of one movement: from one such pose to another, turning a quarter.
  const auto random_pose = [&](int k) {
    core::PoseParams p{};
    for (size_t i = 3; i < 69; ++i) p[i] = static_cast<float>(angle(rng));
    p[4] = static_cast<float>(0.5 * k);  // turning on the spot
    p[0] = -0.9f + 0.03f * k;
    p[2] = 0.0f;
    for (int j : {4, 5, 18, 19}) p[size_t(3 + 3 * j)] = std::abs(p[size_t(3 + 3 * j)]);  // bend knees and elbows the way they bend
    return p;
  };
  const core::PoseParams from = random_pose(0), to = random_pose(3);
  for (int k = 0; k < (motion ? 40 : 12); ++k) {
    core::PoseParams p = random_pose(k);
    if (motion) {
      const double u = 0.5 - 0.5 * std::cos(3.14159265 * k / 39.0);  // easing in and out
      for (size_t i = 0; i < 69; ++i) p[i] = static_cast<float>((1 - u) * from[i] + u * to[i]);
    }
    conventions.reset();
    const core::PoseParams canonical = conventions.solve(mocap::landmarks_of_pose(p, s.rest), 0);
    s.truth.push_back(mocap::landmarks_of_pose(canonical, s.rest));
    s.rec.frames.push_back(k);
  }
  for (const auto& c : s.rec.cameras) {
    CameraTrack t{c.id, {}};
    for (const auto& lm : s.truth) {
      FrameLandmarks f;
      for (int l = 0; l < kTrackedLandmarks; ++l) {
        const core::Vec3d w = to_world * lm[size_t(l)].position;
        const auto q = project(c.camera, {w[0], w[1], w[2]});
        EXPECT_TRUE(q);
        f[size_t(l)] = {static_cast<float>((*q)[0]), static_cast<float>((*q)[1]), 0.95f};
      }
      t.frames.push_back(f);
    }
    s.tracks.push_back(std::move(t));
  }
  return s;
}

// The scene triangulated, its skeleton fitted and its poses solved (no smoothing): what the
// capture writer is given.
std::optional<std::pair<SubjectSkeleton, BodyFit>> fit_scene(const Scene& s) {
  const auto t = triangulate(s.rec, s.tracks);
  auto skeleton = fit_skeleton(t, z_up_to_y_up());
  EXPECT_TRUE(skeleton) << skeleton.message();
  if (!skeleton) return std::nullopt;
  BodyFitOptions bo;
  bo.smooth = false;
  bo.temporal_sigma_frames = 0;  // unrelated poses, not a motion
  auto fit = fit_poses(s.rec, s.tracks, t, *skeleton, z_up_to_y_up(), 60, bo);
  return std::pair{std::move(*skeleton), std::move(fit)};
}

double bone(const std::vector<float>& r, int a, int b) {
  return std::hypot(r[size_t(3 * a)] - r[size_t(3 * b)], r[size_t(3 * a + 1)] - r[size_t(3 * b + 1)], r[size_t(3 * a + 2)] - r[size_t(3 * b + 2)]);
}

}  // namespace

TEST(BodyFit, APersonOfKnownBuildComesBackFromTheirLandmarks) {
  Scene s = make_scene();
  const auto t = triangulate(s.rec, s.tracks);
  const auto skeleton = fit_skeleton(t, z_up_to_y_up());
  ASSERT_TRUE(skeleton) << skeleton.message();
  const auto& r = skeleton->joint_rest;
  for (const auto& [a, b] : {std::pair{16, 18}, {18, 20}, {17, 19}, {19, 21}, {1, 4}, {4, 7}, {2, 5}, {5, 8}, {16, 17}, {1, 2}}) {
    EXPECT_NEAR(bone(r, a, b), bone(s.rest, a, b), 0.003) << "bone " << a << "-" << b;
  }
  EXPECT_NEAR(skeleton->scale, 1.08, 0.01);
  // Exact landmarks: rigid bones do not wobble (the torso bends with the spine: a little).
  for (const auto& b : skeleton->bones) EXPECT_LT(b.spread, b.name.rfind("torso", 0) == 0 ? 0.05 : 0.01) << b.name;
  // The feet stand on the floor.
  EXPECT_NEAR(std::min(r[3 * 10 + 1], r[3 * 11 + 1]), std::min(s.rest[3 * 10 + 1], s.rest[3 * 11 + 1]), 0.01);

  BodyFitOptions o;
  o.smooth = false;
  o.temporal_sigma_frames = 0;  // unrelated poses, not a motion
  const auto fit = fit_poses(s.rec, s.tracks, t, *skeleton, z_up_to_y_up(), 60, o);
  ASSERT_EQ(fit.poses.size(), 12u);
  EXPECT_EQ(fit.frames_without_body, 0u);
  EXPECT_LT(fit.median_distance_m, 0.005);
  for (const auto& c : fit.cameras) EXPECT_LT(c.median, 2.0) << c.camera << " (source pixels)";
}

TEST(BodyFit, RefiningInTheViewsBringsTheBodyNearerTheTruthAndItsWellTrackedViews) {
  // Every view's landmarks 3 source pixels off at random (camera 3, index 2, 8: further and worse
  // tracked, like the demo's cam03), and camera 2's (index 1) right wrist 16 pixels off in every
  // frame: inside the triangulation's 20-pixel limit, so it is kept. Four draws of the noise.
  double truth_before = 0, truth_after = 0;
  std::array<double, 4> views_before{}, views_after{};
  for (unsigned seed = 11; seed < 15; ++seed) {
    Scene s = make_scene();
    std::mt19937 rng(seed);
    for (size_t c = 0; c < 4; ++c) {
      std::normal_distribution<float> noise(0.0f, (c == 2 ? 8.0f : 3.0f) * 0.5f);  // recording pixels are half the source's
      for (auto& f : s.tracks[c].frames) {
        for (auto& l : *f) l.x += noise(rng), l.y += noise(rng);
      }
    }
    for (auto& f : s.tracks[1].frames) (*f)[size_t(mocap::kRightWrist)].x += 8.0f;
    const auto t = triangulate(s.rec, s.tracks);
    const auto skeleton = fit_skeleton(t, z_up_to_y_up());
    ASSERT_TRUE(skeleton) << skeleton.message();
    BodyFitOptions o;
    o.smooth = false;
    o.temporal_sigma_frames = 0;  // unrelated poses, not a motion
    o.refine_views = false;
    const auto before = fit_poses(s.rec, s.tracks, t, *skeleton, z_up_to_y_up(), 60, o);
    o.refine_views = true;
    const auto after = fit_poses(s.rec, s.tracks, t, *skeleton, z_up_to_y_up(), 60, o);
    // The fitted body's landmarks against the person's, projected into every camera (source
    // pixels, median over landmarks, frames and cameras).
    const auto from_truth = [&](const BodyFit& fit) {
      std::vector<double> e;
      for (size_t k = 0; k < s.truth.size(); ++k) {
        const mocap::Landmarks body = mocap::landmarks_of_pose(fit.poses[k], skeleton->joint_rest);
        for (int l : kBodyLandmarks) {
          const core::Vec3d w = z_up_to_y_up().transpose() * body[size_t(l)].position;
          const core::Vec3d w0 = z_up_to_y_up().transpose() * s.truth[k][size_t(l)].position;
          for (const auto& c : s.rec.cameras) {
            const auto q = project(c.camera, {w[0], w[1], w[2]});
            const auto q0 = project(c.camera, {w0[0], w0[1], w0[2]});
            if (q && q0) e.push_back(std::hypot((*q)[0] - (*q0)[0], (*q)[1] - (*q0)[1]) / 0.5);
          }
        }
      }
      std::nth_element(e.begin(), e.begin() + std::ptrdiff_t(e.size() / 2), e.end());
      return e[e.size() / 2];
    };
    truth_before += from_truth(before) / 4;
    truth_after += from_truth(after) / 4;
    for (size_t c = 0; c < 4; ++c) views_before[c] += before.cameras[c].median / 4, views_after[c] += after.cameras[c].median / 4;
  }
  EXPECT_LT(truth_after, 0.93 * truth_before) << "source pixels from the truth: " << truth_before << " before, " << truth_after << " after";
  // Nearer the tracked landmarks of the well-tracked views (the noisy one's own are no guide).
  for (size_t c : {0, 1, 3}) EXPECT_LT(views_after[c], views_before[c]) << "camera " << c;
}

TEST(BodyFit, SmoothingThePosesOverTimeTakesOutTheTrackersJitter) {
  // One movement over 40 frames, every view's landmarks 4 source pixels off at random per frame.
  Scene s = make_scene(true);
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 4.0f * 0.5f);
  for (auto& t : s.tracks) {
    for (auto& f : t.frames) {
      for (auto& l : *f) l.x += noise(rng), l.y += noise(rng);
    }
  }
  const auto t = triangulate(s.rec, s.tracks);
  const auto skeleton = fit_skeleton(t, z_up_to_y_up());
  ASSERT_TRUE(skeleton) << skeleton.message();
  BodyFitOptions o;
  o.temporal_sigma_frames = 0;
  const auto rough = fit_poses(s.rec, s.tracks, t, *skeleton, z_up_to_y_up(), 60, o);
  o.temporal_sigma_frames = 1;
  const auto smooth = fit_poses(s.rec, s.tracks, t, *skeleton, z_up_to_y_up(), 60, o);
  // The person's own second difference over frames; what the fit shows beyond it is noise.
  std::vector<double> jerk;
  for (size_t k = 1; k + 1 < s.truth.size(); ++k) {
    for (int l : kBodyLandmarks) jerk.push_back((s.truth[k + 1][size_t(l)].position - 2 * s.truth[k][size_t(l)].position + s.truth[k - 1][size_t(l)].position).norm());
  }
  std::nth_element(jerk.begin(), jerk.begin() + std::ptrdiff_t(jerk.size() / 2), jerk.end());
  const double truth_jitter = jerk[jerk.size() / 2];
  EXPECT_LT(smooth.median_jitter_m - truth_jitter, 0.25 * (rough.median_jitter_m - truth_jitter))
      << 1000 * rough.median_jitter_m << " mm before, " << 1000 * smooth.median_jitter_m << " after, the person's " << 1000 * truth_jitter;
  // And the smoothed body is nearer the person (metres, median over landmarks and frames).
  const auto from_truth = [&](const BodyFit& fit) {
    std::vector<double> e;
    for (size_t k = 0; k < s.truth.size(); ++k) {
      const mocap::Landmarks body = mocap::landmarks_of_pose(fit.poses[k], skeleton->joint_rest);
      for (int l : kBodyLandmarks) e.push_back((body[size_t(l)].position - s.truth[k][size_t(l)].position).norm());
    }
    std::nth_element(e.begin(), e.begin() + std::ptrdiff_t(e.size() / 2), e.end());
    return e[e.size() / 2];
  };
  EXPECT_LT(from_truth(smooth), from_truth(rough));
}

TEST(BodyFit, AViewWithItsLegsSwappedIsPutRight) {
  Scene s = make_scene();
  auto& f = *s.tracks[1].frames[3];
  for (const auto& [a, b] : {std::pair{23, 24}, {25, 26}, {27, 28}, {29, 30}, {31, 32}}) std::swap(f[size_t(a)], f[size_t(b)]);
  const auto swaps = fix_left_right(s.rec, s.tracks);
  EXPECT_EQ(swaps, (std::vector<size_t>{0, 1, 0, 0}));
  const auto& fixed = *s.tracks[1].frames[3];
  // Back where the truth projects: the left knee is the left knee again.
  const core::Vec3d w = z_up_to_y_up().transpose() * s.truth[3][25].position;
  const auto q = project(s.rec.cameras[1].camera, {w[0], w[1], w[2]});
  ASSERT_TRUE(q);
  EXPECT_NEAR(fixed[25].x, (*q)[0], 0.01);
  EXPECT_NEAR(fixed[25].y, (*q)[1], 0.01);
  // And nothing is swapped where nothing was wrong.
  Scene clean = make_scene();
  EXPECT_EQ(fix_left_right(clean.rec, clean.tracks), (std::vector<size_t>{0, 0, 0, 0}));
}

TEST(BodyFit, TooFewViewsOfABoneIsAnErrorThatSaysSo) {
  Scene s = make_scene();
  for (auto& t : s.tracks) {
    for (auto& f : t.frames) (*f)[size_t(mocap::kLeftWrist)].visibility = 0, (*f)[size_t(mocap::kRightWrist)].visibility = 0;
  }
  const auto skeleton = fit_skeleton(triangulate(s.rec, s.tracks), z_up_to_y_up());
  ASSERT_FALSE(skeleton);
  EXPECT_NE(skeleton.message().find("forearm was triangulated in 0 frames"), std::string::npos) << skeleton.message();
}

TEST(BodyFit, TheFittedCaptureCarriesTheSkeletonAndKeepsOthersOutOfTheMask) {
  Scene s = make_scene();
  const auto fitted = fit_scene(s);
  ASSERT_TRUE(fitted);
  const auto& [skeleton, fit] = *fitted;
  // The recording's files: grey pictures, and a person mask that also covers someone at the
  // top-left corner, far from the fitted body.
  const auto dir = test::temp_dir("fitted-capture");
  s.rec.dir = dir / "rec";
  for (const auto& c : s.rec.cameras) {
    std::filesystem::create_directories(s.rec.dir / "images" / c.id);
    std::filesystem::create_directories(s.rec.dir / "person" / c.id);
    for (int k : s.rec.frames) {
      core::ImageRGB8 img{c.camera.width, c.camera.height, std::vector<uint8_t>(size_t(c.camera.width) * c.camera.height * 3, 90)};
      core::ImageRGB8 mask = img;
      std::fill(mask.pixels.begin(), mask.pixels.end(), uint8_t{255});  // everyone, everywhere
      ASSERT_TRUE(core::write_png(s.rec.image_path(c.id, k), img));
      ASSERT_TRUE(core::write_png(s.rec.person_path(c.id, k), mask));
    }
  }
  FittedCaptureOptions o;
  o.output = dir / "capture";
  o.scale = 0.25;
  o.hull = false;  // the box alone here (the hull has its own test below)
  o.held_out_cameras = {"cam04"};
  o.held_out_frames = 2;
  const auto written = write_fitted_capture(s.rec, fit, skeleton, z_up_to_y_up(), o);
  ASSERT_TRUE(written) << written.message();
  auto c = load_capture(dir / "capture");
  ASSERT_TRUE(c) << c.message();
  EXPECT_EQ(c->cameras.size(), 4u);
  EXPECT_EQ(c->frames.size(), 12u);
  EXPECT_EQ(c->held_out_cameras, (std::set<std::string>{"cam04"}));
  EXPECT_EQ(c->held_out_frames, (std::set<uint32_t>{10, 11}));
  ASSERT_EQ(c->joint_rest.size(), 165u);
  for (size_t i = 0; i < 165; ++i) EXPECT_NEAR(c->joint_rest[i], skeleton.joint_rest[i], 1e-6);
  EXPECT_EQ(c->cameras[0].camera.width, 136);
  // The cameras now see our world: the fitted pelvis projects where the recording's camera saw it.
  const mocap::Landmarks body = mocap::landmarks_of_pose(fit.poses[5], skeleton.joint_rest);
  const core::Vec3d hip = 0.5 * (body[mocap::kLeftHip].position + body[mocap::kRightHip].position);
  const core::Vec3d w = z_up_to_y_up().transpose() * hip;
  const auto in_capture = project(c->cameras[1].camera, {hip[0], hip[1], hip[2]});
  const auto in_recording = project(s.rec.cameras[1].camera, {w[0], w[1], w[2]});
  ASSERT_TRUE(in_capture && in_recording);
  EXPECT_NEAR((*in_capture)[0], 0.25 * (*in_recording)[0], 0.05);
  EXPECT_NEAR((*in_capture)[1], 0.25 * (*in_recording)[1], 0.05);
  // The mask is the person's around the body, nobody's in the far corner; there the image is white.
  auto view = load_view(*c, 1, 5);
  ASSERT_TRUE(view) << view.message();
  const int u = static_cast<int>((*in_capture)[0]), v = static_cast<int>((*in_capture)[1]);
  EXPECT_GT(view->mask[size_t(v) * 136 + u], 0.99f);
  EXPECT_NEAR(view->image.rgb[(size_t(v) * 136 + u) * 3], 90 / 255.0, 0.01);
  EXPECT_EQ(view->mask[0], 0.0f);
  EXPECT_NEAR(view->image.rgb[0], 1.0, 1e-6);
  // Written whole or not at all: a second write does not replace it unasked.
  EXPECT_FALSE(write_fitted_capture(s.rec, fit, skeleton, z_up_to_y_up(), o));
  for (const auto& e : std::filesystem::directory_iterator(dir)) EXPECT_TRUE(e.path().filename() == "rec" || e.path().filename() == "capture") << e.path();
}

TEST(BodyFit, CapturesGiveTheirSkeletonAsVersion2AndVersion1StillLoads) {
  const auto base = [](int version, const std::string& extra) {
    return fmt::format(R"({{"format":"splatcast-capture","version":{},"cameras":[{{"id":"a","width":8,"height":8,"fx":8,"fy":8,"cx":4,"cy":4,
      "world_to_camera":[1,0,0,0,0,1,0,0,0,0,1,3]}}],"frames":[{{"index":0,"pose":[{}]}}]{}}})",
                       version, [] { std::string z; for (int i = 0; i < 79; ++i) z += i ? ",0" : "0"; return z; }(), extra);
  };
  auto v1 = parse_capture_json(base(1, ""), "/x");
  ASSERT_TRUE(v1) << v1.message();
  EXPECT_TRUE(v1->joint_rest.empty());
  const std::vector<float> standard = core::standard_rest_joints();
  std::string body22;
  for (int j = 0; j < 22; ++j) body22 += fmt::format("{}[{},{},{}]", j ? "," : "", 1.1 * standard[3 * j], 1.1 * standard[3 * j + 1], 1.1 * standard[3 * j + 2]);
  auto v2 = parse_capture_json(base(2, R"(,"skeleton":{"joint_rest":[)" + body22 + "]}"), "/x");
  ASSERT_TRUE(v2) << v2.message();
  ASSERT_EQ(v2->joint_rest.size(), 165u);
  // The head's and hands' joints placed by proportion: everything 10 % larger, so are they.
  for (int j : {22, 23, 30, 54}) {
    const int p = core::kSmplxParents[size_t(j)];
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(v2->joint_rest[size_t(3 * j + a)] - v2->joint_rest[size_t(3 * p + a)], 1.1 * (standard[size_t(3 * j + a)] - standard[size_t(3 * p + a)]), 1e-4)
          << core::joint_name(j);
    }
  }
  const auto refused = [&](const std::string& text, const std::string& want) {
    auto r = parse_capture_json(text, "/x");
    ASSERT_FALSE(r);
    EXPECT_NE(r.message().find(want), std::string::npos) << r.message();
  };
  refused(base(1, R"(,"skeleton":{"joint_rest":[)" + body22 + "]}"), "'skeleton' needs version 2");
  refused(base(3, ""), "'version' must be 1 or 2");
  refused(base(2, R"(,"skeleton":{"joint_rest":[[0,0,0]]})"), "1 joints; give the 22 body joints or all 55");
  refused(base(2, R"(,"skeleton":{"joint_rest":[)" + body22.substr(0, body22.rfind('[')) + "[0,0,1e9]]}"), "within 10 m");
  std::string collapsed;
  for (int j = 0; j < 22; ++j) collapsed += std::string(j ? "," : "") + "[0,1,0]";
  refused(base(2, R"(,"skeleton":{"joint_rest":[)" + collapsed + "]}"), "at least 0.01");
}

TEST(BodyFit, TheMultiViewHullCutsSomeoneInsideOneViewsBox) {
  Scene s = make_scene();
  auto fitted = fit_scene(s);
  ASSERT_TRUE(fitted);
  auto& [skeleton, fit] = *fitted;
  // Three frames around the one looked at are enough to write (the writer's time is in its PNGs).
  s.rec.frames = {4, 5, 6};
  fit.poses = {fit.poses[4], fit.poses[5], fit.poses[6]};
  // Person masks: a disc of 16 pixels on every landmark (each view sees the same body); in camera
  // 2 (index 1) also someone else inside the fitted body's box, away from every landmark.
  const auto dir = test::temp_dir("fitted-hull");
  s.rec.dir = dir / "rec";
  std::array<double, 2> stranger{};
  const int frame = 5;
  for (size_t ci = 0; ci < s.rec.cameras.size(); ++ci) {
    const auto& c = s.rec.cameras[ci];
    std::filesystem::create_directories(s.rec.dir / "images" / c.id);
    std::filesystem::create_directories(s.rec.dir / "person" / c.id);
    for (int k : s.rec.frames) {
      core::ImageRGB8 img{c.camera.width, c.camera.height, std::vector<uint8_t>(size_t(c.camera.width) * c.camera.height * 3, 90)};
      core::ImageRGB8 mask{c.camera.width, c.camera.height, std::vector<uint8_t>(img.pixels.size(), 0)};
      std::vector<std::array<double, 2>> marks;
      for (const auto& l : s.tracks[ci].frames[size_t(k)].value()) marks.push_back({l.x, l.y});
      auto disc = [&](const std::array<double, 2>& at) {
        for (int v = std::max(0, int(at[1]) - 17); v < std::min(c.camera.height, int(at[1]) + 17); ++v) {
          for (int u = std::max(0, int(at[0]) - 17); u < std::min(c.camera.width, int(at[0]) + 17); ++u) {
            if (std::hypot(u + 0.5 - at[0], v + 0.5 - at[1]) <= 16) std::fill_n(mask.pixels.begin() + (size_t(v) * c.camera.width + u) * 3, 3, uint8_t{255});
          }
        }
      };
      for (const auto& m : marks) disc(m);
      if (ci == 1 && k == frame) {
        // A corner of the landmarks' box, inset: inside the box the capture keeps, far from the body.
        double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
        for (const auto& m : marks) x0 = std::min(x0, m[0]), x1 = std::max(x1, m[0]), y0 = std::min(y0, m[1]), y1 = std::max(y1, m[1]);
        double best = 0;
        for (const auto& cand : {std::array<double, 2>{x0, y0}, {x1, y0}, {x0, y1}, {x1, y1}}) {
          double nearest = 1e9;
          for (const auto& m : marks) nearest = std::min(nearest, std::hypot(m[0] - cand[0], m[1] - cand[1]));
          if (nearest > best) best = nearest, stranger = cand;
        }
        ASSERT_GT(best, 40) << "no free corner in the box";
        disc(stranger);
      }
      ASSERT_TRUE(core::write_png(s.rec.image_path(c.id, k), img));
      ASSERT_TRUE(core::write_png(s.rec.person_path(c.id, k), mask));
    }
  }
  FittedCaptureOptions o;
  o.output = dir / "capture";
  o.scale = 0.25;
  o.hull_voxel_m = 0.04;  // coarser than the default 2 cm: the stranger is a hand's width away from nobody
  const auto with_hull = write_fitted_capture(s.rec, fit, skeleton, z_up_to_y_up(), o);
  ASSERT_TRUE(with_hull) << with_hull.message();
  EXPECT_GT(with_hull->hull_removed[1], with_hull->hull_removed[0]);
  o.output = dir / "capture-nohull";
  o.hull = false;
  const auto without = write_fitted_capture(s.rec, fit, skeleton, z_up_to_y_up(), o);
  ASSERT_TRUE(without) << without.message();
  auto mask_at = [&](const Capture& c, size_t cam, std::array<double, 2> source_px) {
    auto view = load_view(c, cam, 1);  // the capture's second frame: frame 5
    EXPECT_TRUE(view) << view.message();
    const int w = c.cameras[cam].camera.width;
    return view->mask[size_t(source_px[1]) * size_t(w) + size_t(source_px[0])];
  };
  // Recording pixels to the capture's (a quarter of the size).
  auto scaled = [](std::array<double, 2> p) { return std::array<double, 2>{p[0] * 0.25, p[1] * 0.25}; };
  const auto& hip = s.tracks[1].frames[size_t(frame)].value()[size_t(mocap::kLeftHip)];
  EXPECT_GT(mask_at(with_hull->capture, 1, scaled({hip.x, hip.y})), 0.99f);  // the subject stays
  EXPECT_LT(mask_at(with_hull->capture, 1, scaled(stranger)), 0.01f);     // the stranger goes
  EXPECT_GT(mask_at(without->capture, 1, scaled(stranger)), 0.99f);       // which the box alone keeps
  for (size_t cam : {0, 2, 3}) {
    const auto& h = s.tracks[cam].frames[size_t(frame)].value()[size_t(mocap::kLeftHip)];
    EXPECT_GT(mask_at(with_hull->capture, cam, scaled({h.x, h.y})), 0.99f) << cam;
  }
}
