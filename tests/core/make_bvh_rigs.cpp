// Writes the rig variants of bvh_rigs.h as files for the browser client's tests: DIR/<label>.bvh
// and DIR/<label>.spt (the motion the retarget must give back). usage: make_bvh_rigs DIR
#include <fmt/format.h>

#include <filesystem>
#include <fstream>

#include "core/bvh_rigs.h"
#include "splatcast/core/pose_track.h"
#include "splatcast/core/skeleton.h"

int main(int argc, char** argv) {
  using namespace splatcast;
  if (argc != 2) {
    fmt::print(stderr, "usage: make_bvh_rigs DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  const auto rest = core::standard_rest_joints();
  const auto motion = test::known_motion();
  for (const auto& variant : test::rig_variants()) {
    const auto rig = test::build_rig(variant, motion, rest);
    std::ofstream(dir / (variant.label + ".bvh")) << rig.bvh;
    if (auto s = core::write_pose_track(core::track_from_sequence(rig.expected), dir / (variant.label + ".spt")); !s) {
      fmt::print(stderr, "{}\n", s.message());
      return 1;
    }
    fmt::print("{}\n", variant.label);
  }
  return 0;
}
