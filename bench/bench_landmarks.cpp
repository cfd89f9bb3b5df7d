// The landmark solver's cost per frame (mocap/landmarks.h): 33 landmarks to 79 parameters, with
// and without the One Euro filter, beside the landmark model's forward kinematics (the baseline:
// the cost of producing the same 33 points from a pose), same poses, same run.
#include <fmt/format.h>

#include <random>
#include <vector>

#include "bench_common.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/mocap/landmarks.h"

int main() {
  using namespace splatcast;
  const auto rest = core::standard_rest_joints();
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> angle(-0.6f, 0.6f);
  std::vector<core::PoseParams> poses(2000);
  for (auto& p : poses) {
    p.fill(0.0f);
    for (size_t i = 3; i < 69; ++i) p[i] = angle(rng);
  }
  std::vector<mocap::Landmarks> landmarks;
  for (const auto& p : poses) landmarks.push_back(mocap::landmarks_of_pose(p, rest));

  auto time_us = [&](auto&& f) {
    std::vector<double> rounds;
    for (int r = 0; r < 7; ++r) {
      const double t0 = bench::now_ms();
      for (size_t i = 0; i < poses.size(); ++i) f(i);
      rounds.push_back((bench::now_ms() - t0) * 1000.0 / static_cast<double>(poses.size()));
    }
    return bench::median(rounds);
  };
  volatile float sink = 0;
  const double fk = time_us([&](size_t i) { sink = sink + mocap::landmarks_of_pose(poses[i], rest)[0].position.x(); });
  mocap::LandmarkSolverOptions raw;
  raw.filter = false;
  mocap::LandmarkSolver plain(rest, raw), filtered(rest);
  const double solve = time_us([&](size_t i) { sink = sink + plain.solve(landmarks[i], 1.0 / 30)[3]; });
  const double solve_filtered = time_us([&](size_t i) { sink = sink + filtered.solve(landmarks[i], 1.0 / 30)[3]; });
  fmt::print("| step (median of 7 rounds of {} frames, one core) | µs per frame |\n|---|---:|\n", poses.size());
  fmt::print("| baseline: landmarks of a pose (forward kinematics + 33 points) | {:.2f} |\n", fk);
  fmt::print("| solve: 33 landmarks → 79 parameters | {:.2f} |\n", solve);
  fmt::print("| solve with the One Euro filter (99 coordinates) | {:.2f} |\n", solve_filtered);
  return 0;
}
