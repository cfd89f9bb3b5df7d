// splatcast-train: synthetic captures, training (DESIGN §8) and evaluation.
#include <fmt/format.h>

#include <chrono>

#include "splatcast/core/model_file.h"
#include "splatcast/core/pose_track.h"
#include "splatcast/cli/args.h"
#include "splatcast/cli/command.h"
#include "splatcast/train/body_fit.h"
#include "splatcast/train/calibration.h"
#include "splatcast/train/capture.h"
#include "splatcast/train/easymocap.h"
#include "splatcast/train/figures.h"
#include "splatcast/train/import.h"
#include "splatcast/train/multiview.h"
#include "splatcast/train/synth.h"
#include "splatcast/train/trainer.h"

using namespace splatcast;
using cli::Command;
using cli::UsageError;

namespace {

const char* kHelp = R"(splatcast-train — turn a multi-view capture into a Splatcast avatar (.sca).

usage: splatcast-train <command> [arguments] [--help]

commands:
  synth -o DIR              write a synthetic capture (a procedurally clothed, posed human)
  train CAPTURE -o OUT.sca  train an avatar on a capture (stage 1, pruning, stage 2, f16 export)
  eval CAPTURE MODEL.sca    PSNR/SSIM on held-out cameras and poses, side-by-side PNGs
  check CAPTURE             validate a capture folder (capture.json, every image and mask)
  calibration FILE          read a camera calibration (Qualisys .qca.txt, OpenCV intri.yml + extri.yml)
  import -o DIR ...         a real recording's videos + calibration → undistorted, synchronised frames
  import-easymocap DATASET -o CAPTURE   an EasyMocap / ZJU-MoCap dataset (its SMPL fits and masks) → a capture
  triangulate RECORDING     its tracked landmarks in 3D: reprojection error per camera, frame offsets
  fit RECORDING             the subject's skeleton and each frame's pose, and how well they fit
  figure CAPTURE A.sca ...  ground truth | each model on one view, with error maps (one PNG)
  inspect CAPTURE M.sca     where the pose-dependent colour lives and which components err (PNGs, CSV)
  plot-sweep SWEEP.csv      plot bench/bench_sweep.sh's table (PSNR and model MB per swept value)

The capture format is docs/capture-format.md. Exit codes: 0 success, 1 failure, 2 bad usage.
)";

const char* kSynthHelp = R"(usage: splatcast-train synth -o DIR [options]

  --preset P              global (default: a directional light on every posed normal, the stress case)
                          or studio (ambient light, local occlusion, folds, sliding cloth, rigid shoes and
                          hair, a face driven by the expression; 256 x 342, 2 rings of 8 cameras, 400 frames)
  --width W --height H    image size per camera (default 96 x 128)
  --cameras N             ring cameras around the subject (default 8, at least 8), plus one from above
  --rings N               1 or 2 rings of cameras (the second at 35°; default 1, studio 2)
  --held-out-cameras N    extra ring cameras for evaluation (default 2)
  --frames N              training frames (default 300), from the BVH files and procedural motions
  --held-out-frames N     frames of a motion never trained on (default 60)
  --gaussians N           ground-truth density (default 120000)
  --shared-data DIR       where walk_120fps.bvh, mixamo_rig.bvh, mocapbank_clip.bvh are (default ../shared/data)
  --seed S                (default 11)
)";

const char* kTrainHelp = R"(usage: splatcast-train train CAPTURE -o OUT.sca [options]

  --preset P              tiny (seconds), small (default: trains here in minutes), medium (60K/256/5K, K=6K,
                          12,000 iterations: about 40 minutes on the studio capture), paper (200K/256/10K, K=20K)
  --gaussians N --components G --features B --hidden H --nodes NS     override the preset's model
  --iterations N          stage-1 iterations       --stage2 N   stage-2 iterations
  --keep K                blendshape rows kept per attribute by variance pruning (0: no pruning)
  --lambda-ssim X         D-SSIM weight (default 0.2)     --lambda-corrective X (default 1)
  --local-pose            each component's MLP sees only the pose angles of the joints its Gaussians
                          are skinned to and their neighbours (the default)
  --global-pose           every component's MLP sees the whole 63-D body pose (the ablation's baseline)
  --rigid                 no pose-dependent correctives: every MLP input weight stays zero, so the
                          Gaussians are rigidly skinned on a learned canonical shape (a baseline)
  --no-girths             with a subject's skeleton, keep the template's limbs as thick as the body's
                          scale makes them (default: as thick as the masks show them)
  --refine-poses          learn a correction of each training frame's pose with the model (through the
                          skinning; bounded, zero in the mean): the default for captures with a subject
                          skeleton, whose poses are fitted; --eval then poses the training frames so
  --no-refine-poses       train on the capture's poses as they are (the default for synthetic captures)
  --random-background     a random background colour behind each training view, the target recomposited
                          from the capture's masks, so no Gaussian can stand in for the background at a
                          silhouette: the default for captures with a subject skeleton (few real views)
  --fixed-background      always the capture's background (the default for synthetic captures)
  --poses-out FILE.spt    the poses the model was trained on, every frame of the capture (refined
                          training frames; held-out ones as fitted), for eval/figure --poses
  --checkpoint FILE       save every --checkpoint-every iterations (default 1000) and after each stage
  --resume                continue from --checkpoint if it exists
  --log FILE.csv          the run log (stage, iteration, loss, l1, dssim, psnr, seconds)
  --plot FILE.png         training curves (red: loss, log scale; blue: PSNR)
  --eval DIR              evaluate the exported model afterwards (metrics go into its provenance)
  --seed S                (default 3)
)";

// What a command could not do: main prints it as "error: …" and exits with 1.
struct Failure {
  std::string message;
};
template <class T>
T value_or_fail(core::Result<T> r) {
  if (!r) throw Failure{r.message()};
  return std::move(*r);
}
void ok_or_fail(const core::Status& s) {
  if (!s) throw Failure{s.message()};
}

int cmd_synth(int argc, char** argv) {
  Command c(kSynthHelp);
  std::string out, preset = "global", shared_data = "../shared/data";
  // The sizes override the preset's, so they are applied after it.
  std::optional<int> width, height, cameras, rings, held_out_cameras, frames, held_out_frames;
  std::optional<uint32_t> gaussians;
  std::optional<uint64_t> seed;
  c.text("-o,--output", out);
  c.text("--preset", preset);
  c.number("--width", width, 16, 4096);
  c.number("--height", height, 16, 4096);
  c.number("--cameras", cameras, 8, 64);
  c.number("--rings", rings, 1, 2);
  c.number("--held-out-cameras", held_out_cameras, 0, 16);
  c.number("--frames", frames, 1, 100000);
  c.number("--held-out-frames", held_out_frames, 0, 10000);
  c.number("--gaussians", gaussians, 1000, 1 << 24);
  c.number("--seed", seed, 0, 1e15);
  c.text("--shared-data", shared_data);
  if (!c.parse(argc, argv, 2)) return 0;
  if (preset != "global" && preset != "studio") throw UsageError{"--preset: global or studio"};
  train::SynthOptions o = preset == "studio" ? train::studio_synth_options() : train::SynthOptions{};
  o.width = width.value_or(o.width);
  o.height = height.value_or(o.height);
  o.ring_cameras = cameras.value_or(o.ring_cameras);
  o.ring_heights = rings.value_or(o.ring_heights);
  o.held_out_cameras = held_out_cameras.value_or(o.held_out_cameras);
  o.frames = frames.value_or(o.frames);
  o.held_out_frames = held_out_frames.value_or(o.held_out_frames);
  o.gaussians = gaussians.value_or(o.gaussians);
  o.seed = seed.value_or(o.seed);
  o.shared_data = shared_data;
  if (out.empty()) throw UsageError{"synth needs -o DIR"};
  if (!std::filesystem::exists(o.shared_data / "walk_120fps.bvh")) {
    fmt::print(stderr, "synth: {} has no BVH files; using procedural motions only\n", o.shared_data.string());
    o.shared_data.clear();
  }
  const auto t0 = std::chrono::steady_clock::now();
  ok_or_fail(train::make_synthetic_capture(out, o, [](const std::string& line) { fmt::print(stderr, "{}\n", line); }));
  fmt::print(stderr, "synth: wrote {} in {:.1f} s\n", out, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return 0;
}

int cmd_check(int argc, char** argv) {
  Command command("usage: splatcast-train check CAPTURE\n");
  std::vector<std::string> positional;
  command.positionals(positional);
  if (!command.parse(argc, argv, 2)) return 0;
  if (positional.size() != 1) throw UsageError{"check needs CAPTURE"};
  const auto c = value_or_fail(train::load_capture(positional[0]));
  fmt::print("{}: {} cameras ({} held out), {} frames ({} held out), images and masks present\n", c.name, c.cameras.size(),
             c.held_out_cameras.size(), c.frames.size(), c.held_out_frames.size());
  return 0;
}

int cmd_calibration(int argc, char** argv) {
  Command command(R"(usage: splatcast-train calibration FILE [--sizes CAMERA=WxH,...]

Reads a camera calibration and prints each camera as the trainer sees it (OpenCV axes, metres,
the file's own world): image size, focal lengths, principal point, lens distortion, where it
stands and where it looks. FILE: a Qualisys *.qca.txt, or an OpenCV/EasyMocap intri.yml (its
extri.yml beside it) or the folder holding both.
  --sizes LIST  CAMERA=WxH, comma-separated: the image sizes of cameras the file gives none for
                (EasyMocap's often do not)
)");
  std::vector<std::string> positional, size_flags;
  std::string size_list;
  command.positionals(positional);
  command.text("--sizes", size_list);
  if (!command.parse(argc, argv, 2)) return 0;
  if (positional.size() != 1) throw UsageError{"calibration needs FILE"};
  for (size_t start = 0; start < size_list.size();) {
    const size_t comma = std::min(size_list.find(',', start), size_list.size());
    if (comma > start) size_flags.push_back(size_list.substr(start, comma - start));
    start = comma + 1;
  }
  train::ImageSizes sizes;
  for (const auto& f : size_flags) {
    const size_t eq = f.rfind('='), x = f.rfind('x');
    int w = 0, h = 0;
    if (eq == std::string::npos || x == std::string::npos || x < eq || std::sscanf(f.c_str() + eq + 1, "%dx%d", &w, &h) != 2 || w < 1 || h < 1) {
      throw UsageError{"--sizes wants CAMERA=WxH,..., e.g. 01=1920x1080 (got '" + f + "')"};
    }
    sizes[f.substr(0, eq)] = {w, h};
  }
  const auto cams = value_or_fail(train::read_calibration(positional[0], sizes));
  fmt::print("{}: {} cameras\n", positional[0], cams.size());
  fmt::print("{:<10} {:>11} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8}  {:<24} {:<22}\n", "camera", "size", "fx", "fy", "cx", "cy", "k1",
             "k2", "k3", "p1", "p2", "centre (m)", "looking along");
  for (const auto& c : cams) {
    const auto& k = c.camera;
    const auto& R = k.rotation;
    const auto& t = k.translation;
    const double centre[3] = {-(R[0] * t[0] + R[3] * t[1] + R[6] * t[2]), -(R[1] * t[0] + R[4] * t[1] + R[7] * t[2]), -(R[2] * t[0] + R[5] * t[1] + R[8] * t[2])};
    fmt::print("{:<10} {:>11} {:>9.2f} {:>9.2f} {:>9.2f} {:>9.2f} {:>8.4f} {:>8.4f} {:>8.4f} {:>8.5f} {:>8.5f}  ({:6.2f}, {:6.2f}, {:6.2f})   ({:5.2f}, {:5.2f}, {:5.2f}){}\n",
               c.name, fmt::format("{}x{}", k.width, k.height), k.fx, k.fy, k.cx, k.cy, c.distortion.k1, c.distortion.k2, c.distortion.k3, c.distortion.p1,
               c.distortion.p2, centre[0], centre[1], centre[2], R[6], R[7], R[8], c.active ? "" : "  (inactive)");
  }
  return 0;
}

// --frames A:B (clock frames A up to, not including, B) with --step: the first frame and how many.
void parse_frame_range(const std::string& frames, int step, int& first, int& count) {
  if (frames.empty()) return;
  int a = 0, b = 0;
  char tail = 0;
  if (std::sscanf(frames.c_str(), "%d:%d%c", &a, &b, &tail) != 2 || a < 0 || b <= a) throw UsageError{"--frames wants A:B with 0 <= A < B (got '" + frames + "')"};
  first = a;
  count = (b - a + step - 1) / step;
}

int cmd_import_easymocap(int argc, char** argv) {
  Command c(R"(usage: splatcast-train import-easymocap DATASET -o CAPTURE [options]

Imports a dataset in the EasyMocap / ZJU-MoCap layout as a capture the trainer reads, with no
tracking: the dataset's SMPL or SMPL-X fits are the poses (SMPL's body joints 0-21 are SMPL-X's and
ours), its masks the subject. DATASET holds intri.yml and extri.yml, images/<camera>/<frame>.jpg,
mask/ or mask_cihp/<camera>/<frame>.png, and per-frame parameters output-smpl-3d/smpl/<frame>.json
([{"id", "Rh", "Th", "poses", "shapes"}]); optional joints/<frame>.json (the SMPL joints in the
world, EasyMocap's keypoints3d layout) give the subject's own skeleton. Images are undistorted,
resized and composited on white by their masks. Layout and conversion: docs/capture-format.md.

  -o CAPTURE          the capture folder (appears only once complete)
  --scale S           the capture's images over the dataset's (default 0.5)
  --cameras LIST      only these cameras, comma-separated (default: every calibrated one with images)
  --frames A:B        frames A up to, not including, B, counted in name order (default: all)
  --step N            every N-th frame (default 1)
  --params DIR        the per-frame SMPL/SMPL-X parameters (default: the layout's)
  --masks DIR         the masks, <camera>/<frame>.png (default: mask/ or mask_cihp/)
  --joints DIR        the per-frame SMPL joints (default: joints/ when there is one)
  --person ID         the subject's id in the parameters (default: the lowest in the first frame)
  --up AXIS           the dataset world's up axis: z (default: EasyMocap's and ZJU-MoCap's), y or -y
  --held-out-cameras L   cameras kept for evaluation, comma-separated
  --held-out-frames N    the last N frames kept for evaluation (default 0)
  --name NAME --source TEXT   the capture's name and provenance (its origin and licence)
  --force             replace CAPTURE if it exists
)");
  std::vector<std::string> positional;
  train::EasyMocapOptions o;
  o.scale = 0.5;
  std::string out, cameras, frames, params, masks, joints, held_cams;
  std::optional<int> person;
  c.positionals(positional);
  c.text("-o,--output", out);
  c.number("--scale", o.scale, 0.02, 1.0);
  c.text("--cameras", cameras);
  c.text("--frames", frames);
  c.number("--step", o.step, 1, 10000);
  c.text("--params", params);
  c.text("--masks", masks);
  c.text("--joints", joints);
  c.number("--person", person, 0, 1000000);
  c.text("--up", o.up);
  c.text("--held-out-cameras", held_cams);
  c.number("--held-out-frames", o.held_out_frames, 0, 100000);
  c.text("--name", o.name);
  c.text("--source", o.source);
  c.toggle("--force", o.overwrite);
  if (!c.parse(argc, argv, 2)) return 0;
  if (positional.size() != 1 || out.empty()) throw UsageError{"import-easymocap needs DATASET and -o CAPTURE"};
  if (o.source.size() > 1024) throw UsageError{"--source: at most 1024 bytes"};
  parse_frame_range(frames, o.step, o.first, o.count);
  o.dataset = positional[0];
  o.output = out;
  o.params = params;
  o.masks = masks;
  o.joints = joints;
  o.person = person;
  o.cameras = cli::split_list(cameras);
  o.held_out_cameras = cli::split_list(held_cams);
  const auto r = value_or_fail(train::import_easymocap(o, [](const std::string& line) { fmt::print(stderr, "{}\n", line); }));
  for (const auto& w : r.warnings) fmt::print(stderr, "warning: {}\n", w);
  fmt::print("{}: {} cameras, {} frames; skeleton {}; upright {:.2f}; imported in {:.1f} s\n", r.output.string(), r.cameras, r.frames,
             r.measured_skeleton ? fmt::format("measured from the joints (they land {:.1f} mm from the dataset's, median)", r.joint_error_mm)
                                 : std::string("built-in (no joints)"),
             r.upright, r.seconds);
  return 0;
}

int cmd_import(int argc, char** argv) {
  Command c(R"(usage: splatcast-train import --calibration FILE (--videos DIR | CAMERA=PATH ...) -o DIR [options]

Imports a real multi-view recording: each camera's video (anything Debian's libavcodec decodes) or
folder of images (.png, .jpg, sorted by name) is decoded, undistorted with the calibration's lens
(radial k1-k3, tangential p1 p2), resized and put on one frame clock; DIR gets recording.json and
images/<camera>/<frame>.png (docs/capture-format.md, "Recordings"). DIR appears only once complete.

  --calibration FILE  Qualisys *.qca.txt, or OpenCV/EasyMocap intri.yml (extri.yml beside it) or their folder
  --videos DIR        the folder holding each camera's <camera>.<ext> video or <camera>/ image folder
  CAMERA=PATH         one camera's video or image folder (instead of, or overriding, --videos)
  --cameras LIST      import only these cameras, comma-separated (default: every active one)
  --scale S           the training size over the calibrated size (default 0.5)
  --frames A:B        clock frames A up to, not including, B (default: all that every camera has)
  --step N            every N-th frame (default 1)
  --offset LIST       CAMERA=N,...: the camera's frame N shows the clock's frame 0 (cameras out of sync)
  --name NAME         the recording's name (default: DIR's)
  --source TEXT       where it comes from and its licence: kept in recording.json, the captures fitted
                      on it and the notes of every model trained on them (at most 1024 bytes)
  --force             replace DIR if it exists
)");
  std::string calibration, videos, out, cameras, frames, offsets, name, source;
  std::vector<std::string> positional;
  train::ImportOptions o;
  c.text("--calibration", calibration);
  c.text("--videos", videos);
  c.text("-o,--output", out);
  c.text("--cameras", cameras);
  c.number("--scale", o.scale, 0.02, 1.0);
  c.text("--frames", frames);
  c.number("--step", o.step, 1, 10000);
  c.text("--offset", offsets);
  c.text("--name", name);
  c.text("--source", source);
  c.toggle("--force", o.overwrite);
  c.positionals(positional);
  if (!c.parse(argc, argv, 2)) return 0;
  if (calibration.empty()) throw UsageError{"import needs --calibration FILE"};
  if (out.empty()) throw UsageError{"import needs -o DIR"};
  if (videos.empty() && positional.empty()) throw UsageError{"import needs --videos DIR or CAMERA=PATH arguments"};
  const auto pair = [](const std::string& item, const char* what) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) throw UsageError{fmt::format("{} wants CAMERA=VALUE (got '{}')", what, item)};
    return std::pair{item.substr(0, eq), item.substr(eq + 1)};
  };
  for (const auto& p : positional) {
    auto [camera, path] = pair(p, "a source");
    o.sources[camera] = path;
  }
  for (const auto& item : cli::split_list(offsets)) {
    auto [camera, value] = pair(item, "--offset");
    char* end = nullptr;
    const long v = std::strtol(value.c_str(), &end, 10);
    if (*end || v < 0 || v > 1000000) throw UsageError{fmt::format("--offset {}: a frame count 0..1000000", item)};
    o.offsets[camera] = static_cast<int>(v);
  }
  parse_frame_range(frames, o.step, o.first, o.count);
  o.calibration = calibration;
  o.media_dir = videos;
  o.cameras = cli::split_list(cameras);
  o.output = out;
  o.name = name;
  if (source.size() > 1024) throw UsageError{"--source: at most 1024 bytes"};
  o.source = source;
  const auto r = value_or_fail(train::import_recording(o, [](const std::string& line) { fmt::print(stderr, "{}\n", line); }));
  for (const auto& w : r.warnings) fmt::print(stderr, "warning: {}\n", w);
  fmt::print("{}: {} cameras, {} frames at {:.2f} fps, imported in {:.1f} s\n", r.output.string(), r.cameras.size(), r.frames.size(), r.fps, r.seconds);
  return 0;
}

int cmd_triangulate(int argc, char** argv) {
  Command c(R"(usage: splatcast-train triangulate RECORDING [options]

Triangulates the body landmarks scripts/track-recording.mjs found in each camera of an imported
recording: each view weighted by the landmark's visibility, a view dropped while it lies further
than --max-error from the point the others agree on. First, the arms or legs a view read
left-for-right are swapped back where the other views agree. Prints each camera's reprojection
error in source pixels over the 16 body landmarks (shoulders to toes), the limb groups swapped
back, and the frame offset that brings each camera closest to the others (re-import with --offset
when one is not 0).

  --max-error PX      source pixels (default 20)
  --min-visibility V  (default 0.5)
  --sync-range N      frame offsets tried, -N..N (default 6; 0: no estimate)
)");
  std::vector<std::string> positional;
  train::TriangulationOptions o;
  int range = 6;
  c.positionals(positional);
  c.number("--max-error", o.max_error_px, 0.5, 10000);
  c.number("--min-visibility", o.min_visibility, 0, 1);
  c.number("--sync-range", range, 0, 120);
  if (!c.parse(argc, argv, 2)) return 0;
  if (positional.size() != 1) throw UsageError{"triangulate needs RECORDING"};
  const auto rec = value_or_fail(train::load_recording(positional[0]));
  auto tracks = value_or_fail(train::load_tracks(rec));
  const auto swaps = train::fix_left_right(rec, tracks, o);
  const auto t = train::triangulate(rec, tracks, o);
  fmt::print("{}: {} cameras, {} frames; body landmarks triangulated: {} of {}\n", rec.name, rec.cameras.size(), rec.frames.size(), t.body_points,
             t.body_points + t.body_points_missing);
  fmt::print("{:<10} {:>8} {:>9} {:>14} {:>11} {:>13}\n", "camera", "used", "dropped", "median (px)", "p90 (px)", "L/R swapped");
  for (size_t i = 0; i < t.cameras.size(); ++i) {
    const auto& cf = t.cameras[i];
    fmt::print("{:<10} {:>8} {:>9} {:>14.2f} {:>11.2f} {:>13}\n", cf.camera, cf.used, cf.dropped, cf.median, cf.p90, i < swaps.size() ? swaps[i] : 0);
  }
  if (range > 0) {
    const auto offsets = train::estimate_offsets(rec, tracks, range, o);
    if (offsets.empty()) fmt::print("(offsets need at least three cameras)\n");
    for (const auto& e : offsets) {
      fmt::print("offset {:<10} {:+d} frames: {:.2f} px against the others' points ({:.2f} at 0; {} landmarks)\n", e.camera, e.best, e.error_at_best,
                 e.error_at_zero, e.samples);
    }
  }
  return 0;
}

int cmd_fit(int argc, char** argv) {
  Command c(R"(usage: splatcast-train fit RECORDING [options]

Fits the subject's body to a tracked recording: triangulates the landmarks (as triangulate does),
measures the bones (median over frames, left and right pooled) and builds the subject's rest
skeleton on them (the built-in one scaled to the legs, the torso, shoulder and hip widths and the
eight limb bones set to the medians), then solves each frame's pose on it by inverse kinematics
(mocap::LandmarkSolver: joint limits, hinged knees and elbows, smoothing over time) and refines it
by Gauss-Newton against the triangulated points, then against every camera's tracked landmarks
(their reprojection error, a Huber kernel for the views the tracker got wrong), and smooths the
poses over time. Prints the bones with their spread over frames
and the fitted body's reprojection error per camera in source pixels over the 16 body landmarks
(over every view, and over the views the triangulation kept), and its frame-to-frame jitter.

  --max-error PX      triangulation: source pixels (default 20)
  --smooth-cutoff HZ  the landmark solver's One Euro filter: its cutoff for a still body (default 1)
  --smooth-beta B     how fast the cutoff rises with speed, per m/s (default 8)
  --no-smooth         no One Euro filter in the landmark solver
  --no-joint-limits   joints may take any rotation
  --no-refine         the landmark solver's poses as they are (default: each refined by Gauss-Newton
                      on the landmarks' distances to the triangulated points)
  --no-refine-views   stop there (default: then refined on the views' 2D landmarks, each view's
                      reprojection error in source pixels, Huber at 10 px, visibility-weighted)
  --views-huber PX    that kernel's corner, source pixels (default 10)
  --views-prior P     its pull towards the pose before it, pixels per radian or metre (default 10)
  --views-all         refine on every view with visibility >= 0.5 (default: the views the
                      triangulation kept for that landmark; the ones it dropped disagree)
  --smooth-poses S    then the poses smoothed over time by a Gaussian of S frames, zero phase
                      (default 1; 0: not smoothed) — the tracker's frame-to-frame jitter out
  --temporal-prior P  and each frame refined again in its views, pulled towards its smoothed pose
                      by P pixels per radian or metre (default 0: the smoothed poses as they are)
  -o CAPTURE          write the capture the trainer reads (version 2, with the subject's skeleton): the
                      images composited on white by MediaPipe's person mask, cleared outside the
                      fitted body's box
  --scale S           the capture's images over the recording's (default 1)
  --no-hull           keep each view's mask as it is inside the box (default: cut to the multi-view
                      agreement: voxels of the body's box, 2 cm, that all views but one see as the person)
  --held-out-cameras L   cameras kept for evaluation, comma-separated
  --held-out-frames N    the last N frames kept for evaluation (default 0)
  --force             replace CAPTURE if it exists
  --draw FRAME:FILE.png   that frame of every camera side by side, 320 pixels high: the tracked
                      landmarks (green) and the fitted skeleton (red)
  --motion FILE.spt   the fitted poses as a pose track at the recording's rate (what splatcast-server
                      --demo-motion and splatcast-publish play; on the subject's skeleton)
)");
  std::vector<std::string> positional;
  train::TriangulationOptions o;
  train::BodyFitOptions fo;
  train::FittedCaptureOptions co;
  std::string out, held_cams, draw, motion;
  bool no_smooth = false, no_limits = false, no_refine = false, no_refine_views = false, no_hull = false;
  c.positionals(positional);
  c.toggle("--no-refine", no_refine);
  c.toggle("--no-refine-views", no_refine_views);
  c.number("--views-huber", fo.views_huber_px, 0.1, 1000);
  c.number("--views-prior", fo.views_prior_px, 0, 1e6);
  c.number("--smooth-poses", fo.temporal_sigma_frames, 0, 100);
  c.number("--temporal-prior", fo.temporal_prior_px, 0, 1e6);
  bool all_views = false;
  c.toggle("--views-all", all_views);
  c.toggle("--no-hull", no_hull);
  c.text("--draw", draw);
  c.text("--motion", motion);
  c.text("-o,--output", out);
  c.number("--scale", co.scale, 0.02, 1.0);
  c.text("--held-out-cameras", held_cams);
  c.number("--held-out-frames", co.held_out_frames, 0, 100000);
  c.toggle("--force", co.overwrite);
  c.number("--max-error", o.max_error_px, 0.5, 10000);
  c.number("--smooth-cutoff", fo.smooth_min_cutoff_hz, 0.01, 1000);
  c.number("--smooth-beta", fo.smooth_beta, 0, 1000);
  c.toggle("--no-smooth", no_smooth);
  c.toggle("--no-joint-limits", no_limits);
  if (!c.parse(argc, argv, 2)) return 0;
  if (positional.size() != 1) throw UsageError{"fit needs RECORDING"};
  fo.smooth = !no_smooth;
  fo.joint_limits = !no_limits;
  fo.refine = !no_refine;
  fo.refine_views = !no_refine_views;
  fo.views_kept_only = !all_views;
  co.hull = !no_hull;
  long draw_frame = -1;
  if (!draw.empty()) {
    const size_t colon = draw.find(':');
    char* end = nullptr;
    draw_frame = colon == std::string::npos ? -1 : std::strtol(draw.c_str(), &end, 10);
    if (colon == std::string::npos || end != draw.c_str() + colon || draw_frame < 0 || colon + 1 == draw.size()) {
      throw UsageError{"--draw wants FRAME:FILE.png (got '" + draw + "')"};
    }
  }
  const auto rec = value_or_fail(train::load_recording(positional[0]));
  auto tracks = value_or_fail(train::load_tracks(rec));
  const auto swaps = train::fix_left_right(rec, tracks, o);
  for (size_t i = 0; i < swaps.size(); ++i) {
    if (swaps[i]) fmt::print("{}: left and right swapped back in {} limb groups (arms or legs)\n", rec.cameras[i].id, swaps[i]);
  }
  const auto t = train::triangulate(rec, tracks, o);
  const auto to_ours = train::z_up_to_y_up();
  const auto skeleton = value_or_fail(train::fit_skeleton(t, to_ours));
  fmt::print("{}: the subject's bones over {} frames (the rest placed by proportion: x{:.3f})\n", rec.name, rec.frames.size(), skeleton.scale);
  fmt::print("{:<28} {:>10} {:>9} {:>9} {:>13}\n", "bone", "median (m)", "spread", "samples", "built-in (m)");
  for (const auto& b : skeleton.bones) fmt::print("{:<28} {:>10.3f} {:>8.1f}% {:>9} {:>13.3f}\n", b.name, b.median_m, 100 * b.spread, b.samples, b.template_m);
  const auto fit = train::fit_poses(rec, tracks, t, skeleton, to_ours, rec.fps, fo);
  fmt::print("fitted body: landmarks {:.1f} mm from the triangulated points (median), jitter {:.1f} mm (their second difference over frames, "
             "median); {} frames without hips\n",
             1000 * fit.median_distance_m, 1000 * fit.median_jitter_m, fit.frames_without_body);
  fmt::print("{:<10} {:>10} {:>12} {:>9}   {:>20} {:>24}\n", "camera", "landmarks", "median (px)", "p90 (px)", "kept views: median", "triangulated median (px)");
  for (size_t i = 0; i < fit.cameras.size(); ++i) {
    const auto& cf = fit.cameras[i];
    fmt::print("{:<10} {:>10} {:>12.2f} {:>9.2f}   {:>20.2f} {:>24.2f}\n", cf.camera, cf.errors.size(), cf.median, cf.p90, cf.median_kept,
               t.cameras[i].median);
  }
  if (!draw.empty()) {
    ok_or_fail(train::draw_fit(rec, tracks, fit, skeleton, to_ours, static_cast<int>(draw_frame), 320, draw.substr(draw.find(':') + 1)));
    fmt::print("drew frame {} to {}\n", draw_frame, draw.substr(draw.find(':') + 1));
  }
  if (!motion.empty()) {
    core::PoseSequence sequence;
    sequence.fps = rec.fps > 0 ? rec.fps : 30.0;
    sequence.frames = fit.poses;
    sequence.source = rec.name;
    ok_or_fail(core::write_pose_track(core::track_from_sequence(sequence), motion));
    fmt::print("wrote {}: {} frames at {:.2f} fps\n", motion, sequence.frames.size(), sequence.fps);
  }
  if (!out.empty()) {
    co.output = out;
    co.held_out_cameras = cli::split_list(held_cams);
    const auto written = value_or_fail(train::write_fitted_capture(rec, fit, skeleton, to_ours, co));
    const auto& capture = written.capture;
    if (co.hull) {
      std::string cut;
      for (size_t i = 0; i < written.hull_removed.size(); ++i) cut += fmt::format("{}{} {:.2f}%", i ? ", " : "", capture.cameras[i].id, 100 * written.hull_removed[i]);
      fmt::print("masks: the multi-view hull cut away {} of the person masks\n", cut);
    }
    fmt::print("wrote {}: {} cameras ({} held out), {} frames ({} held out)\n", out, capture.cameras.size(), capture.held_out_cameras.size(),
               capture.frames.size(), capture.held_out_frames.size());
  }
  return 0;
}

void print_eval(const train::EvalResult& e) {
  fmt::print("held-out cameras: PSNR {:.2f} dB  SSIM {:.4f}  subject PSNR {:.2f} dB  subject SSIM {:.4f}  ({} views)\n", e.psnr_heldout_camera,
             e.ssim_heldout_camera, e.psnr_subject_camera, e.ssim_subject_camera, e.views_camera);
  fmt::print("held-out poses:   PSNR {:.2f} dB  SSIM {:.4f}  subject PSNR {:.2f} dB  subject SSIM {:.4f}  ({} views)\n", e.psnr_heldout_pose,
             e.ssim_heldout_pose, e.psnr_subject_pose, e.ssim_subject_pose, e.views_pose);
  if (e.empty_views) fmt::print("({} views without the subject in view were skipped)\n", e.empty_views);
  fmt::print("decode: {:.2f} ms per frame (CPU reference)\n", e.decode_ms);
}

int cmd_train(int argc, char** argv) {
  Command c(kTrainHelp);
  std::string preset = "small", out, checkpoint, log_csv, plot_png, eval_dir, poses_out;
  std::vector<std::string> positional;
  // The model's sizes and the schedule override the preset's, so they are applied after it.
  std::optional<uint32_t> gaussians, components, features, hidden, nodes, keep;
  std::optional<int> iterations, stage2, checkpoint_every;
  std::optional<double> lambda_ssim, lambda_corrective;
  std::optional<uint64_t> seed;
  bool resume = false, local_pose = false, global_pose = false, rigid = false, no_girths = false, refine = false, no_refine = false;
  bool random_background = false, fixed_background = false;
  c.text("--preset", preset);
  c.toggle("--rigid", rigid);
  c.toggle("--no-girths", no_girths);
  c.toggle("--refine-poses", refine);
  c.toggle("--no-refine-poses", no_refine);
  c.toggle("--random-background", random_background);
  c.toggle("--fixed-background", fixed_background);
  c.toggle("--local-pose", local_pose);
  c.toggle("--global-pose", global_pose);
  c.text("-o,--output", out);
  c.number("--gaussians", gaussians, 16, 1 << 24);
  c.number("--components", components, 1, 65535);
  c.number("--features", features, 1, 64);
  c.number("--hidden", hidden, 1, 256);
  c.number("--nodes", nodes, 1, 1 << 24);
  c.number("--iterations", iterations, 0, 1e8);
  c.number("--stage2", stage2, 0, 1e8);
  c.number("--keep", keep, 0, 1 << 24);
  c.number("--lambda-ssim", lambda_ssim, 0, 1);
  c.number("--lambda-corrective", lambda_corrective, 0, 1e6);
  c.number("--seed", seed, 0, 1e15);
  c.text("--checkpoint", checkpoint);
  c.number("--checkpoint-every", checkpoint_every, 1, 1e8);
  c.toggle("--resume", resume);
  c.text("--log", log_csv);
  c.text("--plot", plot_png);
  c.text("--eval", eval_dir);
  c.text("--poses-out", poses_out);
  c.positionals(positional);
  if (!c.parse(argc, argv, 2)) return 0;
  auto o_or = train::preset(preset);
  if (!o_or) throw UsageError{o_or.message()};
  train::TrainOptions o = *o_or;
  o.gaussians = gaussians.value_or(o.gaussians);
  o.components = components.value_or(o.components);
  o.features = features.value_or(o.features);
  o.hidden = hidden.value_or(o.hidden);
  o.nodes = nodes.value_or(o.nodes);
  o.stage1_iterations = iterations.value_or(o.stage1_iterations);
  o.stage2_iterations = stage2.value_or(o.stage2_iterations);
  o.keep = keep.value_or(o.keep);
  o.lambda_ssim = lambda_ssim.value_or(o.lambda_ssim);
  o.lambda_corrective = lambda_corrective.value_or(o.lambda_corrective);
  o.seed = seed.value_or(o.seed);
  o.checkpoint = checkpoint;
  o.checkpoint_every = checkpoint_every.value_or(o.checkpoint_every);
  o.resume = resume;
  if (local_pose && global_pose) throw UsageError{"--local-pose and --global-pose exclude each other"};
  o.local_pose = !global_pose;
  if (rigid && (local_pose || global_pose)) throw UsageError{"--rigid has no pose inputs: it excludes --local-pose and --global-pose"};
  o.rigid = rigid;
  o.girths_from_masks = !no_girths;
  if (refine && no_refine) throw UsageError{"--refine-poses and --no-refine-poses exclude each other"};
  if (refine) o.refine_poses = train::TrainOptions::Refine::kOn;
  if (no_refine) o.refine_poses = train::TrainOptions::Refine::kOff;
  if (random_background && fixed_background) throw UsageError{"--random-background and --fixed-background exclude each other"};
  if (random_background) o.background = train::TrainOptions::Background::kRandom;
  if (fixed_background) o.background = train::TrainOptions::Background::kFixed;
  o.log_csv = log_csv;
  o.plot_png = plot_png;
  if (positional.size() != 1 || out.empty()) throw UsageError{"train needs CAPTURE and -o OUT.sca"};
  if (o.resume && o.checkpoint.empty()) throw UsageError{"--resume needs --checkpoint FILE"};
  const auto capture = value_or_fail(train::load_capture(positional[0]));
  auto say = [](const std::string& line) { fmt::print(stderr, "{}\n", line); };
  auto result = value_or_fail(train::train(capture, o, say));
  result.model.metrics["train_psnr"] = result.final_psnr;
  result.model.metrics["train_seconds"] = result.seconds;
  if (!result.refined_poses.empty()) {
    result.model.metrics["pose_refinement_median_deg"] = result.pose_rotation_median_deg;
    result.model.metrics["pose_refinement_root_median_mm"] = result.pose_translation_median_mm;
  }
  ok_or_fail(core::write_model_file(result.model, out));
  fmt::print(stderr, "train: wrote {} ({:.2f} MB) after {:.0f} s; last training PSNR {:.2f} dB\n", out,
             static_cast<double>(std::filesystem::file_size(out)) / 1e6, result.seconds, result.final_psnr);
  if (!poses_out.empty()) {
    ok_or_fail(core::write_pose_track(train::refined_pose_track(capture, result), poses_out));
    fmt::print(stderr, "train: wrote the trained poses to {}\n", poses_out);
  }
  if (!eval_dir.empty()) {
    // The held-out cameras see the training frames as the model was trained on them (refined); the
    // held-out frames keep the fit's poses, as a new motion would come.
    const auto e = value_or_fail(train::evaluate(train::with_refined_poses(capture, result), out, eval_dir));
    print_eval(e);
    result.model.metrics["psnr_heldout_camera"] = e.psnr_heldout_camera;
    result.model.metrics["ssim_heldout_camera"] = e.ssim_heldout_camera;
    result.model.metrics["psnr_heldout_pose"] = e.psnr_heldout_pose;
    result.model.metrics["ssim_heldout_pose"] = e.ssim_heldout_pose;
    result.model.metrics["psnr_subject_heldout_camera"] = e.psnr_subject_camera;
    result.model.metrics["psnr_subject_heldout_pose"] = e.psnr_subject_pose;
    result.model.metrics["ssim_subject_heldout_camera"] = e.ssim_subject_camera;
    result.model.metrics["ssim_subject_heldout_pose"] = e.ssim_subject_pose;
    ok_or_fail(core::write_model_file(result.model, out));
  }
  return 0;
}

int cmd_eval(int argc, char** argv) {
  Command c(
      "usage: splatcast-train eval CAPTURE MODEL.sca [--out DIR] [--stride N] [--poses FILE.spt]\n\n"
      "  --poses FILE.spt   pose the training frames as the model was trained (train --poses-out): the\n"
      "                     held-out cameras' figure of a model trained with --refine-poses\n");
  std::string out_dir, poses;
  int stride = 10;
  std::vector<std::string> positional;
  c.text("--out", out_dir);
  c.number("--stride", stride, 1, 1e6);
  c.text("--poses", poses);
  c.positionals(positional);
  if (!c.parse(argc, argv, 2)) return 0;
  if (positional.size() != 2) throw UsageError{"eval needs CAPTURE and MODEL.sca"};
  auto capture = value_or_fail(train::load_capture(positional[0]));
  if (!poses.empty()) capture = value_or_fail(train::with_poses_from(capture, poses));
  print_eval(value_or_fail(train::evaluate(capture, positional[1], out_dir, stride)));
  return 0;
}

int cmd_figure(int argc, char** argv) {
  Command c(R"(usage: splatcast-train figure CAPTURE MODEL.sca [MODEL.sca ...] -o FIG.png [options]

  --camera ID             the view's camera (default: the first training camera)
  --frame N               the frame index (default: the middle held-out frame, a pose never trained on)
  --labels A,B,...        column names (default: the models' file names)
  --poses A.spt,B.spt,... per model, the poses it was trained on (train --poses-out; '-': the capture's)
)");
  std::string out, labels, camera, poses;
  long frame = -1;
  std::vector<std::string> positional;
  c.text("-o,--output", out);
  c.text("--camera", camera);
  c.number("--frame", frame, 0, 1e9);
  c.text("--labels", labels);
  c.text("--poses", poses);
  c.positionals(positional);
  if (!c.parse(argc, argv, 2)) return 0;
  if (positional.size() < 2 || out.empty()) throw UsageError{"figure needs CAPTURE, at least one MODEL.sca and -o FIG.png"};
  train::ComparisonOptions o;
  o.camera = camera;
  o.frame = frame;
  o.labels = cli::split_list(labels);
  const auto capture = value_or_fail(train::load_capture(positional[0]));
  const std::vector<std::filesystem::path> models(positional.begin() + 1, positional.end());
  const auto pose_files = cli::split_list(poses);
  if (pose_files.size() > models.size()) throw UsageError{"--poses names more files than there are models"};
  for (const auto& file : pose_files) {
    o.poses.emplace_back();
    if (file == "-") continue;
    const auto posed = value_or_fail(train::with_poses_from(capture, file));
    for (const auto& fr : posed.frames) o.poses.back().push_back(fr.pose);
  }
  ok_or_fail(train::write_comparison(capture, models, o, out));
  fmt::print(stderr, "figure: wrote {}\n", out);
  return 0;
}

int cmd_inspect(int argc, char** argv) {
  Command c(R"(usage: splatcast-train inspect CAPTURE MODEL.sca --out DIR [--frames N] [--views N]

Decodes the model over N training frames (default 48) and prints how concentrated the per-Gaussian
colour variance over poses is (what variance pruning keeps), then attributes the error on N views
of held-out poses (default 4) to the local components. Writes DIR/variance.png,
DIR/component_error.png and DIR/component_error.csv.
)");
  std::string out;
  int frames = 48, views = 4;
  std::vector<std::string> positional;
  c.text("--out", out);
  c.number("--frames", frames, 2, 100000);
  c.number("--views", views, 1, 64);
  c.positionals(positional);
  if (!c.parse(argc, argv, 2)) return 0;
  if (positional.size() != 2) throw UsageError{"inspect needs CAPTURE and MODEL.sca"};
  const auto capture = value_or_fail(train::load_capture(positional[0]));
  const auto r = value_or_fail(train::inspect(capture, positional[1], out, static_cast<size_t>(frames), static_cast<size_t>(views)));
  fmt::print("colour variance over {} training frames, {} Gaussians: total {:.4g}\n", r.frames, r.gaussians, r.color_variance_total);
  for (const auto& [fraction, share] : r.variance_share) fmt::print("  top {:>4.0f}% of Gaussians hold {:5.1f}%\n", 100 * fraction, 100 * share);
  fmt::print("  (the model keeps colour rows for {} Gaussians)\n", r.kept_color);
  fmt::print("error on {} held-out-pose views by component (worst 8 of {}):\n", r.views, r.components.size());
  for (size_t i = 0; i < std::min<size_t>(8, r.components.size()); ++i) {
    const auto& ce = r.components[i];
    fmt::print("  component {:>4}: RMSE {:6.2f} over {:9.0f} pixel-weights, {:5} Gaussians, centre ({:+.2f}, {:+.2f}, {:+.2f}) m\n", ce.component,
               std::sqrt(ce.mse), ce.weight, ce.gaussians, ce.centre[0], ce.centre[1], ce.centre[2]);
  }
  return 0;
}

int cmd_plot_sweep(int argc, char** argv) {
  Command c("usage: splatcast-train plot-sweep SWEEP.csv -o PLOT.png\n\nSWEEP.csv: the columns sweep, value, psnr_pose, model_mb (bench/bench_sweep.sh writes it).\n");
  std::string out;
  std::vector<std::string> positional;
  c.text("-o,--output", out);
  c.positionals(positional);
  if (!c.parse(argc, argv, 2)) return 0;
  if (positional.size() != 1 || out.empty()) throw UsageError{"plot-sweep needs SWEEP.csv and -o PLOT.png"};
  ok_or_fail(train::plot_sweeps(positional[0], out));
  fmt::print(stderr, "plot-sweep: wrote {}\n", out);
  return 0;
}

int run_command(const std::string& cmd, int argc, char** argv) {
  if (cmd == "synth") return cmd_synth(argc, argv);
  if (cmd == "train") return cmd_train(argc, argv);
  if (cmd == "eval") return cmd_eval(argc, argv);
  if (cmd == "check") return cmd_check(argc, argv);
  if (cmd == "calibration") return cmd_calibration(argc, argv);
  if (cmd == "import") return cmd_import(argc, argv);
  if (cmd == "import-easymocap") return cmd_import_easymocap(argc, argv);
  if (cmd == "triangulate") return cmd_triangulate(argc, argv);
  if (cmd == "fit") return cmd_fit(argc, argv);
  if (cmd == "figure") return cmd_figure(argc, argv);
  if (cmd == "inspect") return cmd_inspect(argc, argv);
  if (cmd == "plot-sweep") return cmd_plot_sweep(argc, argv);
  fmt::print(stderr, "error: unknown command '{}'\n\n{}", cmd, kHelp);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    fmt::print("{}", kHelp);
    return argc < 2 ? 2 : 0;
  }
  const std::string cmd = argv[1];
  return cli::run_program("splatcast-train", [&] {
    try {
      return run_command(cmd, argc, argv);
    } catch (const Failure& f) {
      fmt::print(stderr, "error: {}\n", f.message);
      return 1;
    }
  });
}
