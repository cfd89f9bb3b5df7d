// splatcast-publish: streams a pose source into a room at a fixed rate, looping — a mocap pusher.
// Exit codes: 0 done, 1 refused or connection lost, 2 bad usage.
#include <spdlog/spdlog.h>

#include <csignal>
#include <filesystem>
#include <sstream>
#include <thread>

#include "splatcast/core/motion.h"
#include "splatcast/core/pose_track.h"
#include "splatcast/net/client.h"
#include "splatcast/server/protocol.h"
#include "splatcast/tools/args.h"

namespace fs = std::filesystem;
using namespace splatcast;
using tools::Args;
using tools::UsageError;

namespace {

constexpr const char* kHelp = R"(splatcast-publish — stream a pose source into a Splatcast room.

usage: splatcast-publish --server URL --room ROOM [--source FILE | --motion NAME] [flags]

  --server URL[,URL…] ws://host:port (WebSocket session) or grpc://host:port (the Publish RPC);
                      over WebSocket, several nodes of one deployment are tried in turn and a
                      lost connection moves to the next with backoff
  --room ROOM         the room to join
  --source FILE       a pose source: .bvh (retargeted), AMASS .npz or .spt pose track
  --motion NAME       a procedural motion instead: walk, wave, squat, idle (default walk)
  --avatar ID         content id of the avatar to publish with (default: the server's first)
  --rate HZ           frames per second sent (default 60); the source is resampled in time
  --duration SECS     stop after this long (default 0: until interrupted)
  --once              play the source once instead of looping
  --offset X,Z        move the root by this much on the floor (two publishers side by side)
  --token TOKEN       access token (or $SPLATCAST_TOKEN); none for an open local server
  --identity NAME     who this is (open servers only; tokens carry the identity)
  --grpc-session      over grpc://, use the bidirectional Session stream instead of Publish

Each frame carries its capture time (the schedule's time on this machine's clock), so a viewer's
capture-to-receipt latency includes any delay of this sender.
)";

std::atomic<bool> g_stop{false};

}  // namespace

int run(int argc, char** argv) {
  Args args(argc, argv, 1, {"once", "grpc-session"});
  if (args.help) {
    fmt::print("{}", kHelp);
    return 0;
  }
  const std::string server = args.str("server");
  const std::string room = args.str("room");
  const std::string source = args.str("source");
  const std::string motion_name = args.str("motion", "walk");
  std::string avatar = args.str("avatar");
  const double rate = args.num("rate", 60, 0.1, 1000);
  const double duration = args.num("duration", 0, 0, 1e7);
  const bool once = args.flag("once");
  const auto offset = args.nums("offset", 2, {0, 0});
  std::string token = args.str("token");
  const std::string identity = args.str("identity", "publisher");
  const bool grpc_session = args.flag("grpc-session");
  args.finish();
  if (server.empty() || room.empty()) throw UsageError{"--server and --room are required"};
  if (token.empty()) token = tools::env("SPLATCAST_TOKEN");
  const std::vector<std::string> servers = tools::split_list(server);
  auto endpoint = net::parse_url(servers.empty() ? server : servers.front());
  if (!endpoint) throw UsageError{"--server: " + endpoint.message()};
  if (servers.size() > 1 && endpoint->scheme == "grpc" && !grpc_session) {
    throw UsageError{"--server: several nodes need WebSocket (or --grpc-session)"};
  }

  std::vector<std::string> warnings;
  auto motion = source.empty() ? core::procedural_motion(motion_name, 4.0, 60.0) : core::read_pose_source(source, &warnings);
  for (const auto& w : warnings) spdlog::warn("{}", w);
  if (!motion) {
    spdlog::error("{}", motion.message());
    return 1;
  }
  spdlog::info("source: {} ({} frames at {} fps)", motion->source, motion->frames.size(), motion->fps);

  if (avatar.empty()) {
    if (endpoint->scheme == "grpc") {
      auto list = net::list_avatars_grpc(endpoint->host, endpoint->port, token);
      if (!list) {
        spdlog::error("{}", list.message());
        return 1;
      }
      if (list->avatars_size() > 0) avatar = list->avatars(0).content_id();
    } else {
      auto list = net::list_avatars_http(endpoint->host, endpoint->port, token);
      if (!list) {
        spdlog::error("{}", list.message());
        return 1;
      }
      if (list->avatars_size() > 0) avatar = list->avatars(0).content_id();
    }
    if (avatar.empty()) {
      spdlog::error("the server hosts no avatars");
      return 1;
    }
  }

  proto::Join join;
  join.set_room(room);
  join.set_identity(identity);
  join.set_avatar_id(avatar);
  join.set_no_subscribe(true);

  std::unique_ptr<net::SessionClient> session;
  std::unique_ptr<net::GrpcPublisher> publisher;
  if (endpoint->scheme == "grpc" && !grpc_session) {
    auto p = net::GrpcPublisher::open(endpoint->host, endpoint->port, token, join);
    if (!p) {
      spdlog::error("{}", p.message());
      return 1;
    }
    publisher = std::move(*p);
  }
  net::SessionOptions options;
  options.token = token;
  size_t server_index = 0;
  // Connects (again) and joins; the error says why the join failed.
  auto connect = [&]() -> core::Status {
    auto s = net::connect_with_backoff(servers, options, server_index,
                                       std::chrono::steady_clock::now() + std::chrono::seconds(30));
    if (!s) return s.error();
    session = std::move(*s);
    proto::ClientMessage m;
    *m.mutable_join() = join;
    if (auto st = session->send(m); !st) return st;
    for (;;) {
      auto reply = session->receive(std::chrono::seconds(10));
      if (!reply) return core::make_error("no welcome from the server: {}", session->closed() ? session->close_reason() : "timed out");
      if (reply->has_error()) return core::make_error("join refused: {}", reply->error().message());
      if (reply->has_welcome()) return core::ok_status();
    }
  };
  if (!publisher) {
    if (auto st = connect(); !st) {
      spdlog::error("{}", st.message());
      return 1;
    }
  }
  spdlog::info("publishing into room '{}' at {} Hz as avatar {}", room, rate, avatar.substr(0, 12));

  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  const auto period = std::chrono::duration<double>(1.0 / rate);
  const auto start = std::chrono::steady_clock::now();
  const int64_t start_us = server::unix_time_us();
  const double source_seconds = static_cast<double>(motion->frames.size()) / motion->fps;
  uint64_t sent = 0, errors = 0;
  auto last_log = start;
  for (uint64_t k = 0; !g_stop; ++k) {
    const double t = static_cast<double>(k) / rate;
    if (duration > 0 && t >= duration) break;
    if (once && t >= source_seconds) break;
    const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(period * static_cast<double>(k));
    std::this_thread::sleep_until(due);
    const size_t n = motion->frames.size();
    const auto index = static_cast<size_t>(std::fmod(t * motion->fps, static_cast<double>(n)));
    core::PoseParams pose = motion->frames[std::min(index, n - 1)];
    pose[0] += static_cast<float>(offset[0]);
    pose[2] += static_cast<float>(offset[1]);
    proto::PoseFrame frame;
    server::encode_pose(pose, frame);
    frame.set_sequence(k + 1);
    frame.set_capture_time_us(start_us + static_cast<int64_t>(t * 1e6));
    bool ok;
    if (publisher) {
      ok = publisher->write(frame);
    } else {
      proto::ClientMessage m;
      *m.mutable_frame() = frame;
      ok = static_cast<bool>(session->send(m));
      while (auto reply = session->receive(std::chrono::milliseconds(0))) {
        if (reply->has_error()) {
          ++errors;
          spdlog::warn("server: {}", reply->error().message());
        } else if (reply->has_disconnect()) {
          spdlog::warn("disconnected: {}", reply->disconnect().message());  // the connection closes next
        }
      }
    }
    if (!ok || (session && session->closed())) {
      if (publisher) {
        spdlog::error("the server ended the stream after {} frames", sent);
        break;
      }
      spdlog::warn("connection to {} lost after {} frames: {}", servers[server_index], sent, session->close_reason());
      server_index = (server_index + 1) % servers.size();
      if (auto st = connect(); !st) {
        spdlog::error("{}", st.message());
        return 1;
      }
      spdlog::info("publishing again through {}", servers[server_index]);
      continue;
    }
    ++sent;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_log > std::chrono::seconds(5)) {
      last_log = now;
      spdlog::info("{} frames sent ({:.1f} s), {} refused", sent, t, errors);
    }
  }
  if (publisher) {
    auto summary = publisher->finish();
    if (!summary) {
      spdlog::error("{}", summary.message());
      return 1;
    }
    spdlog::info("done: {} frames accepted, {} rejected{}", summary->frames_accepted(), summary->frames_rejected(),
                 summary->last_error().empty() ? "" : " (last error: " + summary->last_error() + ")");
    return summary->frames_rejected() == 0 ? 0 : 1;
  }
  session->close();
  spdlog::info("done: {} frames sent, {} refused", sent, errors);
  return errors == 0 ? 0 : 1;
}

int main(int argc, char** argv) {
  spdlog::set_pattern("[%H:%M:%S.%e] %v");
  return tools::run_program("splatcast-publish", [&] { return run(argc, argv); });
}
