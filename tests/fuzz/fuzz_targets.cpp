// libFuzzer entry points for every parser of untrusted bytes. One source, one target per parser,
// chosen at compile time by SPLATCAST_FUZZ_TARGET.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "splatcast/core/bvh.h"
#include "splatcast/core/camera.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/npz.h"
#include "splatcast/core/ply.h"
#include "splatcast/core/pose_track.h"
#include "splatcast/core/skeleton.h"
#if SPLATCAST_FUZZ_TARGET == 7
#include "splatcast/train/capture.h"
#endif
#if SPLATCAST_FUZZ_TARGET == 6
#include "splatcast/server/hub.h"
#include "splatcast/server/local_connection.h"
#include "splatcast/server/token.h"
#include <spdlog/spdlog.h>
#endif

using namespace splatcast::core;

#if SPLATCAST_FUZZ_TARGET == 6
namespace srv = splatcast::server;
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
#if SPLATCAST_FUZZ_TARGET == 1
  auto model = ModelReader::parse(bytes);
  if (model) {
    // A model the reader accepts must be safe to use: touch every tensor view.
    const ModelData d = to_model_data(*model);
    (void)d;
  }
#elif SPLATCAST_FUZZ_TARGET == 2
  PlyReadOptions o;
  o.max_vertices = 1u << 16;
  auto scene = parse_inria_ply(bytes, o);
  if (scene) (void)scene_to_cloud(*scene);
#elif SPLATCAST_FUZZ_TARGET == 3
  BvhLimits limits;
  limits.max_values = 1u << 20;
  auto bvh = parse_bvh(std::string_view(reinterpret_cast<const char*>(data), size), limits);
  if (bvh) (void)retarget_bvh(*bvh, standard_rest_joints());
#elif SPLATCAST_FUZZ_TARGET == 4
  NpzLimits limits;
  limits.max_array_bytes = 8u << 20;
  limits.max_total_bytes = 32u << 20;
  auto arrays = parse_npz(bytes, limits);
  if (arrays) (void)amass_from_npz(*arrays);
#elif SPLATCAST_FUZZ_TARGET == 5
  (void)parse_pose_track(bytes);
  (void)camera_from_json(std::string_view(reinterpret_cast<const char*>(data), size));
#elif SPLATCAST_FUZZ_TARGET == 6
  // The envelope path every WebSocket message takes: size cap, parse, checks, hub dispatch
  // (join, frames, leave, ping), with a listener in the room; and the token parser.
  static std::unique_ptr<srv::AvatarStore> store = srv::AvatarStore::from_models({});
  static srv::InProcessBus bus;
  static srv::Metrics metrics;
  static srv::Hub hub(*store, bus, metrics, srv::HubLimits{});
  static const bool quiet = [] {
    srv::route_protobuf_logs_to_debug();
    spdlog::set_level(spdlog::level::off);
    return true;
  }();
  (void)quiet;
  static std::shared_ptr<srv::LocalConnection> listener = [] {
    auto c = std::make_shared<srv::LocalConnection>("fuzz", "listener", std::nullopt, hub.limits(), metrics);
    hub.on_open(c);
    splatcast::proto::ClientMessage join;
    join.mutable_join()->set_room("demo");
    hub.on_message(c, join, 0);
    return c;
  }();
  auto c = std::make_shared<srv::LocalConnection>("fuzz", "fuzz", std::nullopt, hub.limits(), metrics);
  hub.on_open(c);
  // The input as one message, then as a sequence of length-prefixed messages.
  hub.on_bytes(c, bytes);
  size_t at = 0;
  while (at < size) {
    const size_t n = std::min<size_t>(data[at], size - at - 1);
    hub.on_bytes(c, bytes.subspan(at + 1, n));
    at += 1 + n;
  }
  hub.on_close(c, "fuzz");
  (void)srv::verify_token(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz-secret-0123456789", 1'800'000'000);
#elif SPLATCAST_FUZZ_TARGET == 7
  // capture.json: cameras, frames, held-out lists (no files are read).
  splatcast::train::CaptureLimits limits;
  limits.max_frames = 4096;
  auto capture = splatcast::train::parse_capture_json(std::string_view(reinterpret_cast<const char*>(data), size), "/nonexistent", limits);
  if (capture) {
    (void)capture->training_cameras();
    (void)capture->held_out_frame_list();
  }
#else
#error "set SPLATCAST_FUZZ_TARGET"
#endif
  return 0;
}
