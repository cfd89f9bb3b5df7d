// Bytes a frame and angle error of the pose codings (docs/pose-coding.md), measured on real and
// procedural motions at 60 Hz: the f16 frame every viewer got before (the baseline) beside the
// fixed-point coding, without drops and with latest-wins replacing a share of the frames.
//
//   bench_pose_coding [--data DIR] [--drop P]
//
// Bytes are counted as the server writes them: the PoseFrame inside its ServerMessage, then with
// the WebSocket header (2 bytes up to 125 bytes of payload, else 4) and with gRPC's framing (a
// 5-byte message prefix and a 9-byte HTTP/2 DATA frame header, one per message). The angle error
// is per joint: the angle of R(source)ᵀ·R(decoded) over the 22 posed joints, against the
// publisher's own floats (end to end, the f16 hop from the publisher included) and against the
// f16 frame the server received (what the coding itself adds).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "bench_common.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/pose_track.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/protocol/pose_coding.h"
#include "splatcast/protocol/protocol.h"

namespace {

using namespace splatcast;
namespace fs = std::filesystem;

// `in` resampled to `fps` by linear interpolation of the parameters (a benchmark's input, not a
// renderer's: the joints move as smoothly as in the source).
core::PoseSequence resample(const core::PoseSequence& in, double fps) {
  core::PoseSequence out;
  out.fps = fps;
  out.source = in.source;
  if (in.frames.empty()) return out;
  const double seconds = static_cast<double>(in.frames.size() - 1) / in.fps;
  const auto n = static_cast<size_t>(seconds * fps) + 1;
  for (size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / fps * in.fps;
    const auto i = std::min(static_cast<size_t>(t), in.frames.size() - 1);
    const size_t j = std::min(i + 1, in.frames.size() - 1);
    const double a = t - static_cast<double>(i);
    core::PoseParams p{};
    for (size_t v = 0; v < p.size(); ++v) p[v] = static_cast<float>((1 - a) * in.frames[i][v] + a * in.frames[j][v]);
    out.frames.push_back(p);
  }
  return out;
}

double joint_error_deg(const core::PoseParams& a, const core::PoseParams& b, int joint) {
  const size_t o = static_cast<size_t>(core::kGlobalOrient + 3 * joint);
  const core::Mat3d ra = core::rodrigues(core::Vec3d(a[o], a[o + 1], a[o + 2]));
  const core::Mat3d rb = core::rodrigues(core::Vec3d(b[o], b[o + 1], b[o + 2]));
  return core::axis_angle_from_matrix(ra.transpose() * rb).norm() * 180.0 / M_PI;
}

struct Row {
  std::string motion, coding;
  size_t frames = 0;
  double payload = 0, message = 0, ws = 0, grpc = 0;  // mean bytes a frame
  double message_max = 0;
  double err_max = 0, err_mean = 0;    // degrees, against the publisher's floats
  double coding_max = 0;               // degrees, against the f16 frame the server got
  double root_mm = 0;                  // largest root translation error, mm
  double keys = 0;                     // share of frames sent as key frames
  double encode_us = 0;                // server cost a frame: f16 serialise, or both coded forms
};

size_t ws_bytes(size_t payload) { return payload + (payload <= 125 ? 2 : 4); }
size_t grpc_bytes(size_t payload) { return payload + 5 + 9; }

// Plays `motion` through one coding: "f16", or "delta" with `drop` of the frames replaced
// before they were written (the viewer then gets the next frame's key form, as the outbox does).
Row play(const std::string& name, const core::PoseSequence& motion, const std::string& coding, double drop) {
  Row row;
  row.motion = name;
  row.coding = coding == "f16" ? "f16 (baseline)" : drop > 0 ? fmt::format("delta, {:.0f}% replaced", 100 * drop) : "delta";
  protocol::PoseStreamEncoder encoder;
  protocol::PoseStreamDecoder decoder;
  std::mt19937 rng(7);
  std::bernoulli_distribution dropped(drop);
  const int64_t t0 = protocol::unix_time_us();
  const auto clock0 = protocol::Clock::now();
  protocol::Outbox viewer(1 << 20);  // one viewer's outbox: it picks each frame's form
  viewer.set_delta_coding(coding != "f16");
  double err_sum = 0;
  size_t err_n = 0;
  std::vector<double> encode_ms;
  for (size_t i = 0; i < motion.frames.size(); ++i) {
    const core::PoseParams& source = motion.frames[i];
    const uint64_t sequence = i + 1;
    const auto frame_time = std::chrono::microseconds(static_cast<int64_t>(1e6 * static_cast<double>(i) / motion.fps));
    // What the hub fans out: the publisher's f16 frame, stamped.
    proto::ServerMessage m;
    proto::PoseFrame& f = *m.mutable_frame();
    protocol::encode_pose(source, f);
    f.set_stream_id(3);
    f.set_sequence(sequence);
    f.set_capture_time_us(t0 + frame_time.count());
    f.set_server_delay_us(900 + static_cast<int64_t>(i % 7) * 100);
    core::PoseParams received{};
    (void)protocol::decode_pose(f, received);
    const double e0 = bench::now_ms();
    protocol::SharedMessage out = protocol::encode(m);
    protocol::SharedCodedFrame coded;
    if (coding != "f16") coded = encoder.encode(out, clock0 + frame_time);
    encode_ms.push_back(bench::now_ms() - e0);
    viewer.push_frame(3, out, coded);
    if (coding != "f16" && dropped(rng)) continue;  // left unsent: the next frame replaces it (latest-wins)
    out = viewer.pop(protocol::Clock::now());
    viewer.completed();
    core::PoseParams decoded{};
    if (decoder.decode(out->message.frame(), decoded) != protocol::PoseDecode::kDecoded ||
        decoder.capture_time_us() != f.capture_time_us()) {
      fmt::print(stderr, "error: {} frame {} did not decode to what was sent\n", name, sequence);
      std::exit(1);
    }
    ++row.frames;
    row.payload += static_cast<double>(coding == "f16" ? out->message.frame().pose().size() : out->message.frame().coded().size());
    row.message += static_cast<double>(out->bytes.size());
    row.message_max = std::max(row.message_max, static_cast<double>(out->bytes.size()));
    row.ws += static_cast<double>(ws_bytes(out->bytes.size()));
    row.grpc += static_cast<double>(grpc_bytes(out->bytes.size()));
    for (int j = 0; j < 22; ++j) {
      const double e = joint_error_deg(source, decoded, j);
      row.err_max = std::max(row.err_max, e);
      row.coding_max = std::max(row.coding_max, joint_error_deg(received, decoded, j));
      err_sum += e;
      ++err_n;
    }
    for (size_t v = 0; v < 3; ++v) row.root_mm = std::max(row.root_mm, 1000.0 * std::fabs(double{source[v]} - decoded[v]));
  }
  const double n = static_cast<double>(std::max<size_t>(row.frames, 1));
  row.payload /= n;
  row.message /= n;
  row.ws /= n;
  row.grpc /= n;
  row.err_mean = err_sum / static_cast<double>(std::max<size_t>(err_n, 1));
  row.keys = static_cast<double>(viewer.key_frames_sent()) / n;
  row.encode_us = 1000.0 * bench::median(encode_ms);
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path data = "../shared/data";
  double drop = 0.1;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--data") data = argv[i + 1];
    if (std::string(argv[i]) == "--drop") drop = std::atof(argv[i + 1]);
  }
  if (bench::has_flag(argc, argv, "--help")) {
    fmt::print("bench_pose_coding [--data DIR] [--drop P]: bytes a frame and angle error of the f16 and the delta pose coding\n");
    return 0;
  }
  constexpr double kFps = 60;
  std::vector<std::pair<std::string, core::PoseSequence>> motions;
  for (const char* name : {"walk", "wave", "squat"}) {
    auto m = core::procedural_motion(name, 8.0, kFps);
    if (m) motions.emplace_back(fmt::format("{} (procedural)", name), std::move(*m));
  }
  // Real motion: studio mocap clips (what a VMC or BVH source streams) and the tracked person of
  // the four-camera recording (assets/real-avatar-motion.spt: a fit, with a tracker's jitter).
  for (const auto& [file, label] : std::vector<std::pair<fs::path, std::string>>{
           {data / "walk_120fps.bvh", "walk_120fps.bvh (mocap)"},
           {data / "mocapbank_clip.bvh", "mocapbank_clip.bvh (mocap)"},
           {data / "mixamo_rig.bvh", "mixamo_rig.bvh (mocap)"},
           {"assets/real-avatar-motion.spt", "real-avatar-motion.spt (tracked)"}}) {
    std::vector<std::string> warnings;
    auto m = core::read_pose_source(file, &warnings);
    if (!m) {
      fmt::print(stderr, "skipping {}: {}\n", file.string(), m.message());
      continue;
    }
    motions.emplace_back(label, resample(*m, kFps));
  }
  fmt::print("Pose coding at {:.0f} Hz: mean bytes a frame on the wire, largest per-joint angle error (22 joints)\n\n", kFps);
  fmt::print("| motion | coding | frames | payload B | ServerMessage B (max) | WebSocket B | gRPC B | key frames | joint error max / mean ° (end to end) | coding error max ° (vs the f16 received) | root error max mm | encode µs |\n");
  fmt::print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const auto& [name, motion] : motions) {
    for (const auto& [coding, p] : std::vector<std::pair<std::string, double>>{{"f16", 0.0}, {"delta", 0.0}, {"delta", drop}}) {
      const Row r = play(name, motion, coding, p);
      fmt::print("| {} | {} | {} | {:.1f} | {:.1f} ({:.0f}) | {:.1f} | {:.1f} | {:.1f}% | {:.3f} / {:.4f} | {:.3f} | {:.3f} | {:.2f} |\n", r.motion,
                 r.coding, r.frames, r.payload, r.message, r.message_max, r.ws, r.grpc, 100 * r.keys, r.err_max, r.err_mean,
                 r.coding_max, r.root_mm, r.encode_us);
    }
  }
  fmt::print("\nTarget (issue 26): <= 100 B a frame on the wire at 60 Hz, <= 0.1° a joint.\n");
  return 0;
}
