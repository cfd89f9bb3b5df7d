// Writes the landmark solver's shared fixtures for the browser's twin (client-web/src/landmarks.js):
// a tracked sequence (a walk and a wave of our skeleton, 5 mm of landmark noise, landmarks hidden,
// missing or far off now and then, the person gone for a while) and what the C++ solver makes of
// each frame, with the filter on. usage: make_landmark_fixtures OUT.json
#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "splatcast/core/motion.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/mocap/landmarks.h"

int main(int argc, char** argv) {
  using namespace splatcast;
  if (argc != 2) {
    fmt::print(stderr, "usage: make_landmark_fixtures OUT.json\n");
    return 2;
  }
  const auto rest = core::standard_rest_joints();
  auto walk = core::procedural_motion("walk", 3.0, 30.0).value();
  auto wave = core::procedural_motion("wave", 3.0, 30.0).value();
  std::vector<core::PoseParams> frames = walk.frames;
  frames.insert(frames.end(), wave.frames.begin(), wave.frames.end());
  std::mt19937 rng(17);
  std::normal_distribution<double> noise(0, 0.005);
  std::uniform_real_distribution<double> u(0, 1);
  mocap::LandmarkSolver solver(rest);
  nlohmann::json out;
  out["rest"] = rest;
  out["frames"] = nlohmann::json::array();
  const double dt = 1.0 / 30.0;
  for (size_t f = 0; f < frames.size(); ++f) {
    mocap::Landmarks lm = mocap::landmarks_of_pose(frames[f], rest);
    nlohmann::json marks = nlohmann::json::array();
    const bool gone = f >= 100 && f < 120;  // the person steps out of view
    for (int i = 0; i < mocap::kNumPoseLandmarks; ++i) {
      auto& l = lm[static_cast<size_t>(i)];
      l.position += core::Vec3d(noise(rng), noise(rng), noise(rng));
      l.visibility = gone ? 0.05 : u(rng) < 0.05 ? 0.2 : 0.95;
      const double r = u(rng);
      if (r < 0.01) l.position.x() = std::nan("");  // missing (null in the JSON)
      if (r > 0.995) l.position.y() = 1e7;           // out of range
      nlohmann::json p = nlohmann::json::array();
      for (int a = 0; a < 3; ++a) p.push_back(std::isfinite(l.position[a]) ? nlohmann::json(l.position[a]) : nlohmann::json());
      p.push_back(l.visibility);
      marks.push_back(p);
    }
    const core::PoseParams pose = solver.solve(lm, f == 0 ? 0.0 : dt);
    out["frames"].push_back({{"dt", f == 0 ? 0.0 : dt}, {"landmarks", marks}, {"pose", pose}});
  }
  std::ofstream(argv[1]) << out.dump();
  fmt::print("{} frames\n", frames.size());
  return 0;
}
