// splatcast-publish: pushes poses into a room — from a pose file or a procedural motion at a fixed
// rate, live from a VMC sender (OSC over UDP), or from a room recording with its original timing.
// Exit codes: 0 done, 1 refused or connection lost, 2 bad usage.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include "splatcast/core/motion.h"
#include "splatcast/core/pose_track.h"
#include "splatcast/core/skeleton.h"
#include "splatcast/mocap/vmc.h"
#include "splatcast/net/client.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/protocol/recording.h"
#include "splatcast/cli/command.h"

namespace fs = std::filesystem;
using namespace splatcast;
using cli::UsageError;
using SteadyClock = std::chrono::steady_clock;

namespace {

constexpr const char* kHelp = R"(splatcast-publish — push poses into a Splatcast room.

usage: splatcast-publish --server URL --room ROOM [--source SOURCE | --motion NAME] [flags]

  --server URL[,URL…] ws://host:port (WebSocket session) or grpc://host:port (the Publish RPC);
                      over WebSocket, several nodes of one deployment are tried in turn and a
                      lost connection moves to the next with backoff
  --room ROOM         the room to join
  --source SOURCE     what to publish:
                        FILE.bvh | .npz | .spt   a pose file (BVH retargeted, AMASS, pose track),
                                                 resampled to --rate, looping unless --once
                        vmc://ADDR:PORT          live mocap from a VMC sender (VSeeFace, Virtual Motion
                                                 Capture, XR Animator, Warudo...): OSC over UDP on
                                                 ADDR:PORT (default 127.0.0.1:39539; 0.0.0.0 for the network)
                        FILE.scr                 a room recording: every stream with its original
                                                 timing (one participant each), once
  --motion NAME       a procedural motion instead: walk, wave, squat, idle (default walk)
  --avatar ID         content id of the avatar to publish with (default: the server's first;
                      recordings: each stream's recorded avatar)
  --rate HZ           frames per second (default 60); for vmc:// the most sent, frames arriving
                      faster are coalesced to the newest
  --duration SECS     stop after this long (default 0: until interrupted, or a recording's end)
  --once              play a pose file once instead of looping
  --offset X,Z        move the root by this much on the floor (two publishers side by side)
  --token TOKEN       access token (or $SPLATCAST_TOKEN); none for an open local server
  --identity NAME     who this is (open servers only; tokens carry the identity)
  --grpc-session      over grpc://, use the bidirectional Session stream instead of Publish

VMC (vmc://):
  --expression-map FILE   blendshape → expression table, JSON (docs/vmc.md; default: built in)
  --print-expression-map  print the built-in table as JSON and exit
  --idle-after SECS       no frame for this long: the stream is idle, logged once (default 0.5)
  --max-datagrams N       datagrams read per second; a flood past it is dropped (default 10000)

Recordings (.scr):
  --stream ID         replay only the recorded stream ID (`splatcast recording FILE` lists them)
  --speed X           playback speed (default 1)

Each frame carries its capture time: the schedule's time on this machine's clock for files and
procedural motions, the VMC bundle's time tag where it carries an absolute one (else the time of
receipt), and for recordings the original capture time moved to now.
)";

std::atomic<bool> g_stop{false};

// Where frames go: one participant's WebSocket session (reconnecting through the nodes listed) or
// gRPC Publish call.
struct Target {
  std::vector<std::string> servers;
  net::Endpoint endpoint;
  std::string token;
  bool grpc_session = false;
};

class Outlet {
 public:
  static core::Result<std::unique_ptr<Outlet>> open(const Target& target, const proto::Join& join) {
    std::unique_ptr<Outlet> o(new Outlet(target, join));
    if (target.endpoint.scheme == "grpc" && !target.grpc_session) {
      auto p = net::GrpcPublisher::open(target.endpoint.host, target.endpoint.port, target.token, join);
      if (!p) return p.error();
      o->publisher_ = std::move(*p);
      return o;
    }
    if (auto st = o->connect(); !st) return st.error();
    return o;
  }

  /// False when the frame cannot go anywhere any more (the error is logged).
  bool send(const proto::PoseFrame& frame) {
    if (publisher_) {
      if (publisher_->write(frame)) {
        ++sent_;
        return true;
      }
      spdlog::error("the server ended the Publish call after {} frames", sent_);
      return false;
    }
    proto::ClientMessage m;
    *m.mutable_frame() = frame;
    const bool ok = static_cast<bool>(session_->send(m));
    while (auto reply = session_->receive(std::chrono::milliseconds(0))) {
      if (reply->has_error()) {
        ++refused_;
        spdlog::warn("server: {}", reply->error().message());
      } else if (reply->has_disconnect()) {
        spdlog::warn("disconnected: {}", reply->disconnect().message());  // the connection closes next
      }
    }
    if (ok && !session_->closed()) {
      ++sent_;
      return true;
    }
    spdlog::warn("connection to {} lost after {} frames: {}", target_.servers[index_], sent_, session_->close_reason());
    index_ = (index_ + 1) % target_.servers.size();
    if (auto st = connect(); !st) {
      spdlog::error("{}", st.message());
      return false;
    }
    spdlog::info("publishing again through {}", target_.servers[index_]);
    return true;  // this frame is lost; the next goes through the new connection
  }

  /// Ends the stream; 0 when every frame was taken.
  int finish() {
    if (publisher_) {
      auto summary = publisher_->finish();
      publisher_.reset();
      if (!summary) {
        spdlog::error("{}", summary.message());
        return 1;
      }
      spdlog::info("'{}': {} frames accepted, {} rejected{}", join_.identity(), summary->frames_accepted(), summary->frames_rejected(),
                   summary->last_error().empty() ? "" : " (last error: " + summary->last_error() + ")");
      return summary->frames_rejected() == 0 ? 0 : 1;
    }
    if (session_) {
      session_->close();
      session_.reset();
      spdlog::info("'{}': {} frames sent, {} refused", join_.identity(), sent_, refused_);
    }
    return refused_ == 0 ? 0 : 1;
  }

  uint64_t sent() const { return sent_; }

 private:
  Outlet(Target target, proto::Join join) : target_(std::move(target)), join_(std::move(join)) {}

  // Connects (again) and joins; the error says why the join failed.
  core::Status connect() {
    net::SessionOptions options;
    options.token = target_.token;
    options.room = join_.room();
    auto s = net::connect_with_backoff(target_.servers, options, index_, SteadyClock::now() + std::chrono::seconds(30));
    if (!s) return s.error();
    session_ = std::move(*s);
    proto::ClientMessage m;
    *m.mutable_join() = join_;
    if (auto st = session_->send(m); !st) return st;
    for (;;) {
      auto reply = session_->receive(std::chrono::seconds(10));
      if (!reply) return core::make_error("no welcome from the server: {}", session_->closed() ? session_->close_reason() : "timed out");
      if (reply->has_error()) return core::make_error("join refused: {}", reply->error().message());
      if (reply->has_welcome()) return core::ok_status();
    }
  }

  Target target_;
  proto::Join join_;
  size_t index_ = 0;
  std::unique_ptr<net::SessionClient> session_;
  std::unique_ptr<net::GrpcPublisher> publisher_;
  uint64_t sent_ = 0, refused_ = 0;
};

core::Result<std::string> first_avatar(const Target& target) {
  auto list = target.endpoint.scheme == "grpc" ? net::list_avatars_grpc(target.endpoint.host, target.endpoint.port, target.token)
                                               : net::list_avatars_http(target.endpoint.host, target.endpoint.port, target.token);
  if (!list) return list.error();
  if (list->avatars_size() == 0) return core::make_error("the server hosts no avatars");
  return list->avatars(0).content_id();
}

void apply_offset(core::PoseParams& pose, const std::vector<double>& offset) {
  pose[0] += static_cast<float>(offset[0]);
  pose[2] += static_cast<float>(offset[1]);
}

// ---- a pose file or a procedural motion, at a fixed rate --------------------------------------

int play_sequence(Outlet& out, const core::PoseSequence& motion, double rate, double duration, bool once, const std::vector<double>& offset) {
  const auto period = std::chrono::duration<double>(1.0 / rate);
  const auto start = SteadyClock::now();
  const int64_t start_us = protocol::unix_time_us();
  const double source_seconds = static_cast<double>(motion.frames.size()) / motion.fps;
  auto last_log = start;
  for (uint64_t k = 0; !g_stop; ++k) {
    const double t = static_cast<double>(k) / rate;
    if (duration > 0 && t >= duration) break;
    if (once && t >= source_seconds) break;
    std::this_thread::sleep_until(start + std::chrono::duration_cast<SteadyClock::duration>(period * static_cast<double>(k)));
    const size_t n = motion.frames.size();
    const auto index = static_cast<size_t>(std::fmod(t * motion.fps, static_cast<double>(n)));
    core::PoseParams pose = motion.frames[std::min(index, n - 1)];
    apply_offset(pose, offset);
    proto::PoseFrame frame;
    protocol::encode_pose(pose, frame);
    frame.set_sequence(k + 1);
    frame.set_capture_time_us(start_us + static_cast<int64_t>(t * 1e6));
    if (!out.send(frame)) return 1;
    const auto now = SteadyClock::now();
    if (now - last_log > std::chrono::seconds(5)) {
      last_log = now;
      spdlog::info("{} frames sent ({:.1f} s)", out.sent(), t);
    }
  }
  return out.finish();
}

// ---- live: VMC over UDP ------------------------------------------------------------------------

struct VmcSettings {
  std::string bind = "127.0.0.1";
  uint16_t port = 39539;
  double rate = 60;
  double duration = 0;
  double idle_after = 0.5;
  double max_datagrams = 10000;
  std::vector<double> offset;
  mocap::ExpressionMap expressions;
};

core::Result<std::pair<std::string, uint16_t>> parse_vmc_url(std::string_view url) {
  std::string_view rest = url.substr(6);  // after vmc://
  std::string host = "127.0.0.1";
  uint16_t port = 39539;
  const size_t colon = rest.rfind(':');
  std::string_view host_part = colon == std::string_view::npos ? rest : rest.substr(0, colon);
  if (colon != std::string_view::npos) {
    const std::string p(rest.substr(colon + 1));
    char* end = nullptr;
    const long v = std::strtol(p.c_str(), &end, 10);
    if (p.empty() || *end != '\0' || v < 0 || v > 65535) return core::make_error("vmc:// port '{}' is not 0..65535", p);
    port = static_cast<uint16_t>(v);
  }
  if (host_part.size() >= 2 && host_part.front() == '[' && host_part.back() == ']') host_part = host_part.substr(1, host_part.size() - 2);
  if (!host_part.empty()) host = std::string(host_part);
  if (host == "localhost") host = "127.0.0.1";
  return std::make_pair(host, port);
}

core::Result<int> bind_udp(const std::string& host, uint16_t port) {
  sockaddr_storage addr{};
  socklen_t length = 0;
  int family = AF_INET;
  if (auto* v4 = reinterpret_cast<sockaddr_in*>(&addr); inet_pton(AF_INET, host.c_str(), &v4->sin_addr) == 1) {
    v4->sin_family = AF_INET;
    v4->sin_port = htons(port);
    length = sizeof(sockaddr_in);
  } else if (auto* v6 = reinterpret_cast<sockaddr_in6*>(&addr); inet_pton(AF_INET6, host.c_str(), &v6->sin6_addr) == 1) {
    v6->sin6_family = AF_INET6;
    v6->sin6_port = htons(port);
    length = sizeof(sockaddr_in6);
    family = AF_INET6;
  } else {
    return core::make_error("vmc://{}: not an IP address", host);
  }
  const int fd = ::socket(family, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return core::make_error("udp socket: {}", std::strerror(errno));
  const int buffer = 1 << 20;
  (void)::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof(buffer));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), length) != 0) {
    const int e = errno;
    ::close(fd);
    return core::make_error("vmc://{}:{}: cannot bind: {}", host, port, std::strerror(e));
  }
  return fd;
}

int play_vmc(Outlet& out, const VmcSettings& s) {
  auto fd = bind_udp(s.bind, s.port);
  if (!fd) {
    spdlog::error("{}", fd.message());
    return 1;
  }
  sockaddr_storage bound{};
  socklen_t bound_length = sizeof(bound);
  uint16_t port = s.port;
  if (::getsockname(*fd, reinterpret_cast<sockaddr*>(&bound), &bound_length) == 0) {
    port = ntohs(bound.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port
                                             : reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
  }
  spdlog::info("vmc: listening for OSC on udp {}:{}{}", s.bind, port,
               s.bind == "127.0.0.1" || s.bind == "::1" ? " (this machine only; vmc://0.0.0.0:PORT for the network)" : "");
  mocap::VmcReceiver receiver(core::standard_rest_joints(), s.expressions);
  // OSC's arguments are 4-byte words: an aligned buffer lets the parser read them in place.
  alignas(8) static char buffer[65536];
  const auto period = std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(1.0 / s.rate));
  const auto idle_after = std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(s.idle_after));
  const auto start = SteadyClock::now();
  auto next_send = start;
  auto last_frame = start;
  auto last_log = start;
  auto window = start;
  uint64_t window_datagrams = 0, flood_dropped = 0, coalesced = 0, sequence = 0;
  bool idle = true, flooding = false, ever = false;
  std::optional<mocap::VmcFrame> pending;
  int code = 0;
  while (!g_stop) {
    auto now = SteadyClock::now();
    if (s.duration > 0 && now - start >= std::chrono::duration<double>(s.duration)) break;
    int timeout_ms = 5;
    if (pending && next_send > now) timeout_ms = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(next_send - now).count()) + 1;
    if (pending && next_send <= now) timeout_ms = 0;
    pollfd p{*fd, POLLIN, 0};
    (void)::poll(&p, 1, std::min(timeout_ms, 5));
    now = SteadyClock::now();
    if (now - window >= std::chrono::seconds(1)) {
      if (flooding) spdlog::warn("vmc: flood over: {} datagrams past the budget of {}/s were dropped", flood_dropped, s.max_datagrams);
      window = now;
      window_datagrams = 0;
      flooding = false;
    }
    for (;;) {
      const ssize_t n = ::recv(*fd, buffer, sizeof(buffer), MSG_TRUNC);
      if (n < 0) break;  // EAGAIN: drained
      if (static_cast<double>(++window_datagrams) > s.max_datagrams) {
        if (!flooding) spdlog::warn("vmc: more than {} datagrams this second: dropping the rest of it", s.max_datagrams);
        flooding = true;
        ++flood_dropped;
        continue;
      }
      if (n > static_cast<ssize_t>(sizeof(buffer))) {
        ++flood_dropped;
        continue;  // cut short by the buffer: not a VMC datagram
      }
      receiver.feed(std::as_bytes(std::span(buffer, static_cast<size_t>(n))), protocol::unix_time_us());
    }
    if (auto f = receiver.take_frame(protocol::unix_time_us())) {
      if (pending) ++coalesced;
      pending = *f;
      last_frame = now;
      if (idle) {
        spdlog::info(ever ? "vmc: frames again" : "vmc: first frame from the sender");
        idle = false;
        ever = true;
      }
    }
    if (pending && now >= next_send) {
      apply_offset(pending->pose, s.offset);
      proto::PoseFrame frame;
      protocol::encode_pose(pending->pose, frame);
      frame.set_sequence(++sequence);
      frame.set_capture_time_us(pending->capture_time_us);
      pending.reset();
      if (!out.send(frame)) {
        code = 1;
        break;
      }
      next_send = std::max(next_send + period, now - period);  // the cap, without bursts after a pause
    }
    if (!idle && now - last_frame > idle_after) {
      idle = true;
      spdlog::info("vmc: stream idle: no frame for {:.1f} s (viewers hold the last pose)", s.idle_after);
    }
    if (now - last_log > std::chrono::seconds(5)) {
      last_log = now;
      const auto& c = receiver.counters();
      spdlog::info("vmc: {} datagrams, {} frames, {} sent, {} coalesced; {} malformed, {} unknown addresses, {} non-finite, {} flood-dropped{}",
                   c.datagrams, c.frames, out.sent(), coalesced, c.malformed, c.unknown_addresses, c.non_finite, flood_dropped,
                   idle ? " (idle)" : "");
    }
  }
  ::close(*fd);
  const int finished = out.finish();
  return code != 0 ? code : finished;
}

// ---- a room recording --------------------------------------------------------------------------

int replay_recording(const Target& target, const std::string& room, const fs::path& path, uint32_t only_stream, const std::string& avatar_override, double speed,
                     double duration) {
  auto reader = protocol::RecordingReader::open(path);
  if (!reader) {
    spdlog::error("{}", reader.message());
    return 1;
  }
  const auto& start_record = (*reader)->start();
  spdlog::info("replaying {} (room '{}', recorded on {}) at {}x", path.string(), start_record.room(), start_record.node_id(), speed);
  const int64_t t0 = start_record.start_time_us();
  const auto start = SteadyClock::now();
  const int64_t now0_us = protocol::unix_time_us();  // recorded times → now, at --speed
  struct Replayed {
    std::unique_ptr<Outlet> outlet;
    uint64_t last_sequence = 0;
  };
  std::map<uint32_t, Replayed> streams;  // by recorded stream id
  std::set<uint32_t> skipped_streams;
  uint64_t frames = 0, orphan_frames = 0;
  int code = 0;
  auto open_stream = [&](const proto::Participant& p) {
    if (p.stream_id() == 0 || (only_stream != 0 && p.stream_id() != only_stream) || streams.count(p.stream_id())) return;
    proto::Join join;
    join.set_identity(p.identity());
    join.set_display_name(p.display_name());
    join.set_avatar_id(avatar_override.empty() ? p.avatar().content_id() : avatar_override);
    join.set_no_subscribe(true);
    join.set_room(room);
    auto outlet = Outlet::open(target, join);
    if (!outlet) {
      spdlog::error("stream {} ('{}'): {}", p.stream_id(), p.display_name(), outlet.message());
      skipped_streams.insert(p.stream_id());
      code = 1;
      return;
    }
    spdlog::info("stream {} ('{}', avatar {}) joined", p.stream_id(), p.display_name(), join.avatar_id().substr(0, 12));
    streams[p.stream_id()].outlet = std::move(*outlet);
  };
  proto::Participant participant;
  proto::ParticipantLeft left;
  proto::PoseFrame frame;
  while (!g_stop) {
    auto r = (*reader)->next();
    if (!r) break;
    const double at = static_cast<double>(r->time_us - t0) / speed * 1e-6;
    if (duration > 0 && at > duration) break;
    std::this_thread::sleep_until(start + std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(at)));
    switch (r->type) {
      case protocol::RecordType::kPresent:
      case protocol::RecordType::kJoined:
        if (participant.ParseFromString(r->payload)) open_stream(participant);
        break;
      case protocol::RecordType::kLeft:
        if (left.ParseFromString(r->payload)) {
          auto it = streams.find(left.stream_id());
          if (it != streams.end()) {
            if (it->second.outlet->finish() != 0) code = 1;
            streams.erase(it);
            spdlog::info("stream {} left ({})", left.stream_id(), left.reason());
          }
        }
        break;
      case protocol::RecordType::kFrame: {
        if (!frame.ParseFromString(r->payload)) break;
        auto it = streams.find(frame.stream_id());
        if (it == streams.end()) {
          if (!skipped_streams.count(frame.stream_id()) && (only_stream == 0 || frame.stream_id() == only_stream)) ++orphan_frames;
          break;
        }
        // The same sequence and pose bytes; the capture time mapped like the schedule (shifted to
        // now and scaled by --speed), so viewers play the replay at the speed it is sent.
        if (frame.sequence() <= it->second.last_sequence) break;  // the snapshot's frame came again
        it->second.last_sequence = frame.sequence();
        proto::PoseFrame out;
        out.set_sequence(frame.sequence());
        out.set_capture_time_us(now0_us + std::llround(static_cast<double>(frame.capture_time_us() - t0) / speed));
        out.set_pose(frame.pose());
        if (!it->second.outlet->send(out)) {
          code = 1;
          streams.erase(it);
          break;
        }
        ++frames;
        break;
      }
      case protocol::RecordType::kStart:
      case protocol::RecordType::kEnd: break;
    }
  }
  for (auto& [id, s] : streams) {
    if (s.outlet->finish() != 0) code = 1;
  }
  if (!(*reader)->stopped().empty()) spdlog::warn("{}: {} (the recording ends there)", path.string(), (*reader)->stopped());
  if (orphan_frames > 0) spdlog::warn("{} frames of streams that never joined in the recording were skipped", orphan_frames);
  spdlog::info("replay done: {} frames", frames);
  return code;
}

}  // namespace

int run(int argc, char** argv) {
  cli::Command flags(kHelp);
  std::string server, room, source, motion_name = "walk", avatar, token, identity = "publisher", expression_map;
  double rate = 60, duration = 0, idle_after = 0.5, max_datagrams = 10000, speed = 1;
  bool once = false, grpc_session = false, print_expression_map = false;
  std::vector<double> offset = {0, 0};
  uint32_t only_stream = 0;
  flags.toggle("--print-expression-map", print_expression_map);
  flags.text("--server", server);
  flags.text("--room", room);
  flags.text("--source", source);
  flags.text("--motion", motion_name);
  flags.text("--avatar", avatar);
  flags.number("--rate", rate, 0.1, 1000);
  flags.number("--duration", duration, 0, 1e7);
  flags.toggle("--once", once);
  flags.numbers("--offset", offset, 2);
  flags.text("--token", token);
  flags.text("--identity", identity);
  flags.toggle("--grpc-session", grpc_session);
  flags.text("--expression-map", expression_map);
  flags.number("--idle-after", idle_after, 0.01, 3600);
  flags.number("--max-datagrams", max_datagrams, 1, 1e7);
  flags.number("--stream", only_stream, 0, 4294967295.0);
  flags.number("--speed", speed, 0.01, 100);
  if (!flags.parse(argc, argv)) return 0;
  if (print_expression_map) {
    fmt::print("{}\n", mocap::expression_map_json(mocap::default_expression_map()));
    return 0;
  }
  if (server.empty() || room.empty()) throw UsageError{"--server and --room are required"};
  if (token.empty()) token = cli::env("SPLATCAST_TOKEN");
  Target target;
  target.servers = cli::split_list(server);
  if (target.servers.empty()) target.servers = {server};
  auto endpoint = net::parse_url(target.servers.front());
  if (!endpoint) throw UsageError{"--server: " + endpoint.message()};
  target.endpoint = *endpoint;
  target.token = token;
  target.grpc_session = grpc_session;
  if (target.servers.size() > 1 && endpoint->scheme == "grpc" && !grpc_session) {
    throw UsageError{"--server: several nodes need WebSocket (or --grpc-session)"};
  }
  const bool vmc = source.rfind("vmc://", 0) == 0;
  const bool recording = !vmc && fs::path(source).extension() == protocol::kRecordingExtension;
  if (!vmc && (!expression_map.empty() || flags.given("idle-after") || flags.given("max-datagrams"))) {
    throw UsageError{"--expression-map, --idle-after and --max-datagrams apply to --source vmc://"};
  }
  if (!recording && (only_stream != 0 || flags.given("speed"))) throw UsageError{"--stream and --speed apply to a recording (.scr)"};
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });

  if (recording) return replay_recording(target, room, source, only_stream, avatar, speed, duration);

  VmcSettings vmc_settings;
  core::PoseSequence motion;
  if (vmc) {
    auto where = parse_vmc_url(source);
    if (!where) throw UsageError{"--source: " + where.message()};
    vmc_settings.bind = where->first;
    vmc_settings.port = where->second;
    vmc_settings.rate = rate;
    vmc_settings.duration = duration;
    vmc_settings.idle_after = idle_after;
    vmc_settings.max_datagrams = max_datagrams;
    vmc_settings.offset = offset;
    if (expression_map.empty()) {
      vmc_settings.expressions = mocap::default_expression_map();
    } else {
      auto m = mocap::read_expression_map(expression_map);
      if (!m) {
        spdlog::error("--expression-map: {}", m.message());
        return 1;
      }
      vmc_settings.expressions = std::move(*m);
    }
  } else {
    std::vector<std::string> warnings;
    auto m = source.empty() ? core::procedural_motion(motion_name, 4.0, 60.0) : core::read_pose_source(source, &warnings);
    for (const auto& w : warnings) spdlog::warn("{}", w);
    if (!m) {
      spdlog::error("{}", m.message());
      return 1;
    }
    motion = std::move(*m);
    spdlog::info("source: {} ({} frames at {} fps)", motion.source, motion.frames.size(), motion.fps);
  }

  if (avatar.empty()) {
    auto first = first_avatar(target);
    if (!first) {
      spdlog::error("{}", first.message());
      return 1;
    }
    avatar = *first;
  }
  proto::Join join;
  join.set_room(room);
  join.set_identity(identity);
  join.set_avatar_id(avatar);
  join.set_no_subscribe(true);
  auto outlet = Outlet::open(target, join);
  if (!outlet) {
    spdlog::error("{}", outlet.message());
    return 1;
  }
  spdlog::info("publishing into room '{}' {} as avatar {}", room, vmc ? fmt::format("(at most {} Hz)", rate) : fmt::format("at {} Hz", rate),
               avatar.substr(0, 12));
  return vmc ? play_vmc(**outlet, vmc_settings) : play_sequence(**outlet, motion, rate, duration, once, offset);
}

int main(int argc, char** argv) {
  spdlog::set_pattern("[%H:%M:%S.%e] %v");
  return cli::run_program("splatcast-publish", [&] { return run(argc, argv); });
}
