// splatcast: the command-line tool for avatar models, PLY scenes and pose sources.
//   info, validate, make-demo, render, convert, bvh — run `splatcast help` for the list.
// Exit codes: 0 success, 1 the input was refused or the work failed, 2 bad usage.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "splatcast/core/bvh.h"
#include "splatcast/core/camera.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/model_pack.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/npz.h"
#include "splatcast/core/ply.h"
#include "splatcast/core/pose_track.h"
#include "splatcast/core/rasterizer.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/core/file_io.h"
#include "splatcast/model.pb.h"
#include "splatcast/protocol/pose_coding.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/protocol/recording.h"
#include "splatcast/protocol/token.h"
#include "splatcast/cli/command.h"
#include "splatcast/vk/renderer.h"

namespace fs = std::filesystem;
using namespace splatcast::core;
using splatcast::cli::Command;
using splatcast::cli::UsageError;

namespace {

constexpr int kExitOk = 0, kExitFailed = 1, kExitUsage = 2;

const char* kMainHelp = R"(splatcast — Gaussian-splat avatar models: inspect, validate, build, render, convert.

usage: splatcast <command> [arguments] [--help]

commands:
  info MODEL.sca            counts, tensors, sizes, content id and provenance of a model
  validate FILE             check a model against every loader rule (exit 0 only when valid)
  make-demo -o FILE.sca     build the procedural demo avatar (200K Gaussians by default)
  render INPUT -o OUT.png   render a model (.sca) or a static INRIA PLY scene (CPU or Vulkan)
  convert IN OUT            PLY -> model, model -> PLY (canonical Gaussians), BVH/npz/spt -> pose track
  bvh FILE.bvh              show how a BVH rig maps onto the SMPL-X skeleton
  compare A.png B.png       PSNR and SSIM of two images (--min-psnr DB: exit 1 below it)
  token --room R ...        issue an HS256 access token for splatcast-server
  recording FILE.scr        what a room recording holds: its streams, frames, times, and whether
                            it ends cleanly (or where a crash cut it)
  pack IN.sca OUT.sca       the packed encoding of a model (quantised past f16 and deflated;
                            docs/model-packing.md); --unpack writes a packed one back as §6
  pose-coding SOURCE        a motion through the fixed-point pose coding, one JSON line a frame
                            as a viewer would get it (docs/pose-coding.md)

exit codes: 0 success, 1 input refused or work failed, 2 bad usage.
)";

const char* kTokenHelp = R"(usage: splatcast token --room ROOM --identity ID [options]

Prints an HS256 JWT that splatcast-server accepts (WebSocket ?token=, gRPC "authorization: Bearer").

  --room ROOM          the room it opens, or * for any room
  --identity ID        who the bearer is (the "sub" claim)
  --grants LIST        publish, subscribe and record, comma-separated (default subscribe)
  --ttl DURATION       lifetime: 90s, 10m, 2h, 7d (default 10m)
  --not-before SECS    valid only this many seconds from now (default 0)
  --secret-file FILE   the server's secret (default $SPLATCAST_TOKEN_SECRET)
)";

const char* kRenderHelp = R"(usage: splatcast render INPUT(.sca|.ply) -o OUT.png [options]

pose (models only; default the rest pose):
  --pose-file F       a pose source: .spt pose track, .bvh (retargeted) or AMASS .npz
  --motion NAME       a procedural motion: walk, wave, squat, idle
  --frame K           frame of the pose source (default 0; wraps around)
camera (default: the model's default camera, or an orbit framing a PLY scene):
  --azimuth DEG       orbit angle around +Y, 0 looks at the avatar's front (default 0)
  --elevation DEG     (default 5)       --distance M   (default 3.2)
  --target X,Y,Z      orbit centre      --fov DEG      vertical field of view (default 40)
  --width W --height H                  image size (default 512 x 512)
  --fixed-camera      keep the orbit centre fixed (by default it follows the root over the floor)
  --camera FILE.json  {"width","height","fx","fy","cx","cy","world_to_camera":[12 or 16 numbers]}
output:
  --turntable N       N views around the avatar, OUT_000.png ...; the pose advances one frame per view
  --frames N          a clip: N frames of the pose source from --frame, OUT_000.png ..., one view
  --step S            --frames: pose frames advanced per image (default 1)
  --background R,G,B  background colour in [0,1] (default 1,1,1)
  --backend B         cpu (the reference, default) or vulkan (the GPU pipeline; Mesa lavapipe without a GPU)
  --raster P          vulkan: quads (the sorted-quad raster pipeline, default) or tiles (compute tile
                      blending, the exact one: identical to the CPU reference)
  --key-bits N        vulkan quads: depth key bits, 16 or 24 (quantised over the visible range) or 32 (default 16)
  --vk-validation     vulkan: enable the Khronos validation layer (messages go to stderr)
  --dc-is-rgb         PLY input: f_dc_* are already RGB (LAM-style files)
  --threads N         worker threads (default: all cores)
)";

const char* kConvertHelp = R"(usage: splatcast convert IN OUT [options]

  scene.ply  -> model.sca   a static model (one component, skinned to the pelvis)
  model.sca  -> scene.ply   the model's canonical Gaussians in the INRIA layout
  motion.bvh -> track.spt   retargeted onto the standard SMPL-X skeleton
  motion.npz -> track.spt   AMASS poses/trans/mocap_framerate (Z-up turned to Y-up)
  track.spt  -> track.spt   re-encode (validates)
  --motion NAME OUT.spt     a procedural motion (walk, wave, squat, idle; 4 s at 30 fps) as a track
options:
  --motion NAME  the input is that procedural motion (then OUT is the only argument)
  --dc-is-rgb   PLY input: f_dc_* are already RGB
  --y-up        npz input: the file is already +Y up
  --name NAME   model name for PLY -> model (default: the input's stem)
)";

const char* kMakeDemoHelp = R"(usage: splatcast make-demo -o FILE.sca [options]

  --gaussians N    (default 200000)    --components G  (default 256)
  --nodes NS       (default 10000)     --kept K        blendshape rows kept per attribute (default 20000)
  --seed S         (default 7)
)";

std::string ext_of(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The subcommands that take a fixed number of arguments and no flags: the usage, and exit 2, when
// the count is wrong. False when the command is done (help printed or the count wrong).
bool only_arguments(Command& flags, int argc, char** argv, std::vector<std::string>& positional, size_t count, const char* usage, int& rc) {
  flags.positionals(positional);
  if (!flags.parse(argc, argv, 2)) return rc = kExitOk, false;
  if (positional.size() != count) {
    fmt::print("{}", usage);
    return rc = kExitUsage, false;
  }
  return true;
}

int cmd_info(int argc, char** argv) {
  const char* usage = "usage: splatcast info MODEL.sca\n";
  Command flags(usage);
  std::vector<std::string> positional;
  if (int rc = 0; !only_arguments(flags, argc, argv, positional, 1, usage, rc)) return rc;
  auto model = ModelReader::open(positional[0]);
  if (!model) {
    fmt::print(stderr, "error: {}\n", model.message());
    return kExitFailed;
  }
  const ModelCounts& c = model->counts();
  const auto& prov = model->manifest().provenance();
  fmt::print("model       {}\n", model->name());
  fmt::print("content id  {}\n", model->content_id());
  fmt::print("file        {} bytes ({:.2f} MB)\n", model->file_bytes().size(), static_cast<double>(model->file_bytes().size()) / 1e6);
  if (model->packed()) {
    auto layout = packed_layout(model->file_bytes());
    const std::string parts = layout ? fmt::format(", progressive: a {:.2f} MB head, then {} levels", static_cast<double>(layout->parts[0].end) / 1e6,
                                                   layout->parts.size() - 1)
                                     : std::string();
    fmt::print("packed      yes{}: expands to the {}-byte layout below (docs/model-packing.md)\n", parts, model->layout_bytes().size());
  }
  fmt::print("counts      N={} G={} B={} H={} Ns={} J={} kept rotation/scale/color={}/{}/{}\n", c.num_gaussians,
             c.num_components, c.feature_size, c.hidden_size, c.num_nodes, c.num_joints, c.kept_rotation, c.kept_scale,
             c.kept_color);
  fmt::print("generator   {}  seed {}\n", prov.generator(), prov.seed());
  if (!prov.training_set().empty()) fmt::print("training    {}\n", prov.training_set());
  for (const auto& [k, v] : prov.metrics()) fmt::print("metric      {} = {}\n", k, v);
  if (!prov.notes().empty()) fmt::print("notes       {}\n", prov.notes());
  fmt::print("\n{:<20} {:>5} {:>18} {:>12} {:>12}\n", "tensor", "dtype", "shape", "offset", "bytes");
  for (const TensorEntry& e : model->tensor_table()) {
    std::string shape;
    for (size_t i = 0; i < e.shape.size(); ++i) shape += (i ? "x" : "") + std::to_string(e.shape[i]);
    fmt::print("{:<20} {:>5} {:>18} {:>12} {:>12}\n", e.name, dtype_name(e.dtype), shape, e.offset, e.byte_length);
  }
  return kExitOk;
}

int cmd_validate(int argc, char** argv) {
  const char* usage = "usage: splatcast validate FILE\n  exit 0 when FILE is a valid model, 1 (with the reason) when not\n";
  Command flags(usage);
  std::vector<std::string> positional;
  if (int rc = 0; !only_arguments(flags, argc, argv, positional, 1, usage, rc)) return rc;
  auto model = ModelReader::open(positional[0]);
  if (!model) {
    fmt::print(stderr, "invalid: {}\n", model.message());
    return kExitFailed;
  }
  fmt::print("valid: {} ({} Gaussians, {} bytes, sha256 {})\n", model->name(), model->counts().num_gaussians,
             model->file_bytes().size(), model->content_id());
  return kExitOk;
}

int cmd_make_demo(int argc, char** argv) {
  Command flags(kMakeDemoHelp);
  DemoAvatarOptions o;
  std::string out;
  flags.text("-o,--output", out);
  flags.number("--gaussians", o.num_gaussians, 64, 1 << 24);
  flags.number("--components", o.num_components, 1, 65535);
  flags.number("--nodes", o.num_nodes, 3, 1 << 24);
  flags.number("--kept", o.kept_per_attribute, 0, 1 << 24);
  flags.number("--seed", o.seed, 0, 9.0e15);
  if (!flags.parse(argc, argv, 2)) return kExitOk;
  if (out.empty()) throw UsageError{"make-demo needs -o FILE.sca and no other arguments"};
  const auto t0 = std::chrono::steady_clock::now();
  auto data = make_demo_avatar(o, [&](const std::string& line) { spdlog::info("make-demo: {} ({:.1f} s)", line, ms_since(t0) / 1000); });
  if (!data) {
    fmt::print(stderr, "error: {}\n", data.message());
    return kExitFailed;
  }
  if (fs::path(out).has_parent_path()) fs::create_directories(fs::path(out).parent_path());
  if (auto s = write_model_file(*data, out); !s) {
    fmt::print(stderr, "error: {}\n", s.message());
    return kExitFailed;
  }
  auto model = ModelReader::open(out);
  if (!model) {
    fmt::print(stderr, "error: the written file does not read back: {}\n", model.message());
    return kExitFailed;
  }
  spdlog::info("make-demo: wrote {} ({} Gaussians, {:.2f} MB, sha256 {}) in {:.1f} s", out, model->counts().num_gaussians,
               static_cast<double>(model->file_bytes().size()) / 1e6, model->content_id(), ms_since(t0) / 1000);
  return kExitOk;
}

// Centre and radius that frame most of a static scene (robust to a few far-off floaters).
void frame_scene(const GaussianCloud& cloud, std::array<double, 3>& centre, double& radius) {
  const size_t n = cloud.size();
  for (int a = 0; a < 3; ++a) {
    std::vector<float> v(n);
    for (size_t k = 0; k < n; ++k) v[k] = cloud.mean[3 * k + static_cast<size_t>(a)];
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2), v.end());
    centre[static_cast<size_t>(a)] = v[n / 2];
  }
  std::vector<float> d(n);
  for (size_t k = 0; k < n; ++k) {
    double s = 0;
    for (int a = 0; a < 3; ++a) s += std::pow(cloud.mean[3 * k + static_cast<size_t>(a)] - centre[static_cast<size_t>(a)], 2);
    d[k] = static_cast<float>(std::sqrt(s));
  }
  const size_t q = n * 95 / 100;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(q), d.end());
  radius = std::max(1e-3, static_cast<double>(d[q]));
}

fs::path sequence_path(const fs::path& out, int index) {
  return out.parent_path() / fmt::format("{}_{:03d}{}", out.stem().string(), index, out.extension().string());
}

int cmd_render(int argc, char** argv) {
  Command flags(kRenderHelp);
  std::string out, backend = "cpu", pose_file, motion, camera_file, raster_name = "quads";
  int frame = 0, turntable = 0, clip_frames = 0, step = 1, width = 512, height = 512;
  double azimuth = 0, elevation = 5, fov = 40, distance_flag = 3.2;
  std::vector<double> bg = {1, 1, 1}, target_flag = {0, 0.9, 0};
  bool dc_is_rgb = false, fixed_camera = false, vk_validation = false;
  uint32_t key_bits = 16;
  unsigned threads = 0;
  std::vector<std::string> positional;
  flags.text("-o,--output", out);
  flags.text("--backend", backend);
  flags.text("--pose-file", pose_file);
  flags.text("--motion", motion);
  flags.number("--frame", frame, 0, 1e9);
  flags.number("--turntable", turntable, 0, 3600);
  flags.number("--frames", clip_frames, 0, 100000);
  flags.number("--step", step, 1, 100000);
  flags.text("--camera", camera_file);
  flags.number("--azimuth", azimuth, -3600, 3600);
  flags.number("--elevation", elevation, -89.9, 89.9);
  flags.number("--fov", fov, 1, 170);
  flags.number("--width", width, 1, 16384);
  flags.number("--height", height, 1, 16384);
  flags.numbers("--background", bg, 3);
  flags.toggle("--dc-is-rgb", dc_is_rgb);
  flags.toggle("--fixed-camera", fixed_camera);
  flags.toggle("--vk-validation", vk_validation);
  flags.text("--raster", raster_name);
  flags.number("--key-bits", key_bits, 16, 32);
  flags.number("--threads", threads, 0, 1024);
  flags.number("--distance", distance_flag, 0.01, 1e5);
  flags.numbers("--target", target_flag, 3);
  flags.positionals(positional);
  if (!flags.parse(argc, argv, 2)) return kExitOk;
  const bool orbit_given = flags.given("azimuth") || flags.given("elevation") || flags.given("distance") || flags.given("target");
  const bool size_given = flags.given("width") || flags.given("height") || flags.given("fov");
  const bool has_distance = flags.given("distance");
  if (positional.size() != 1 || out.empty()) throw UsageError{"render needs INPUT and -o OUT.png"};
  if (backend != "cpu" && backend != "vulkan") {
    fmt::print(stderr, "error: unknown backend '{}' (cpu or vulkan)\n", backend);
    return kExitUsage;
  }
  const auto raster_path = splatcast::vk::parse_raster_path(raster_name);
  if (!raster_path) throw UsageError{"--raster: " + raster_path.message()};
  if (key_bits != 16 && key_bits != 24 && key_bits != 32) throw UsageError{"--key-bits: 16, 24 or 32"};
  if (!pose_file.empty() && !motion.empty()) throw UsageError{"give --pose-file or --motion, not both"};
  if (turntable > 0 && clip_frames > 0) throw UsageError{"give --turntable or --frames, not both"};
  for (double c : bg) {
    if (c < 0 || c > 1) throw UsageError{"--background values must be in [0, 1]"};
  }
  const fs::path input = positional[0];
  ThreadPool pool(threads);
  std::optional<Model> model;
  GaussianCloud cloud;
  std::array<double, 3> target = {target_flag[0], target_flag[1], target_flag[2]};
  double distance = distance_flag;
  std::optional<Camera> base_camera;
  if (ext_of(input) == ".ply") {
    PlyReadOptions po;
    po.dc_is_rgb = dc_is_rgb;
    auto scene = read_inria_ply(input, po);
    if (!scene) {
      fmt::print(stderr, "error: {}\n", scene.message());
      return kExitFailed;
    }
    cloud = scene_to_cloud(*scene);
    double radius = 1;
    std::array<double, 3> centre{};
    frame_scene(cloud, centre, radius);
    if (!flags.given("target")) target = centre;
    if (!has_distance) distance = radius / std::tan(fov * 3.14159265358979 / 360.0) * 1.15;
    spdlog::info("render: {} Gaussians from {} (SH degree {}), framing centre ({:.3f}, {:.3f}, {:.3f}) radius {:.3f}",
                 scene->size(), input.string(), scene->sh_degree, centre[0], centre[1], centre[2], radius);
  } else {
    auto m = ModelReader::open(input);
    if (!m) {
      fmt::print(stderr, "error: {}\n", m.message());
      return kExitFailed;
    }
    model = std::move(*m);
    // The model's own camera, unless the user asked for an orbit, a size or a turntable.
    if (model->default_camera() && !orbit_given && !size_given && turntable == 0) base_camera = *model->default_camera();
  }
  if (!camera_file.empty()) {
    std::ifstream in(camera_file);
    if (!in) {
      fmt::print(stderr, "error: cannot open camera file {}\n", camera_file);
      return kExitFailed;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    auto cam = camera_from_json(ss.str());
    if (!cam) {
      fmt::print(stderr, "error: {}: {}\n", camera_file, cam.message());
      return kExitFailed;
    }
    base_camera = *cam;
    if (turntable > 0) throw UsageError{"--turntable orbits the avatar; it cannot be combined with --camera"};
  }

  PoseSequence poses;
  poses.frames = {rest_pose()};
  if (!pose_file.empty() || !motion.empty()) {
    if (!model) throw UsageError{"a PLY scene is static: --pose-file and --motion apply to models"};
    auto seq = motion.empty() ? read_pose_source(pose_file) : procedural_motion(motion, 4.0, 30.0);
    if (!seq) {
      fmt::print(stderr, "error: {}\n", seq.message());
      return kExitFailed;
    }
    poses = std::move(*seq);
  }
  if (fs::path(out).has_parent_path()) fs::create_directories(fs::path(out).parent_path());

  std::optional<Decoder> decoder;
  if (model && backend == "cpu") decoder.emplace(*model, &pool);
  Rasterizer raster(&pool);
  RasterOptions ro;
  ro.background = {static_cast<float>(bg[0]), static_cast<float>(bg[1]), static_cast<float>(bg[2])};
  std::unique_ptr<splatcast::vk::Context> vk_context;
  std::unique_ptr<splatcast::vk::Renderer> vk_renderer;
  if (backend == "vulkan") {
    splatcast::vk::ContextOptions co;
    co.validation = vk_validation;
    auto ctx = splatcast::vk::Context::create(co);
    if (!ctx) {
      fmt::print(stderr, "error: {}\n", ctx.message());
      return kExitFailed;
    }
    vk_context = std::move(*ctx);
    auto r = splatcast::vk::Renderer::create(*vk_context);
    if (!r) {
      fmt::print(stderr, "error: {}\n", r.message());
      return kExitFailed;
    }
    vk_renderer = std::move(*r);
    const auto loaded = model ? vk_renderer->load(*model) : vk_renderer->load_scene(cloud);
    if (!loaded) {
      fmt::print(stderr, "error: {}\n", loaded.message());
      return kExitFailed;
    }
    spdlog::info("render: Vulkan device {}", vk_context->device_name());
  }
  const int views = std::max({1, turntable, clip_frames});
  ImageF image;
  for (int v = 0; v < views; ++v) {
    const size_t f = (static_cast<size_t>(frame) + static_cast<size_t>(v) * static_cast<size_t>(clip_frames > 0 ? step : 1)) % poses.frames.size();
    DecodeTimings dt;
    if (decoder) decoder->decode(poses.frames[f], cloud, &dt);
    Camera cam;
    if (base_camera) {
      cam = *base_camera;
    } else {
      // The orbit follows the avatar over the floor unless --fixed-camera.
      std::array<double, 3> t = target;
      if (!fixed_camera && model) t[0] += poses.frames[f][0], t[2] += poses.frames[f][2];
      cam = Camera::orbit(t, azimuth + (turntable > 0 ? 360.0 * v / views : 0.0), elevation, distance, width, height, fov);
    }
    const fs::path path = turntable > 0 || clip_frames > 0 ? sequence_path(out, v) : fs::path(out);
    if (vk_renderer) {
      splatcast::vk::RenderOptions vo;
      vo.background = ro.background;
      vo.raster = *raster_path;
      vo.quad_key_bits = key_bits;
      auto img = vk_renderer->render(poses.frames[f], cam, vo);
      if (!img) {
        fmt::print(stderr, "error: {}\n", img.message());
        return kExitFailed;
      }
      if (auto s = write_png(path, *img); !s) {
        fmt::print(stderr, "error: {}\n", s.message());
        return kExitFailed;
      }
      const auto& t = vk_renderer->timings();
      spdlog::info("render: [{}/{}] frame {} -> {} ({}x{}, vulkan {}, {} {}, GPU {:.1f} ms: decode {:.1f}, sort {:.1f}, raster {:.1f})",
                   v + 1, views, f, path.string(), cam.width, cam.height, splatcast::vk::raster_path_name(t.raster), t.pairs,
                   t.raster == splatcast::vk::RasterPath::kQuads ? "splats" : "pairs", t.total_ms, t.decode_ms, t.sort_ms, t.raster_ms);
      continue;
    }
    RasterTimings rt;
    raster.render(cloud, cam, ro, image, &rt);
    if (auto s = write_png(path, to_rgb8(image)); !s) {
      fmt::print(stderr, "error: {}\n", s.message());
      return kExitFailed;
    }
    spdlog::info("render: [{}/{}] frame {} -> {} ({}x{}, {} visible, decode {:.1f} ms, raster {:.1f} ms)", v + 1, views, f,
                 path.string(), cam.width, cam.height, rt.visible, dt.total_ms, rt.total_ms);
  }
  return kExitOk;
}

int cmd_convert(int argc, char** argv) {
  Command flags(kConvertHelp);
  bool dc_is_rgb = false, y_up = false;
  std::string name, motion;
  std::vector<std::string> positional;
  flags.toggle("--dc-is-rgb", dc_is_rgb);
  flags.toggle("--y-up", y_up);
  flags.text("--name", name);
  flags.text("--motion", motion);
  flags.positionals(positional);
  if (!flags.parse(argc, argv, 2)) return kExitOk;
  if (!motion.empty()) {
    if (positional.size() != 1 || ext_of(positional[0]) != ".spt") throw UsageError{"convert --motion NAME needs one OUT.spt"};
    auto seq = procedural_motion(motion, 4.0, 30.0);
    if (!seq) {
      fmt::print(stderr, "error: {}\n", seq.message());
      return kExitFailed;
    }
    const fs::path out = positional[0];
    if (out.has_parent_path()) fs::create_directories(out.parent_path());
    if (auto s = write_pose_track(track_from_sequence(*seq), out); !s) {
      fmt::print(stderr, "error: {}\n", s.message());
      return kExitFailed;
    }
    spdlog::info("convert: procedural motion '{}', {} frames at {:.2f} fps -> {}", motion, seq->frames.size(), seq->fps, out.string());
    return kExitOk;
  }
  if (positional.size() != 2) throw UsageError{"convert needs IN and OUT"};
  const fs::path in = positional[0], out = positional[1];
  const std::string ei = ext_of(in), eo = ext_of(out);
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  auto fail = [](const std::string& m) {
    fmt::print(stderr, "error: {}\n", m);
    return kExitFailed;
  };
  if (ei == ".ply" && eo == ".sca") {
    PlyReadOptions po;
    po.dc_is_rgb = dc_is_rgb;
    auto scene = read_inria_ply(in, po);
    if (!scene) return fail(scene.message());
    auto data = model_from_scene(*scene, name.empty() ? in.stem().string() : name);
    if (!data) return fail(data.message());
    if (auto s = write_model_file(*data, out); !s) return fail(s.message());
    spdlog::info("convert: {} Gaussians {} -> {}", scene->size(), in.string(), out.string());
    return kExitOk;
  }
  if (ei == ".sca" && eo == ".ply") {
    auto model = ModelReader::open(in);
    if (!model) return fail(model.message());
    const PlyScene scene = scene_from_model(to_model_data(*model));
    if (auto s = write_inria_ply(scene, out); !s) return fail(s.message());
    spdlog::info("convert: {} canonical Gaussians {} -> {}", scene.size(), in.string(), out.string());
    return kExitOk;
  }
  if ((ei == ".bvh" || ei == ".npz" || ei == ".spt") && eo == ".spt") {
    std::vector<std::string> warnings;
    Result<PoseSequence> seq = ei == ".npz" ? read_amass_npz(in, AmassOptions{!y_up}) : read_pose_source(in, &warnings);
    if (!seq) return fail(seq.message());
    for (const auto& w : warnings) spdlog::warn("convert: {}", w);
    if (auto s = write_pose_track(track_from_sequence(*seq), out); !s) return fail(s.message());
    spdlog::info("convert: {} frames at {:.2f} fps {} -> {}", seq->frames.size(), seq->fps, in.string(), out.string());
    return kExitOk;
  }
  throw UsageError{fmt::format("convert: no conversion from '{}' to '{}' (see splatcast convert --help)", ei, eo)};
}

int cmd_compare(int argc, char** argv) {
  const char* usage = "usage: splatcast compare A.png B.png [--min-psnr DB]\n  prints PSNR and SSIM; with --min-psnr, exit 1 below it\n";
  Command flags(usage);
  double min_psnr = -1;
  flags.number("--min-psnr", min_psnr, -1, 1000);
  std::vector<std::string> positional;
  if (int rc = 0; !only_arguments(flags, argc, argv, positional, 2, usage, rc)) return rc;
  auto x = read_png(positional[0]);
  auto y = read_png(positional[1]);
  for (const auto* r : {&x, &y}) {
    if (!*r) {
      fmt::print(stderr, "error: {}\n", r->message());
      return kExitFailed;
    }
  }
  if (x->width != y->width || x->height != y->height) {
    fmt::print(stderr, "error: sizes differ ({}x{} vs {}x{})\n", x->width, x->height, y->width, y->height);
    return kExitFailed;
  }
  const double p = psnr(*x, *y);
  fmt::print("PSNR {:.2f} dB  SSIM {:.5f}\n", p, ssim(*x, *y));
  return min_psnr >= 0 && p < min_psnr ? kExitFailed : kExitOk;
}

int cmd_bvh(int argc, char** argv) {
  const char* usage = "usage: splatcast bvh FILE.bvh\n  prints the rig, how its joints map onto SMPL-X, and the retarget scale\n";
  Command flags(usage);
  std::vector<std::string> positional;
  if (int rc = 0; !only_arguments(flags, argc, argv, positional, 1, usage, rc)) return rc;
  auto bvh = read_bvh(positional[0]);
  if (!bvh) {
    fmt::print(stderr, "error: {}\n", bvh.message());
    return kExitFailed;
  }
  BvhRetargetReport report;
  auto seq = retarget_bvh(*bvh, standard_rest_joints(), &report);
  if (!seq) {
    fmt::print(stderr, "error: {}\n", seq.message());
    return kExitFailed;
  }
  fmt::print("{}: {} joints, {} channels, {} frames at {:.2f} fps ({:.2f} s)\n", positional[0], bvh->joints.size(),
             bvh->channels_per_frame, bvh->frame_count, 1.0 / bvh->frame_time, bvh->frame_count * bvh->frame_time);
  const auto& pelvis = bvh->joints[static_cast<size_t>(report.source_of_joint[0])].name;
  std::string above;
  for (int j : report.above_pelvis) above += fmt::format("{}'{}'", above.empty() ? "" : " > ", bvh->joints[static_cast<size_t>(j)].name);
  fmt::print("pelvis '{}' (where the legs and the spine branch){}\n", pelvis,
             above.empty() ? ", the root" : fmt::format(", below {}: their motion is composed into the root", above));
  fmt::print("scale {:.5f} m per unit; {}\n", report.scale, report.facing);
  fmt::print("rest pose: upper arms {:.0f}° below horizontal, pelvis tilted {:.0f}°\n\n", report.arm_drop_degrees,
             report.pelvis_tilt_degrees);
  fmt::print("{:<16} {}\n", "SMPL-X joint", "BVH joint");
  for (int j = 0; j < 22; ++j) {
    const int s = report.source_of_joint[static_cast<size_t>(j)];
    fmt::print("{:<16} {}\n", joint_name(j), s < 0 ? "(none: follows its parent)" : bvh->joints[static_cast<size_t>(s)].name);
  }
  for (const auto& w : report.warnings) fmt::print("warning: {}\n", w);
  return kExitOk;
}

}  // namespace

// "90s", "10m", "2h", "7d" or plain seconds.
int64_t parse_duration(const std::string& text) {
  if (text.empty()) throw UsageError{"--ttl: empty"};
  int64_t unit = 1;
  std::string digits = text;
  switch (text.back()) {
    case 's': unit = 1; digits.pop_back(); break;
    case 'm': unit = 60; digits.pop_back(); break;
    case 'h': unit = 3600; digits.pop_back(); break;
    case 'd': unit = 86400; digits.pop_back(); break;
    default: break;
  }
  char* end = nullptr;
  const long long v = std::strtoll(digits.c_str(), &end, 10);
  if (digits.empty() || *end != '\0' || v <= 0 || v > 10LL * 365 * 86400 / unit) throw UsageError{"--ttl: '" + text + "' is not a duration like 90s, 10m, 2h, 7d"};
  return v * unit;
}

int cmd_token(int argc, char** argv) {
  namespace srv = splatcast::protocol;
  Command flags(kTokenHelp);
  srv::TokenClaims claims;
  std::string grants_text = "subscribe", ttl_text = "10m", secret_file;
  int64_t not_before = 0;
  flags.text("--room", claims.room);
  flags.text("--identity", claims.identity);
  flags.text("--grants", grants_text);
  flags.text("--ttl", ttl_text);
  flags.number("--not-before", not_before, -1e9, 1e9);
  flags.text("--secret-file", secret_file);
  if (!flags.parse(argc, argv, 2)) return kExitOk;
  auto grants = srv::parse_grants(grants_text);
  if (!grants) throw UsageError{"--grants: " + grants.message()};
  claims.grants = *grants;
  const int64_t ttl = parse_duration(ttl_text);
  if (claims.room.empty() || claims.identity.empty()) throw UsageError{"token needs --room and --identity"};
  if (claims.room != "*") {
    if (auto r = srv::check_room_name(claims.room)) throw UsageError{"--room: " + r->message};
  }
  auto secret = srv::load_token_secret(secret_file);
  if (!secret || !*secret) {
    fmt::print(stderr, "error: {}\n", secret ? "no secret (--secret-file or $SPLATCAST_TOKEN_SECRET)" : secret.message());
    return kExitFailed;
  }
  const int64_t now = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  claims.issued_at = now;
  claims.not_before = now + not_before;
  claims.expires = now + not_before + ttl;
  fmt::print("{}\n", srv::issue_token(claims, **secret));
  return kExitOk;
}

int cmd_recording(int argc, char** argv) {
  Command flags("usage: splatcast recording FILE.scr\n\nPrints a room recording's start, its participants and streams (with\n"
            "their frame counts and times), and how it ends: an end record, or where reading stopped.\n");
  std::vector<std::string> positional;
  flags.positionals(positional);
  if (!flags.parse(argc, argv, 2)) return kExitOk;
  if (positional.size() != 1) throw UsageError{"recording needs one FILE.scr"};
  namespace srv = splatcast::protocol;
  auto reader = srv::RecordingReader::open(positional[0]);
  if (!reader) {
    fmt::print(stderr, "error: {}\n", reader.message());
    return kExitFailed;
  }
  const auto& start = (*reader)->start();
  struct StreamInfo {
    std::string who, avatar;
    uint64_t frames = 0;
    int64_t first = 0, last = 0;
  };
  std::map<uint32_t, StreamInfo> streams;
  uint64_t joins = 0, leaves = 0;
  std::optional<splatcast::proto::RecordingEnd> end;
  int64_t last_time = start.start_time_us();
  splatcast::proto::Participant p;
  splatcast::proto::PoseFrame f;
  while (auto r = (*reader)->next()) {
    last_time = std::max(last_time, r->time_us);
    if ((r->type == srv::RecordType::kPresent || r->type == srv::RecordType::kJoined) && p.ParseFromString(r->payload)) {
      ++joins;
      if (p.stream_id() != 0) {
        auto& s = streams[p.stream_id()];
        s.who = p.display_name().empty() ? p.identity() : p.display_name();
        s.avatar = p.avatar().content_id().substr(0, 12);
      }
    } else if (r->type == srv::RecordType::kLeft) {
      ++leaves;
    } else if (r->type == srv::RecordType::kFrame && f.ParseFromString(r->payload)) {
      auto& s = streams[f.stream_id()];
      if (s.frames++ == 0) s.first = r->time_us;
      s.last = r->time_us;
    } else if (r->type == srv::RecordType::kEnd) {
      end.emplace();
      (void)end->ParseFromString(r->payload);
    }
  }
  fmt::print("{}: room '{}', recorded on {} by {} (format {})\n", positional[0], start.room(), start.node_id(), start.software(),
             start.format_version());
  fmt::print("  {:.3f} s, {} joins, {} leaves, {} streams\n", static_cast<double>(last_time - start.start_time_us()) * 1e-6, joins,
             leaves, streams.size());
  for (const auto& [id, s] : streams) {
    fmt::print("  stream {:>6}  {:<20} avatar {:<12}  {:>7} frames  {:.3f}..{:.3f} s\n", id, s.who.empty() ? "?" : s.who, s.avatar,
               s.frames, static_cast<double>(s.first - start.start_time_us()) * 1e-6,
               static_cast<double>(s.last - start.start_time_us()) * 1e-6);
  }
  if (end) {
    fmt::print("  ends cleanly: {} ({} frames dropped by a full buffer)\n", end->reason(), end->frames_dropped());
  } else if (!(*reader)->stopped().empty()) {
    fmt::print("  cut short: {} (everything before it is intact)\n", (*reader)->stopped());
  } else {
    fmt::print("  no end record: still being written, or its server stopped without closing it\n");
  }
  return kExitOk;
}

int cmd_pack(int argc, char** argv) {
  const char* usage = R"(usage: splatcast pack IN.sca OUT.sca [--levels L] [--file-order] [--unpack [--prefix BYTES]] [--no-deflate]

Writes the packed encoding of a model (docs/model-packing.md): positions in their component's box
at 11/11/10 bits, rotations as smallest-three, scales, colours, opacities and weights at 8 bits on
per-component ranges, MLP and blendshape rows at 8 bits with a scale per row, all deflated. Every
reader (the server, splatcast-client, the page) takes either encoding; the packed file is what is
served and hashed.

The file is progressive: a head (the MLPs, the node blendshapes, the ranges, the kept lists) and
then L levels of Gaussians, most important on screen first (opacity x area), each level as many
as all before it, so a viewer renders a coarse avatar from a prefix and refines it as the rest
arrives. The parts are printed.

  --levels L     levels of Gaussians, 1 to 15 (default 4: 1/8, 1/8, 1/4, 1/2 of them)
  --file-order   levels in the model's own order rather than by importance (for comparison)
  --unpack       a packed (or any) model written back in the §6 layout
  --prefix B     with --unpack: the preview a viewer renders from the packed file's first B bytes
                 (the levels that arrived whole; the rest invisible)
  --no-deflate   the parts stored as they are
)";
  Command flags(usage);
  bool unpack = false, no_deflate = false, file_order = false;
  uint32_t levels = PackOptions{}.levels;
  double prefix = -1;
  flags.toggle("--unpack", unpack);
  flags.number("--prefix", prefix, 0, 9.0e15);
  flags.toggle("--no-deflate", no_deflate);
  flags.toggle("--file-order", file_order);
  flags.number("--levels", levels, 1, kMaxPackedLevels);
  std::vector<std::string> positional;
  flags.positionals(positional);
  if (!flags.parse(argc, argv, 2)) return kExitOk;
  if (positional.size() != 2) throw UsageError{"pack needs IN and OUT"};
  const auto t0 = std::chrono::steady_clock::now();
  if (prefix >= 0) {
    if (!unpack) throw UsageError{"--prefix goes with --unpack"};
    auto bytes = read_file_bytes(positional[0], kDefaultMaxModelBytes, "model");
    if (!bytes) {
      fmt::print(stderr, "error: {}\n", bytes.message());
      return kExitFailed;
    }
    const auto first = std::span<const std::byte>(*bytes).first(std::min<size_t>(bytes->size(), static_cast<size_t>(prefix)));
    auto preview = ModelReader::preview(first);
    if (!preview) {
      fmt::print(stderr, "error: {}\n", preview.message());
      return kExitFailed;
    }
    if (auto st = write_file_atomic(positional[1], preview->model.layout_bytes(), "model"); !st) {
      fmt::print(stderr, "error: {}\n", st.message());
      return kExitFailed;
    }
    fmt::print("{}: the first {} bytes hold {} of {} levels ({} of {} Gaussians) -> {}\n", positional[0], first.size(), preview->levels_present,
               preview->levels, preview->gaussians_present, preview->model.counts().num_gaussians, positional[1]);
    return kExitOk;
  }
  auto model = ModelReader::load(positional[0]);
  if (!model) {
    fmt::print(stderr, "error: {}\n", model.message());
    return kExitFailed;
  }
  std::vector<std::byte> out;
  if (unpack) {
    const auto layout = model->layout_bytes();
    out.assign(layout.begin(), layout.end());
  } else {
    PackOptions options;
    options.deflate = !no_deflate;
    options.levels = levels;
    options.importance_order = !file_order;
    auto packed = pack_model(to_model_data(*model), options);
    if (!packed) {
      fmt::print(stderr, "error: {}\n", packed.message());
      return kExitFailed;
    }
    out = std::move(*packed);
  }
  if (auto st = write_file_atomic(positional[1], out, "model"); !st) {
    fmt::print(stderr, "error: {}\n", st.message());
    return kExitFailed;
  }
  auto back = ModelReader::parse(out);  // what any reader will make of it
  if (!back) {
    fmt::print(stderr, "error: the written file does not read back: {}\n", back.message());
    return kExitFailed;
  }
  fmt::print("{}: {} bytes ({:.2f} MB) -> {}: {} bytes ({:.2f} MB, {:.2f}x), sha256 {} in {:.1f} s\n", positional[0],
             model->file_bytes().size(), static_cast<double>(model->file_bytes().size()) / 1e6, positional[1], out.size(),
             static_cast<double>(out.size()) / 1e6, static_cast<double>(model->file_bytes().size()) / static_cast<double>(out.size()),
             back->content_id(), ms_since(t0) / 1000);
  if (auto layout = packed_layout(out); layout) {
    for (size_t p = 0; p < layout->parts.size(); ++p) {
      fmt::print("  {:<8} bytes {:>9}-{:<9} ({:.2f} MB; a preview from {:.2f} MB)\n", p == 0 ? "head" : fmt::format("level {}", p),
                 layout->parts[p].begin, layout->parts[p].end, static_cast<double>(layout->parts[p].stored_bytes) / 1e6,
                 static_cast<double>(layout->parts[p].end) / 1e6);
    }
  }
  return kExitOk;
}

int cmd_pose_coding(int argc, char** argv) {
  const char* usage = R"(usage: splatcast pose-coding SOURCE [--fps N] [--frames N] [--drop P] [--seed S]

Plays a motion (a procedural name: walk, wave, squat, idle; or a BVH, npz or .spt file) through
the server's pose coding (docs/pose-coding.md) and prints, one JSON line a frame, what a viewer
that takes deltas is sent: {"sequence", "capture_time_us", "coded" (hex), "pose" (the 79 values
it decodes to)}. --drop P: that share of the frames is replaced by latest-wins before it is sent
(the next goes as a key frame). A summary goes to stderr.

  --fps N      frames a second (default 60; files are taken at their own rate)
  --frames N   at most N frames (default: the whole motion, 4 s of a procedural one)
  --drop P     0..1 (default 0)
  --seed S     of the drops (default 1)
)";
  Command flags(usage);
  double fps = 60, drop = 0;
  int max_frames = 0, seed = 1;
  flags.number("--fps", fps, 1, 1000);
  flags.number("--frames", max_frames, 0, 10000000);
  flags.number("--drop", drop, 0, 1);
  flags.number("--seed", seed, 0, 1 << 30);
  std::vector<std::string> positional;
  flags.positionals(positional);
  if (!flags.parse(argc, argv, 2)) return kExitOk;
  if (positional.size() != 1) throw UsageError{"pose-coding needs one SOURCE"};
  const auto names = procedural_motion_names();
  Result<PoseSequence> motion = std::find(names.begin(), names.end(), positional[0]) != names.end()
                                    ? procedural_motion(positional[0], 4.0, fps)
                                    : read_pose_source(positional[0]);
  if (!motion) {
    fmt::print(stderr, "error: {}\n", motion.message());
    return kExitFailed;
  }
  namespace protocol = splatcast::protocol;
  protocol::PoseStreamEncoder encoder;
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::bernoulli_distribution dropped(drop);
  const int64_t t0 = 1'800'000'000'000'000;
  const auto clock0 = protocol::Clock::now();
  protocol::Outbox viewer(1 << 20);  // one viewer that takes deltas: its outbox picks each form
  viewer.set_delta_coding(true);
  uint64_t sent = 0, bytes = 0;
  const size_t n = max_frames > 0 ? std::min(motion->frames.size(), static_cast<size_t>(max_frames)) : motion->frames.size();
  for (size_t i = 0; i < n; ++i) {
    const auto at = std::chrono::microseconds(static_cast<int64_t>(1e6 * static_cast<double>(i) / motion->fps));
    splatcast::proto::ServerMessage m;
    protocol::encode_pose(motion->frames[i], *m.mutable_frame());
    m.mutable_frame()->set_stream_id(1);
    m.mutable_frame()->set_sequence(i + 1);
    m.mutable_frame()->set_capture_time_us(t0 + at.count());
    PoseParams received{};
    (void)protocol::decode_pose(m.frame(), received);
    const protocol::SharedMessage frame = protocol::encode(std::move(m));
    auto coded = encoder.encode(frame, clock0 + at);
    if (!coded) {
      fmt::print(stderr, "error: frame {}: not a valid pose\n", i);
      return kExitFailed;
    }
    viewer.push_frame(1, frame, coded);
    if (dropped(rng)) continue;  // left unsent: the next frame replaces it (latest-wins)
    const protocol::SharedMessage out = viewer.pop(protocol::Clock::now());
    viewer.completed();
    ++sent;
    bytes += out->bytes.size();
    PoseParams pose{};  // what the server got (f16), in fixed point
    protocol::from_fixed(protocol::to_fixed(received), pose);
    std::string hex;
    for (unsigned char c : out->message.frame().coded()) hex += fmt::format("{:02x}", c);
    fmt::print("{{\"sequence\":{},\"capture_time_us\":{},\"coded\":\"{}\",\"pose\":[{}]}}\n", out->message.frame().sequence(),
               out->message.frame().capture_time_us(), hex, fmt::join(pose, ","));
  }
  fmt::print(stderr, "{}: {} frames sent of {}, {} key frames, {:.1f} bytes a ServerMessage\n", positional[0], sent, n, viewer.key_frames_sent(),
             sent ? static_cast<double>(bytes) / static_cast<double>(sent) : 0.0);
  return kExitOk;
}

int main(int argc, char** argv) {
  spdlog::set_pattern("[%H:%M:%S.%e] %v");
  if (argc < 2 || std::string(argv[1]) == "help" || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    fmt::print("{}", kMainHelp);
    return argc < 2 ? kExitUsage : kExitOk;
  }
  const std::string cmd = argv[1];
  try {
    if (cmd == "info") return cmd_info(argc, argv);
    if (cmd == "validate") return cmd_validate(argc, argv);
    if (cmd == "make-demo") return cmd_make_demo(argc, argv);
    if (cmd == "render") return cmd_render(argc, argv);
    if (cmd == "convert") return cmd_convert(argc, argv);
    if (cmd == "bvh") return cmd_bvh(argc, argv);
    if (cmd == "compare") return cmd_compare(argc, argv);
    if (cmd == "token") return cmd_token(argc, argv);
    if (cmd == "recording") return cmd_recording(argc, argv);
    if (cmd == "pose-coding") return cmd_pose_coding(argc, argv);
    if (cmd == "pack") return cmd_pack(argc, argv);
    fmt::print(stderr, "error: unknown command '{}'\n\n{}", cmd, kMainHelp);
    return kExitUsage;
  } catch (const UsageError& e) {
    fmt::print(stderr, "error: {}\n(run splatcast {} --help)\n", e.message, cmd);
    return kExitUsage;
  }
}
