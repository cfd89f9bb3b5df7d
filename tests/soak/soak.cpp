// splatcast-soak: mixed load on one splatcast-server for a while (60 s under ctest, 10 min in
// bench/soak.sh), with the server under ASan+UBSan: publishers on both transports, a pool of
// well-behaved viewers, joins and leaves, stalled readers, a client sending garbage, a model
// request flood and SIGHUP reloads, gRPC sessions cancelled at every stage, and bursts of idle
// connections past the server's descriptor limit (1024 here), the server's RSS sampled every
// second. It fails (exit 1) on a sanitizer report, RSS that keeps growing after warm-up, a viewer
// losing frames that latest-wins did not drop (and count), cancelled gRPC sessions left behind,
// an accept loop that spins (logs every failure), or a server that does not drain cleanly.
#include <fmt/format.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <fcntl.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <thread>

#include "splatcast/core/demo_avatar.h"
#include "splatcast/core/file_io.h"
#include "splatcast/core/model_file.h"
#include "splatcast/core/motion.h"
#include "splatcast/net/client.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/session.grpc.pb.h"
#include "server/hostile_clients.h"

namespace {

using namespace splatcast;
using namespace std::chrono_literals;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kRoom = "soak";
constexpr rlim_t kServerDescriptors = 1024;

struct Options {
  std::string server_bin;
  fs::path work;
  double seconds = 60;
  double warmup = 15;
  int viewers = 200;
  double rate = 30;
};

// ---- the server under test ---------------------------------------------------------------------

// A process's resident memory in MB (/proc/PID/statm: resident pages), NaN when unreadable.
double resident_mb(pid_t pid) {
  std::ifstream in(fmt::format("/proc/{}/statm", pid));
  uint64_t size = 0, resident = 0;
  if (!(in >> size >> resident)) return std::nan("");
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / 1e6;
}

struct Server {
  pid_t pid = -1;
  uint16_t http = 0, grpc = 0;
  fs::path log;

  bool start(const Options& o, const fs::path& avatars) {
    log = o.work / "server.log";
    const fs::path ports = o.work / "ports.json";
    fs::remove(ports);
    pid = fork();
    if (pid == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      // A descriptor limit the idle-connection bursts go past (the viewers and the rest need ~300).
      rlimit limit{};
      ::getrlimit(RLIMIT_NOFILE, &limit);
      limit.rlim_cur = std::min<rlim_t>(kServerDescriptors, limit.rlim_max);
      ::setrlimit(RLIMIT_NOFILE, &limit);
      // A small quarantine, so that ASan's own memory stops growing early in the run.
      setenv("ASAN_OPTIONS", "detect_leaks=1:quarantine_size_mb=16:malloc_context_size=8", 1);
      execl(o.server_bin.c_str(), o.server_bin.c_str(), "--avatars", avatars.c_str(), "--http-port", "0", "--grpc-port", "0",
            "--port-file", ports.c_str(), "--threads", "2", "--rate", "1000", "--web-root", o.work.c_str(), nullptr);
      _exit(127);
    }
    for (int i = 0; i < 3000; ++i) {
      std::ifstream in(ports);
      const auto json = nlohmann::json::parse(in, nullptr, false);
      if (json.is_object()) {
        http = json["http_port"].get<uint16_t>();
        grpc = json["grpc_port"].get<uint16_t>();
        return true;
      }
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }
  double metric(const std::string& name) const {
    auto res = net::http_request("127.0.0.1", http, "GET", "/metrics", {}, 10s);
    if (!res || res->status != 200) return -1;
    return net::prometheus_value(res->body, name).value_or(-1);
  }
  int stop() {
    if (pid <= 0) return -1;
    kill(pid, SIGTERM);
    for (int i = 0; i < 1000; ++i) {
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(20ms);
    }
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
    pid = -1;
    return -1;
  }
};

// ---- well-behaved viewers: many WebSocket sessions on two I/O threads ---------------------------

struct ViewerTotals {
  std::atomic<uint64_t> frames{0}, gaps{0}, welcomed{0}, lost{0};
};

class Viewer : public std::enable_shared_from_this<Viewer> {
 public:
  Viewer(asio::io_context& io, ViewerTotals& totals) : ws_(asio::make_strand(io)), totals_(totals) {}

  void start(const tcp::resolver::results_type& endpoints) {
    beast::get_lowest_layer(ws_).expires_after(30s);
    beast::get_lowest_layer(ws_).async_connect(endpoints, [self = shared_from_this()](beast::error_code ec, const tcp::endpoint&) {
      if (ec) return self->lose();
      self->ws_.async_handshake("127.0.0.1", "/v1/session", [self](beast::error_code e) {
        if (e) return self->lose();
        beast::get_lowest_layer(self->ws_).expires_never();
        self->ws_.binary(true);
        proto::ClientMessage m;
        m.mutable_join()->set_room(kRoom);
        self->join_ = m.SerializeAsString();
        self->ws_.async_write(asio::buffer(self->join_), [self](beast::error_code, size_t) { self->read(); });
      });
    });
  }
  void close() {
    asio::post(ws_.get_executor(), [self = shared_from_this()] {
      self->closing_ = true;
      beast::error_code ec;
      beast::get_lowest_layer(self->ws_).socket().close(ec);
    });
  }

 private:
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec) return self->lose();
      proto::ServerMessage m;
      if (m.ParseFromArray(self->buffer_.cdata().data(), static_cast<int>(self->buffer_.size()))) {
        if (m.has_welcome()) ++self->totals_.welcomed;
        if (m.has_frame()) {
          auto& last = self->last_[m.frame().stream_id()];
          if (last != 0 && m.frame().sequence() > last + 1) self->totals_.gaps += m.frame().sequence() - last - 1;
          last = std::max(last, m.frame().sequence());
          ++self->totals_.frames;
        }
      }
      self->buffer_.consume(self->buffer_.size());
      self->read();
    });
  }
  void lose() {
    if (!closing_) ++totals_.lost;
  }

  websocket::stream<beast::tcp_stream> ws_;
  ViewerTotals& totals_;
  beast::flat_buffer buffer_;
  std::string join_;
  std::map<uint32_t, uint64_t> last_;
  bool closing_ = false;
};

// ---- the actors --------------------------------------------------------------------------------

struct Counts {
  std::atomic<uint64_t> published{0}, churn_cycles{0}, churn_failures{0}, stalled_started{0}, garbage_sent{0},
      garbage_answered{0}, http_requests{0}, http_failures{0}, reloads{0}, publish_rpc_calls{0}, publish_rpc_mismatch{0},
      grpc_cancelled{0}, idle_bursts{0}, idle_opened{0};
};

proto::PoseFrame frame_at(const core::PoseSequence& motion, uint64_t seq, double rate) {
  const double t = static_cast<double>(seq) / rate;
  const size_t n = motion.frames.size();
  proto::PoseFrame f;
  protocol::encode_pose(motion.frames[static_cast<size_t>(t * motion.fps) % n], f);
  f.set_sequence(seq);
  f.set_capture_time_us(protocol::unix_time_us());
  return f;
}

std::unique_ptr<net::SessionClient> or_null(core::Result<std::unique_ptr<net::SessionClient>> r) {
  return r ? std::move(r).value() : nullptr;
}

bool join(net::SessionClient& c, const std::string& avatar) {
  proto::ClientMessage m;
  m.mutable_join()->set_room(kRoom);
  m.mutable_join()->set_avatar_id(avatar);
  if (!c.send(m)) return false;
  auto w = net::receive_until(c, proto::ServerMessage::kWelcome, 10s);
  return w.has_value();
}

// A session publisher (WebSocket or gRPC) at `rate` until `stop`.
void run_session_publisher(std::unique_ptr<net::SessionClient> c, const std::string& avatar, const core::PoseSequence& motion,
                           double rate, std::atomic<bool>& stop, Counts& counts) {
  if (!c || !join(*c, avatar)) {
    fmt::print(stderr, "soak: a publisher could not join\n");
    return;
  }
  const auto start = Clock::now();
  for (uint64_t seq = 1; !stop; ++seq) {
    proto::ClientMessage m;
    *m.mutable_frame() = frame_at(motion, seq, rate);
    if (!c->send(m)) break;
    ++counts.published;
    while (c->receive(0ms)) {
    }
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seq / rate)));
  }
}

}  // namespace

int main(int argc, char** argv) {
  // The idle-connection bursts need more descriptors than a shell's default 1024.
  if (rlimit limit{}; ::getrlimit(RLIMIT_NOFILE, &limit) == 0) {
    limit.rlim_cur = limit.rlim_max;
    ::setrlimit(RLIMIT_NOFILE, &limit);
  }
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--server") o.server_bin = value;
    else if (flag == "--work") o.work = value;
    else if (flag == "--seconds") o.seconds = std::stod(value);
    else if (flag == "--warmup") o.warmup = std::stod(value);
    else if (flag == "--viewers") o.viewers = std::stoi(value);
    else if (flag == "--rate") o.rate = std::stod(value);
    else {
      fmt::print(stderr, "usage: splatcast-soak --server BIN --work DIR [--seconds 60] [--warmup 15] [--viewers 200] [--rate 30]\n");
      return 2;
    }
  }
  if (o.server_bin.empty() || o.work.empty()) {
    fmt::print(stderr, "usage: splatcast-soak --server BIN --work DIR [--seconds 60] [--warmup 15] [--viewers 200] [--rate 30]\n");
    return 2;
  }
  fs::remove_all(o.work);
  const fs::path avatars = o.work / "avatars";
  fs::create_directories(avatars);
  core::DemoAvatarOptions small;
  small.num_gaussians = 3000;
  small.num_components = 16;
  small.num_nodes = 150;
  small.kept_per_attribute = 300;
  auto model = core::make_demo_avatar(small);
  auto bytes = core::serialize_model(*model);
  core::ModelData other = *model;
  other.name = "extra";
  auto extra_bytes = core::serialize_model(other);
  if (!bytes || !extra_bytes || !core::write_file_atomic(avatars / "soak.sca", *bytes, "avatar")) return 1;
  const std::string avatar = core::ModelReader::parse(*bytes)->content_id();

  Server server;
  if (!server.start(o, avatars)) {
    fmt::print(stderr, "soak: the server did not start (log {})\n", server.log.string());
    return 1;
  }
  fmt::print("soak: server pid {} on :{} / :{}, {} viewers, 3 publishers at {} Hz, {} s ({} s warm-up)\n", server.pid, server.http,
             server.grpc, o.viewers, o.rate, o.seconds, o.warmup);
  auto motion = core::procedural_motion("walk", 4.0, 30.0).value();
  std::atomic<bool> stop{false};
  Counts counts;
  std::vector<std::thread> actors;

  // Viewers first, so that they see every stream from its first frame.
  asio::io_context io;
  auto work = asio::make_work_guard(io);
  std::vector<std::thread> io_threads;
  for (int t = 0; t < 2; ++t) io_threads.emplace_back([&] { io.run(); });
  ViewerTotals viewers;
  std::vector<std::shared_ptr<Viewer>> pool;
  tcp::resolver resolver(io);
  const auto endpoints = resolver.resolve("127.0.0.1", std::to_string(server.http));
  for (int i = 0; i < o.viewers; ++i) {
    pool.push_back(std::make_shared<Viewer>(io, viewers));
    pool.back()->start(endpoints);
  }
  const auto started = Clock::now();
  auto since_start = [&] { return std::chrono::duration<double>(Clock::now() - started).count(); };
  for (int i = 0; i < 500 && viewers.welcomed < static_cast<uint64_t>(o.viewers); ++i) std::this_thread::sleep_for(20ms);
  fmt::print("soak: {} of {} viewers joined after {:.1f} s; load for {} s\n", viewers.welcomed.load(), o.viewers, since_start(), o.seconds);
  std::fflush(stdout);
  const double dropped_before = server.metric("splatcast_frames_dropped_total");

  // Publishers: a WebSocket session, a gRPC session, and the gRPC Publish call in 10 s segments.
  actors.emplace_back([&] {
    run_session_publisher(or_null(net::connect_websocket("127.0.0.1", server.http, {})), avatar, motion, o.rate, stop, counts);
  });
  actors.emplace_back([&] {
    run_session_publisher(or_null(net::connect_grpc("127.0.0.1", server.grpc, {})), avatar, motion, o.rate, stop, counts);
  });
  actors.emplace_back([&] {
    while (!stop) {
      proto::Join j;
      j.set_room(kRoom);
      j.set_avatar_id(avatar);
      auto pub = net::GrpcPublisher::open("127.0.0.1", server.grpc, "", j);
      if (!pub) continue;
      const auto start = Clock::now();
      uint64_t sent = 0;
      for (uint64_t seq = 1; !stop && Clock::now() - start < 10s; ++seq) {
        if (!(*pub)->write(frame_at(motion, seq, o.rate))) break;
        ++sent;
        ++counts.published;
        std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seq / o.rate)));
      }
      auto summary = (*pub)->finish();
      ++counts.publish_rpc_calls;
      if (!summary || summary->frames_accepted() + summary->frames_rejected() + summary->frames_rate_limited() != sent) {
        ++counts.publish_rpc_mismatch;
      }
    }
  });
  // Joins and leaves.
  actors.emplace_back([&] {
    while (!stop) {
      auto c = net::connect_websocket("127.0.0.1", server.http, {});
      if (!c || !join(**c, "")) {
        ++counts.churn_failures;
      } else {
        (void)(*c)->receive(100ms);
        proto::ClientMessage leave;
        leave.mutable_leave();
        (void)(*c)->send(leave);
        ++counts.churn_cycles;
      }
      std::this_thread::sleep_for(150ms);
    }
  });
  // Stalled readers: one at a time, each joins and stops reading until the server cuts it.
  actors.emplace_back([&] {
    while (!stop) {
      net::SessionOptions small_buffer;
      small_buffer.receive_buffer_bytes = 4096;
      auto c = net::connect_websocket("127.0.0.1", server.http, small_buffer);
      if (!c || !join(**c, "")) continue;
      ++counts.stalled_started;
      (*c)->set_reading(false);
      for (int i = 0; i < 150 && !stop; ++i) std::this_thread::sleep_for(100ms);
    }
  });
  // Garbage: random bytes, text frames, truncated messages, now and then a frame past the cap.
  actors.emplace_back([&] {
    std::mt19937 rng(42);
    std::unique_ptr<net::SessionClient> c;
    while (!stop) {
      if (!c || c->closed()) c = or_null(net::connect_websocket("127.0.0.1", server.http, {}));
      if (!c) continue;
      std::string junk(rng() % 300, '\0');
      for (char& ch : junk) ch = static_cast<char>(rng());
      const int kind = static_cast<int>(rng() % 10);
      if (kind == 0) junk.assign(70 * 1024, 'x');  // the transport cap: this connection goes
      (void)c->send_raw(junk, kind == 1);
      ++counts.garbage_sent;
      while (auto m = c->receive(0ms)) counts.garbage_answered += m->has_error() ? 1 : 0;
      std::this_thread::sleep_for(20ms);
    }
  });
  // A model request flood: whole files, ranges, HEAD, conditional, listings, hostile paths.
  actors.emplace_back([&] {
    const std::string model_path = "/v1/models/" + avatar;
    std::vector<std::tuple<std::string, std::string, std::vector<std::pair<std::string, std::string>>>> requests = {
        {"GET", model_path, {}}, {"GET", model_path, {{"Range", "bytes=100-5000"}}}, {"HEAD", model_path, {}},
        {"GET", model_path, {{"If-None-Match", "\"" + avatar + "\""}}}, {"GET", "/v1/avatars", {}},
        {"GET", "//etc/passwd", {}}, {"GET", "/%2e%2e/%2e%2e/etc/passwd", {}}, {"GET", "/avatars/", {}}};
    for (size_t i = 0; !stop; ++i) {
      const auto& [method, target, headers] = requests[i % requests.size()];
      auto r = net::http_request("127.0.0.1", server.http, method, target, headers, 10s);
      ++counts.http_requests;
      if (!r) ++counts.http_failures;
    }
  });
  // SIGHUP every 10 s, with an avatar added or taken away each time.
  actors.emplace_back([&] {
    for (int i = 0; !stop; ++i) {
      for (int k = 0; k < 100 && !stop; ++k) std::this_thread::sleep_for(100ms);
      if (stop) break;
      if (i % 2 == 0) {
        (void)core::write_file_atomic(avatars / "extra.sca", *extra_bytes, "avatar");
      } else {
        fs::remove(avatars / "extra.sca");
      }
      kill(server.pid, SIGHUP);
      ++counts.reloads;
    }
  });

  // gRPC sessions cancelled at every stage, one after the other.
  actors.emplace_back([&] {
    auto channel = grpc::CreateChannel(fmt::format("127.0.0.1:{}", server.grpc), grpc::InsecureChannelCredentials());
    auto stub = proto::Splatcast::NewStub(channel);
    for (int i = 0; !stop; ++i) {
      constexpr test::CancelAt kStages[] = {test::CancelAt::kBeforeJoin, test::CancelAt::kAfterWelcome, test::CancelAt::kMidWrite,
                                            test::CancelAt::kDeadline};
      test::cancelled_session(*stub, kRoom, kStages[i % 4]);
      ++counts.grpc_cancelled;
      std::this_thread::sleep_for(50ms);
    }
  });
  // Bursts of idle connections past the server's descriptor limit, every 6 s: held 2 s, closed.
  actors.emplace_back([&] {
    while (!stop) {
      for (int k = 0; k < 40 && !stop; ++k) std::this_thread::sleep_for(100ms);
      if (stop) break;
      std::vector<int> idle;
      for (rlim_t i = 0; i < kServerDescriptors && !stop; ++i) {
        const int fd = test::idle_connection(server.http);
        if (fd >= 0) idle.push_back(fd);
      }
      ++counts.idle_bursts;
      counts.idle_opened += idle.size();
      for (int k = 0; k < 20 && !stop; ++k) std::this_thread::sleep_for(100ms);
      for (int fd : idle) ::close(fd);
    }
  });

  // RSS every second, read from /proc (what process_resident_memory_bytes reports): a request to
  // /metrics waits its turn behind the load on a sanitizer build at -O0 — half a minute here —
  // and stretched a 60 s soak to three minutes with five samples.
  std::vector<std::pair<double, double>> rss;  // (seconds, MB)
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < std::chrono::duration<double>(o.seconds)) {
    std::this_thread::sleep_for(1s);
    rss.emplace_back(std::chrono::duration<double>(Clock::now() - t0).count(), resident_mb(server.pid));
  }
  stop = true;
  fmt::print("soak: load done at {:.1f} s; stopping the actors\n", since_start());
  std::fflush(stdout);
  for (auto& t : actors) t.join();
  fmt::print("soak: actors stopped at {:.1f} s\n", since_start());
  std::fflush(stdout);
  std::this_thread::sleep_for(500ms);  // frames in flight arrive
  const double dropped = server.metric("splatcast_frames_dropped_total") - dropped_before;
  const double slow = server.metric("splatcast_slow_disconnects_total");
  const double refused = server.metric("splatcast_messages_refused_total");
  const double reloads = server.metric("splatcast_avatar_reloads_total");
  const double accept_errors = server.metric("splatcast_accept_errors_total");
  const double idle_shed = server.metric("splatcast_idle_connections_shed_total");
  // Every cancelled gRPC session has left: the gRPC gauge counts only the session publisher
  // (its actor has ended by now, so it drains to 0 within a moment).
  double grpc_left = server.metric("splatcast_connections{transport=\"grpc\"}");
  for (int i = 0; i < 50 && grpc_left > 0; ++i) {
    std::this_thread::sleep_for(100ms);
    grpc_left = server.metric("splatcast_connections{transport=\"grpc\"}");
  }
  for (auto& v : pool) v->close();
  work.reset();
  io.stop();
  for (auto& t : io_threads) t.join();
  const int exit_status = server.stop();
  fmt::print("soak: server exited at {:.1f} s\n", since_start());

  // The verdicts.
  std::stringstream log_text;
  log_text << std::ifstream(server.log).rdbuf();
  const std::string log = log_text.str();
  const bool sanitizer = log.find("AddressSanitizer") != std::string::npos || log.find("runtime error:") != std::string::npos ||
                         log.find("LeakSanitizer") != std::string::npos;
  double warm = 0, late = 0;
  for (const auto& [t, mb] : rss) {
    if (t >= o.warmup && t < o.warmup + 5) warm = std::max(warm, mb);
    if (t >= o.seconds - 10) late = std::max(late, mb);
  }
  // Should a window have no sample (a sampling thread starved for its 5 s), the first sample after
  // warm-up, and the last one, stand for them.
  const bool no_late_sample = late == 0;
  for (const auto& [t, mb] : rss) {
    if (t < o.warmup || !std::isfinite(mb)) continue;
    if (warm == 0) warm = mb;
    if (no_late_sample) late = mb;  // ends as the last one
  }
  const bool rss_flat = warm > 0 && late <= warm * 1.10 + 8.0;
  size_t accept_reports = 0;
  for (size_t at = log.find("accept failed"); at != std::string::npos; at = log.find("accept failed", at + 1)) ++accept_reports;
  const bool frames_complete = viewers.lost == 0 && static_cast<double>(viewers.gaps.load()) <= dropped;

  fmt::print("\n| what | value |\n|---|---:|\n");
  fmt::print("| frames published | {} |\n| frames received by {} viewers | {} |\n", counts.published.load(), o.viewers,
             viewers.frames.load());
  fmt::print("| viewer sequence gaps | {} |\n| frames dropped by latest-wins (server) | {:.0f} |\n", viewers.gaps.load(), dropped);
  fmt::print("| viewers cut off | {} |\n", viewers.lost.load());
  fmt::print("| join/leave cycles (failures) | {} ({}) |\n", counts.churn_cycles.load(), counts.churn_failures.load());
  fmt::print("| stalled readers started / slow disconnects | {} / {:.0f} |\n", counts.stalled_started.load(), slow);
  fmt::print("| garbage messages sent / errors back / refused (server) | {} / {} / {:.0f} |\n", counts.garbage_sent.load(),
             counts.garbage_answered.load(), refused);
  fmt::print("| model and static requests (failed) | {} ({}) |\n", counts.http_requests.load(), counts.http_failures.load());
  fmt::print("| SIGHUP reloads sent / done | {} / {:.0f} |\n", counts.reloads.load(), reloads);
  fmt::print("| Publish calls (summary mismatches) | {} ({}) |\n", counts.publish_rpc_calls.load(), counts.publish_rpc_mismatch.load());
  fmt::print("| gRPC sessions cancelled / gRPC connections left after | {} / {:.0f} |\n", counts.grpc_cancelled.load(), grpc_left);
  fmt::print("| idle bursts (connections) / accept errors / log lines / idle shed | {} ({}) / {:.0f} / {} / {:.0f} |\n",
             counts.idle_bursts.load(), counts.idle_opened.load(), accept_errors, accept_reports, idle_shed);
  fmt::print("| server RSS after warm-up / at the end, MB ({} samples) | {:.1f} / {:.1f} |\n", rss.size(), warm, late);
  fmt::print("| server exit status after SIGTERM | {} |\n", exit_status);
  fmt::print("| sanitizer reports | {} |\n\n", sanitizer ? "YES" : "none");

  std::vector<std::string> failures;
  if (sanitizer) failures.push_back("a sanitizer report in " + server.log.string());
  if (!rss_flat) failures.push_back(fmt::format("server RSS grew after warm-up: {:.1f} MB → {:.1f} MB", warm, late));
  if (!frames_complete) {
    failures.push_back(fmt::format("viewers lost frames latest-wins did not drop: {} gaps, {:.0f} dropped, {} viewers cut off",
                                   viewers.gaps.load(), dropped, viewers.lost.load()));
  }
  if (viewers.frames == 0) failures.push_back("the viewers received nothing");
  if (exit_status != 0) failures.push_back(fmt::format("the server exited {} after SIGTERM", exit_status));
  if (counts.stalled_started > 1 && slow < 1) failures.push_back("no stalled reader was disconnected");
  if (counts.churn_failures > counts.churn_cycles / 20) failures.push_back("joins failed under load");
  if (counts.publish_rpc_mismatch > 0) failures.push_back("a Publish summary did not account for every frame");
  if (counts.reloads > 0 && reloads < 1) failures.push_back("no reload was done");
  if (grpc_left != 0) failures.push_back(fmt::format("{:.0f} cancelled gRPC sessions stayed on the server", grpc_left));
  if (static_cast<double>(accept_reports) > 2 * o.seconds + 5) {
    failures.push_back(fmt::format("the accept loop logged {} failures in {:.0f} s (it reports once a second)", accept_reports, o.seconds));
  }
  for (const auto& f : failures) fmt::print("FAIL: {}\n", f);
  if (failures.empty()) fmt::print("soak: passed\n");
  return failures.empty() ? 0 : 1;
}
