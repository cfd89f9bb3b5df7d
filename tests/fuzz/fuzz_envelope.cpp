// libFuzzer target: the envelope path every WebSocket message takes — size cap, parse, checks,
// hub dispatch (join, frames, leave, ping) with a listener in the room that takes delta-coded
// frames — the token parser, and the viewer's side of the pose coding (PoseFrame.coded after a
// key frame, as a page or the native client decodes what a server sends).
#include <spdlog/spdlog.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "splatcast/server/hub.h"
#include "splatcast/server/local_connection.h"
#include "splatcast/protocol/pose_coding.h"
#include "splatcast/protocol/token.h"

namespace srv = splatcast::server;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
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
    join.mutable_join()->set_pose_coding(splatcast::proto::POSE_CODING_DELTA);
    hub.on_message(c, join, 0);
    return c;
  }();
  (void)listener;
  // A fresh connection per input (a fresh rate budget): the input as one message, then as a
  // sequence of length-prefixed messages.
  auto c = std::make_shared<srv::LocalConnection>("fuzz", "fuzz", std::nullopt, hub.limits(), metrics);
  hub.on_open(c);
  hub.on_bytes(c, bytes);
  size_t at = 0;
  while (at < size) {
    const size_t n = std::min<size_t>(data[at], size - at - 1);
    hub.on_bytes(c, bytes.subspan(at + 1, n));
    at += 1 + n;
  }
  hub.on_close(c, "fuzz");
  {
    namespace protocol = splatcast::protocol;
    protocol::PoseStreamDecoder decoder;
    splatcast::core::PoseParams pose{};
    splatcast::proto::PoseFrame key;
    key.set_sequence(1);
    protocol::write_key(protocol::FixedPose{}, *key.mutable_coded());
    (void)decoder.decode(key, pose);
    splatcast::proto::PoseFrame f;
    f.set_sequence(size > 0 ? data[0] : 2);
    f.set_coded(std::string(reinterpret_cast<const char*>(data), size));
    (void)decoder.decode(f, pose);
    f.set_sequence(f.sequence() + 1);
    (void)decoder.decode(f, pose);  // on top of whatever the first left
  }
  (void)srv::verify_token(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz-secret-0123456789", 1'800'000'000);
  return 0;
}
