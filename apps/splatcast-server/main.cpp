// splatcast-server: hosts avatars, takes pose streams in and fans them out (DESIGN.md §7).
// HTTP + WebSocket (Boost.Beast) on one port, gRPC on another, one room hub behind both.
// Exit codes: 0 clean shutdown, 1 start failed, 2 bad usage.
#include <spdlog/spdlog.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include <unistd.h>

#include "splatcast/core/file_io.h"
#include "splatcast/core/motion.h"
#include "splatcast/core/pose_track.h"
#include "splatcast/core/text.h"
#include "splatcast/server/demo_publisher.h"
#include "splatcast/server/grpc_server.h"
#include "splatcast/server/http_server.h"
#include "splatcast/server/nats_bus.h"
#include "splatcast/cli/args.h"
#include "splatcast/cli/command.h"

namespace fs = std::filesystem;
namespace asio = boost::asio;
using namespace splatcast;
using cli::UsageError;

namespace {

constexpr const char* kHelp = R"(splatcast-server — hosts Gaussian-splat avatars and streams their poses to viewers.

usage: splatcast-server [flags]

  --avatars DIR           avatars to host: every .sca in DIR, each validated on its own (a bad file
                          is refused, logged and listed in /v1/avatars; the others are served); an
                          empty DIR gets the procedural demo avatar (default: avatars). SIGHUP
                          reloads DIR without dropping sessions.
  --strict                exit 1 when any avatar file is refused (default: only when none is valid)
  --bind ADDR             address for both ports (default 127.0.0.1)
  --http-port N           HTTP + WebSocket port; 0 picks a free one, logged (default 8080)
  --grpc-port N           gRPC port; 0 picks a free one (default 50051)
  --web-root DIR          static files at / (default: the source tree's client-web/)
  --secret-file FILE      HS256 secret for access tokens (or $SPLATCAST_TOKEN_SECRET). Without a
                          secret the server runs open, on loopback only: the local demo.
  --allow-origin LIST     WebSocket origins allowed besides same-origin ("*" for any)
  --public-metrics        with a secret: /metrics for every peer (default: loopback peers only)
  --rooms LIST            the only rooms that exist (default: any valid name, created on join)
  --nats URL[,URL...]     several nodes: share rooms over NATS (nats://host:4222); default: this
                          process alone (the in-process bus). With a NATS cluster, list this
                          node's own NATS server first and the others after it: they are tried
                          in that order, and on a lost connection the next one takes over
  --node-id NAME          this node's name on the bus (default: host name, pid and a random suffix)
  --recordings DIR        where room recordings (.scr) go (default $XDG_STATE_HOME/splatcast/recordings,
                          else ~/.local/state/splatcast/recordings); created at the first recording
  --record-rooms LIST     record these rooms from the start (more start and stop through
                          POST/DELETE /v1/rooms/<room>/recording or the Record RPC: the record grant)
  --record-fsync-ms N     how often a recording is made durable: a crash loses at most this much
                          (default 1000)
  --record-buffer-bytes N recording bytes queued before frames are dropped (default 4194304)
  --demo-room NAME        play --demo-motion with the demo avatars into room NAME, looping
  --demo-avatars LIST     which avatars (file names without .sca, comma-separated, at most 8) play
                          there, side by side 1.2 m apart (default: the first avatar by file name)
  --demo-motion LIST      walk, wave, squat or idle (default walk), or a pose file (.bvh .npz .spt),
                          for every demo avatar; AVATAR=MOTION items give one avatar its own (e.g.
                          walk,real-avatar=assets/real-avatar-motion.spt). With several demo
                          avatars each motion is turned to face the front and centred on its place.
  --demo-rate HZ          demo frames per second (default 30)
  --max-message-bytes N   largest client message (default 4096)
  --rate N                client messages per second per connection (default 240; burst 2x)
  --slow-timeout-ms N     disconnect a subscriber that has not read what it was sent for this long:
                          told by read checks (WebSocket pings; gRPC clients that answer them), a
                          write that waits, or more than --max-unread-bytes unread (default 2000)
  --max-unread-bytes N    bytes a WebSocket peer may leave sent but unread (default 65536)
  --max-room-participants N                                        (default 4096)
  --roster-watchers N     watchers (participants publishing nothing) on a room's roster per node;
                          later ones join silently: no ParticipantJoined/Left to the room and not
                          in Welcomes, so an audience costs O(N), not O(N^2) (default 32)
  --ws-send-buffer N      SO_SNDBUF of WebSocket sockets in bytes (default: the system's)
  --coalesce-ms MS        a WebSocket viewer that takes batches gets at most one write per MS
                          milliseconds: what falls due meanwhile (each stream's newest frame, and
                          control messages) goes out as one batch. Fewer sends per frame in rooms
                          where several people publish, for up to MS of latency (default 0: none;
                          at most 50)
  --fanout-window-ms MS   each I/O thread gathers the frames it is handed for MS milliseconds before
                          it writes them: a viewer in a room where several people publish gets
                          their frames in one write instead of one each — one timer per thread, not
                          per viewer; up to MS of latency for frames (control messages do not
                          wait). Default 0: none; at most 50
  --no-send-ring          write each WebSocket frame with its own sendmsg, instead of one io_uring
                          submission per I/O thread for all the frames a fan-out wakes it to write
                          (the default where the kernel allows io_uring)
  --max-idle-per-peer N   idle HTTP connections (no request yet, or between requests) one peer
                          address may hold; past it, its oldest idle one is closed (default 64;
                          0: no cap). Out of descriptors, the oldest idle connections of all
                          peers are closed first and accept() backs off (10 ms to 1 s)
  --threads N             I/O threads (default: the number of cores); each HTTP/WebSocket
                          connection stays on one of them, dealt round robin
  --port-file FILE        write {"http_port": .., "grpc_port": ..} once listening (for scripts)
  --config FILE           JSON object of these flags ({"http-port": 8080, ...}); flags win
  --log-level LEVEL       trace, debug, info, warn, error (default info)

Endpoints: GET /v1/avatars, /v1/models/<sha256>, /v1/recordings, /v1/recordings/<id>, /healthz,
/readyz, /metrics; POST and DELETE /v1/rooms/<room>/recording; WebSocket /v1/session; gRPC
splatcast.proto.Splatcast (Session, Publish, ListAvatars, Record) with health and reflection. With a secret, /v1/avatars and /v1/models need a token too. SIGTERM or SIGINT
drains: clients are told, then the server exits 0. SIGHUP reloads the avatars directory.
)";

bool is_loopback(const std::string& address) { return address == "127.0.0.1" || address == "::1" || address == "localhost"; }

// The --config file's flags, as (name, value) defaults the command line overrides.
std::vector<std::pair<std::string, std::string>> load_config(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw UsageError{"--config " + path.string() + ": cannot open"};
  const auto json = nlohmann::json::parse(in, nullptr, false);
  if (!json.is_object()) throw UsageError{"--config " + path.string() + ": not a JSON object"};
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [key, value] : json.items()) {
    if (value.is_string()) {
      out.emplace_back(key, value.get<std::string>());
    } else if (value.is_number() || value.is_boolean()) {
      out.emplace_back(key, value.dump());
    } else if (value.is_array()) {
      std::string list;
      for (const auto& v : value) list += (list.empty() ? "" : ",") + (v.is_string() ? v.get<std::string>() : v.dump());
      out.emplace_back(key, list);
    } else {
      throw UsageError{"--config: '" + key + "' must be a string, number or list"};
    }
  }
  return out;
}

// --config FILE (or --config=FILE) on the command line, before the parse that uses the file.
std::string config_path(int argc, char** argv) {
  std::string path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--config" && i + 1 < argc) path = argv[i + 1];
    if (a.rfind("--config=", 0) == 0) path = a.substr(9);
  }
  return path;
}

// The demo room's players: --demo-avatars (default the first avatar) with --demo-motion's motion
// each. Several stand side by side along x, 1.2 m apart, each motion turned to the front and
// centred on its place (place_demo_motion); one alone plays as it was recorded.
core::Result<std::vector<std::unique_ptr<server::DemoPublisher>>> start_demos(server::Hub& hub, const server::AvatarStore& store, const std::string& room,
                                                                            const std::string& avatars_flag, const std::string& motion_flag, double rate) {
  constexpr size_t kMaxDemoAvatars = 8;
  constexpr float kSpacing = 1.2f;
  const auto hosted = store.avatars();
  std::vector<server::AvatarRef> chosen;
  if (avatars_flag.empty()) {
    chosen.push_back(hosted.front());
  } else {
    for (const auto& name : cli::split_list(avatars_flag)) {
      auto it = std::find_if(hosted.begin(), hosted.end(), [&](const server::AvatarRef& a) { return a->info.name() == name; });
      if (it == hosted.end()) return core::make_error("--demo-avatars: no avatar '{}' in the avatars directory", core::printable(name));
      if (std::find(chosen.begin(), chosen.end(), *it) != chosen.end()) return core::make_error("--demo-avatars: '{}' named twice", core::printable(name));
      chosen.push_back(*it);
    }
    if (chosen.empty() || chosen.size() > kMaxDemoAvatars) return core::make_error("--demo-avatars: 1 to {} avatars (got {})", kMaxDemoAvatars, chosen.size());
  }
  std::string fallback = "walk";
  std::map<std::string, std::string> own;  // avatar name → motion
  for (const auto& item : cli::split_list(motion_flag)) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) {
      fallback = item;
      continue;
    }
    const std::string name = item.substr(0, eq);
    if (std::none_of(chosen.begin(), chosen.end(), [&](const server::AvatarRef& a) { return a->info.name() == name; })) {
      return core::make_error("--demo-motion {}: '{}' is not a demo avatar (--demo-avatars)", core::printable(item), core::printable(name));
    }
    own[name] = item.substr(eq + 1);
  }
  std::vector<std::unique_ptr<server::DemoPublisher>> demos;
  for (size_t i = 0; i < chosen.size(); ++i) {
    const std::string& name = chosen[i]->info.name();
    const std::string spec = own.count(name) ? own[name] : fallback;
    auto motion = fs::path(spec).has_extension() ? core::read_pose_source(spec) : core::procedural_motion(spec, 4.0, 30.0);
    if (!motion) return core::make_error("--demo-motion {}: {}", core::printable(spec), motion.message());
    if (motion->frames.empty()) return core::make_error("--demo-motion {}: no frames", core::printable(spec));
    core::PoseSequence placed = std::move(motion).value();
    if (chosen.size() > 1) placed = server::place_demo_motion(std::move(placed), kSpacing * (static_cast<float>(i) - 0.5f * static_cast<float>(chosen.size() - 1)));
    const std::string identity = chosen.size() > 1 ? fmt::format("demo-{}", name) : std::string("demo");
    auto demo = std::make_unique<server::DemoPublisher>(hub, room, chosen[i]->info.content_id(), std::move(placed), rate, identity);
    if (auto s = demo->start(); !s) return s.error();
    spdlog::info("demo: avatar '{}' playing '{}' in room '{}' at {} Hz", name, spec, room, rate);
    demos.push_back(std::move(demo));
  }
  return demos;
}

int run(int argc, char** argv) {
  cli::Command flags(kHelp);
  std::string config, level = "info", avatars_flag = "avatars", bind = "127.0.0.1", web_root = SPLATCAST_WEB_ROOT, secret_file;
  std::string allow_origin, rooms, demo_room, demo_motion = "walk", demo_avatars, port_file, nats_url, node_id, record_rooms_flag;
  uint16_t http_port = 8080;
  int grpc_port = 50051, send_buffer = 0;
  double coalesce_ms = 0, fanout_window_ms = 0;
  bool no_send_ring = false;
  size_t max_idle_per_peer = 64;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool strict = false, public_metrics = false;
  double demo_rate = 30, slow_timeout_ms = 2000, record_fsync_ms = 1000;
  server::HubLimits limits;  // its defaults are the flags' (4096 bytes, 240/s, 64 KiB unread, 4096, 32)
  fs::path default_recordings = "recordings";
  if (const char* state_home = std::getenv("XDG_STATE_HOME"); state_home && *state_home) {
    default_recordings = fs::path(state_home) / "splatcast" / "recordings";
  } else if (const char* home = std::getenv("HOME"); home && *home) {
    default_recordings = fs::path(home) / ".local" / "state" / "splatcast" / "recordings";
  }
  server::RecordingConfig recording;
  std::string recordings_dir = default_recordings.string();
  recording.writer.buffer_bytes = 4 << 20;
  flags.text("--config", config);
  flags.text("--log-level", level);
  flags.text("--avatars", avatars_flag);
  flags.text("--bind", bind);
  flags.number("--http-port", http_port, 0, 65535);
  flags.number("--grpc-port", grpc_port, 0, 65535);
  flags.text("--web-root", web_root);
  flags.text("--secret-file", secret_file);
  flags.text("--allow-origin", allow_origin);
  flags.text("--rooms", rooms);
  flags.number("--max-message-bytes", limits.max_message_bytes, 64, 60000);
  flags.number("--rate", limits.max_messages_per_second, 1, 1e6);
  flags.number("--slow-timeout-ms", slow_timeout_ms, 50, 600000);
  flags.number("--max-unread-bytes", limits.max_unread_bytes, 4096, 1 << 30);
  flags.toggle("--strict", strict);
  flags.toggle("--public-metrics", public_metrics);
  flags.number("--max-room-participants", limits.max_participants_per_room, 1, 1e6);
  flags.number("--roster-watchers", limits.roster_watchers, 0, 1e6);
  flags.number("--ws-send-buffer", send_buffer, 0, 64 << 20);
  flags.number("--coalesce-ms", coalesce_ms, 0, 50);
  flags.number("--fanout-window-ms", fanout_window_ms, 0, 50);
  flags.toggle("--no-send-ring", no_send_ring);
  flags.number("--max-idle-per-peer", max_idle_per_peer, 0, 1 << 20);
  flags.number("--threads", threads, 1, 256);
  flags.text("--demo-room", demo_room);
  flags.text("--demo-motion", demo_motion);
  flags.text("--demo-avatars", demo_avatars);
  flags.number("--demo-rate", demo_rate, 1, 240);
  flags.text("--port-file", port_file);
  flags.text("--nats", nats_url);
  flags.text("--node-id", node_id);
  flags.text("--recordings", recordings_dir);
  flags.text("--record-rooms", record_rooms_flag);
  flags.number("--record-fsync-ms", record_fsync_ms, 10, 600000);
  flags.number("--record-buffer-bytes", recording.writer.buffer_bytes, 64 << 10, 1 << 30);
  // The help comes before the config file is read: a missing file must not hide it.
  const bool help = std::any_of(argv + 1, argv + argc, [](const char* a) { return std::string(a) == "-h" || std::string(a) == "--help"; });
  if (const std::string path = config_path(argc, argv); !help && !path.empty()) flags.defaults(load_config(path));
  if (!flags.parse(argc, argv)) return 0;
  spdlog::set_level(spdlog::level::from_str(level));
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ %v");
  protocol::route_protobuf_logs_to_debug();

  const fs::path avatars_dir = avatars_flag;
  const bool args_web_root_given = flags.given("web-root");
  const std::string web_root_asked = web_root;
  const auto origins = cli::split_list(allow_origin);
  limits.rooms = cli::split_list(rooms);
  limits.burst_messages = 2 * limits.max_messages_per_second;
  limits.slow_timeout = std::chrono::milliseconds(static_cast<int64_t>(slow_timeout_ms));
  recording.dir = recordings_dir;
  const auto record_rooms = cli::split_list(record_rooms_flag);
  recording.writer.fsync_interval = std::chrono::milliseconds(static_cast<int64_t>(record_fsync_ms));

  auto loaded_secret = protocol::load_token_secret(secret_file);
  if (!loaded_secret) {
    spdlog::error("{}", loaded_secret.message());
    return 1;
  }
  const std::optional<std::string> secret = *loaded_secret;
  if (!secret && !is_loopback(bind)) {
    spdlog::error("--bind {}: no token secret is configured, so the server runs open and binds loopback only; "
                  "set --secret-file or $SPLATCAST_TOKEN_SECRET to serve other hosts", bind);
    return 1;
  }
  if (!web_root.empty() && !fs::is_directory(web_root)) {
    if (args_web_root_given) {
      spdlog::warn("--web-root {} is not a directory: static files will answer 404", web_root);
    } else {
      spdlog::info("no web client at {}: static files will answer 404", web_root);
    }
    web_root.clear();
  }

  // Only the counts of the first load are kept: its report's avatar references would pin them.
  size_t served = 0, refused = 0, files = 0, duplicates = 0;
  std::unique_ptr<server::AvatarStore> store;
  {
    server::AvatarReload loaded;
    auto opened = server::AvatarStore::open(avatars_dir, true, [](const std::string& line) { spdlog::info("{}", line); }, &loaded);
    if (!opened) {
      spdlog::error("{}", opened.message());
      return 1;
    }
    store = std::move(opened).value();
    served = loaded.served;
    refused = loaded.refused_total;
    files = loaded.files;
    duplicates = loaded.duplicates.size();
  }
  if (duplicates > 0) {
    spdlog::warn("{} of {} avatar files hold the same bytes as another and are served once (listed in /v1/avatars under \"duplicates\")",
                 duplicates, files);
  }
  if (refused > 0) {
    spdlog::warn("{} of {} avatar files refused (listed in /v1/avatars under \"refused\")", refused, files);
    if (strict) {
      spdlog::error("--strict: refusing to start with refused avatar files");
      return 1;
    }
    if (served == 0) {
      spdlog::error("no avatar in {} is valid", avatars_dir.string());
      return 1;
    }
  }
  if (store->avatars().empty()) spdlog::warn("no avatars: viewers can join but nobody can publish");

  server::Metrics metrics;
  metrics.avatars_served = static_cast<int64_t>(served);
  metrics.avatars_refused = static_cast<int64_t>(refused);
  std::unique_ptr<server::Bus> bus;
  if (nats_url.empty()) {
    bus = std::make_unique<server::InProcessBus>();
  } else {
    server::NatsOptions nats_options;
    nats_options.url = nats_url;
    nats_options.node_id = node_id;
    auto nats = server::NatsBus::connect(nats_options, metrics);
    if (!nats) {
      spdlog::error("{}", nats.message());
      return 1;
    }
    bus = std::move(*nats);
    // Participant ids must not collide across nodes: each node starts at a random point of a
    // 2^20 range (see docs/decisions.md).
    std::random_device rd;
    limits.first_participant_id = 1 + static_cast<uint32_t>(rd() % (1u << 20));
  }
  server::Hub hub(*store, *bus, metrics, limits);
  recording.node_id = node_id;
  if (recording.node_id.empty()) {
    char host[256] = {};
    if (gethostname(host, sizeof(host) - 1) == 0) recording.node_id = host;
  }
  hub.configure_recordings(recording);
  for (const auto& room : record_rooms) {
    if (auto r = hub.start_recording(room, "--record-rooms"); !r) {
      spdlog::error("--record-rooms {}: {}", room, r.message());
      return 1;
    }
  }
  server::ServerState state;
  // One I/O context per thread, each run by that thread alone: `io` (the main thread: the
  // acceptor, timers, signals, and its share of the connections) and threads - 1 more for
  // connections only. A connection lives on one of them, so its handlers need no strand and the
  // fan-out wakes each thread's connections at once (WakeGroup).
  asio::io_context io(1);
  std::vector<std::unique_ptr<asio::io_context>> more_contexts;
  for (int i = 1; i < threads; ++i) more_contexts.push_back(std::make_unique<asio::io_context>(1));

  server::HttpOptions http_options;
  http_options.bind = bind;
  http_options.port = http_port;
  http_options.web_root = web_root;
  http_options.secret = secret;
  http_options.allowed_origins = origins;
  http_options.ws_send_buffer_bytes = send_buffer;
  http_options.ws_coalesce = std::chrono::microseconds(std::llround(coalesce_ms * 1000));
  http_options.ws_fanout_window = std::chrono::microseconds(std::llround(fanout_window_ms * 1000));
  http_options.ws_send_ring = !no_send_ring;
  http_options.max_idle_per_peer = max_idle_per_peer;
  http_options.public_metrics = public_metrics;
  http_options.session_contexts.push_back(&io);
  for (auto& c : more_contexts) http_options.session_contexts.push_back(c.get());
  auto http = server::HttpServer::start(io, hub, state, http_options);
  if (!http) {
    spdlog::error("{}", http.message());
    return 1;
  }
  server::GrpcOptions grpc_options;
  grpc_options.address = (bind.find(':') != std::string::npos ? "[" + bind + "]" : bind) + ":" + std::to_string(grpc_port);
  grpc_options.secret = secret;
  auto grpc = server::GrpcServer::start(hub, grpc_options);
  if (!grpc) {
    spdlog::error("{}", grpc.message());
    return 1;
  }

  std::vector<std::unique_ptr<server::DemoPublisher>> demos;
  if (!demo_room.empty() && !store->avatars().empty()) {
    auto started = start_demos(hub, *store, demo_room, demo_avatars, demo_motion, demo_rate);
    if (!started) {
      spdlog::error("{}", started.message());
      return 1;
    }
    demos = std::move(started).value();
  }

  const uint16_t http_bound = (*http)->port();
  const int grpc_bound = (*grpc)->port();
  spdlog::info("http + websocket on {}:{} (web root {}), grpc on {}:{}; {} I/O threads; auth {}; bus {}", bind, http_bound,
               web_root.empty() ? "none" : web_root, bind, grpc_bound, threads,
               secret ? "HS256 tokens" : "open (loopback only)", bus->name());
  if (!port_file.empty()) {
    const std::string text = nlohmann::json{{"http_port", http_bound}, {"grpc_port", grpc_bound}}.dump() + "\n";
    if (auto s = core::write_file_atomic(port_file, std::as_bytes(std::span(text)), "port file"); !s) {
      spdlog::error("{}", s.message());
      return 1;
    }
  }
  if (!demo_room.empty()) {
    const std::string host = bind == "::1" ? "[::1]" : bind;
    if (!web_root.empty() && fs::exists(fs::path(web_root) / "index.html")) {
      fmt::print("\n  Splatcast is running. Open  http://{}:{}/?room={}  in a browser.\n\n", host, http_bound, demo_room);
    } else {
      fmt::print("\n  Splatcast is running: room '{}' at ws://{}:{}/v1/session (avatars: http://{}:{}/v1/avatars,\n"
                 "  metrics: http://{}:{}/metrics). No web client is installed in {}; watch with splatcast-client.\n\n",
                 demo_room, host, http_bound, host, http_bound, host, http_bound, web_root_asked);
    }
    std::fflush(stdout);
  }
  state.ready = true;

  // Stalled subscribers are found even when no frame arrives to find them, and read checks sent.
  asio::steady_timer sweep_timer(io);
  std::function<void()> arm_sweep = [&] {
    sweep_timer.expires_after(std::chrono::milliseconds(100));
    sweep_timer.async_wait([&](boost::system::error_code ec) {
      if (ec) return;
      hub.sweep();
      arm_sweep();
    });
  };
  arm_sweep();

  // SIGHUP: rescan the avatars directory on a thread of its own (validating a 20 MB model is not
  // work for an I/O thread); sessions go on, and every connection hears of a changed list.
  std::mutex reload_mu;
  std::thread reloader;
  asio::signal_set hangup(io, SIGHUP);
  std::function<void()> arm_hangup = [&] {
    hangup.async_wait([&](boost::system::error_code ec, int) {
      if (ec) return;
      std::lock_guard lock(reload_mu);
      if (reloader.joinable()) reloader.join();
      reloader = std::thread([&] {
        spdlog::info("SIGHUP: reloading {}", avatars_dir.string());
        auto report = store->reload();
        metrics.avatar_reloads.fetch_add(1);
        if (!report) {
          spdlog::error("reload: {}; the avatars served stay as they were", report.message());
          return;
        }
        metrics.avatars_served = static_cast<int64_t>(report->served);
        metrics.avatars_refused = static_cast<int64_t>(report->refused_total);
        spdlog::info("reload: {} avatars served, {} added, {} no longer listed, {} files refused", report->served,
                     report->added.size(), report->removed.size(), report->refused_total);
        if (report->changed()) hub.announce_avatars(store->list());
      });
      arm_hangup();
    });
  };
  arm_hangup();

  std::thread drainer;
  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](boost::system::error_code ec, int signal) {
    if (ec) return;
    spdlog::info("{}: draining ({} connections)", signal == SIGTERM ? "SIGTERM" : "SIGINT", hub.connection_count());
    state.draining = true;
    hangup.cancel();
    (*http)->stop_accepting();
    for (auto& d : demos) d->stop();
    hub.shutdown("the server is shutting down");
    drainer = std::thread([&] {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
      while (hub.connection_count() > 0 && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      (*grpc)->shutdown(std::chrono::milliseconds(1000));
      spdlog::info("drained ({} connections left); exiting", hub.connection_count());
      for (auto& c : more_contexts) c->stop();
      io.stop();
    });
  });

  std::vector<std::thread> pool;
  std::vector<asio::executor_work_guard<asio::io_context::executor_type>> keep_running;
  for (auto& c : more_contexts) {
    keep_running.push_back(asio::make_work_guard(*c));  // idle until its first connection
    pool.emplace_back([&context = *c] { context.run(); });
  }
  io.run();
  for (auto& c : more_contexts) c->stop();
  for (auto& t : pool) t.join();
  if (drainer.joinable()) drainer.join();
  {
    std::lock_guard lock(reload_mu);
    if (reloader.joinable()) reloader.join();
  }
  hub.stop_all_recordings("the server shut down");
  bus->close();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return cli::run_program("splatcast-server", [&] { return run(argc, argv); });
}
