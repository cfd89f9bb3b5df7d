// splatcast-loadtest: N WebSocket (and K gRPC) subscribers and M publishers against a server, at a
// fixed send rate. Capture times come from the send schedule, not from when a send happened, so a
// stalled sender shows up as latency (no coordinated omission). Reports delivered frames/s,
// capture-to-receipt latency percentiles (one clock: publishers and subscribers share this
// process), sequence gaps, the server's drop counter, bytes per frame, and the server's RSS.
#include <spdlog/spdlog.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "splatcast/core/motion.h"
#include "splatcast/net/client.h"
#include "splatcast/protocol/pose_coding.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/cli/command.h"

using namespace splatcast;
using cli::UsageError;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {

constexpr const char* kHelp = R"(splatcast-loadtest — measure fan-out: subscribers, latency, drops, bytes.

usage: splatcast-loadtest --server ws://host:port [flags]

  --server URL[,URL…]    the server's WebSocket origin (ws://host:port), or several nodes of one
                         cluster: subscribers are spread over them round-robin, publishers join
                         the first; /metrics is read on each
  --grpc URL             grpc://host:port for --grpc-subscribers
  --workload W           broadcast (default): --publishers streams into one room of --subscribers
                         viewers; rooms: --rooms R rooms of --participants P, each publishing and
                         watching the others; mixed: rooms plus --audience-rooms rooms of one
                         publisher and --audience viewers
  --subscribers LIST     broadcast: viewers; a list (1,100,200) runs one phase each (default 100)
  --rooms LIST           rooms and mixed: small rooms per phase, a list runs one phase each
  --participants P       people per small room (default 4)
  --audience-rooms A     mixed: large rooms (default 2)   --audience V   viewers in each (default 200)
  --grpc-subscribers K   gRPC subscribers added to every phase (default 0)
  --publishers M         publishers, each its own stream (default 1)
  --rate HZ              frames per second per publisher (default 60)
  --duration SECS        measured seconds per phase (default 10)
  --warmup SECS          unmeasured seconds first (default 2)
  --room PREFIX          room name prefix; each phase gets its own room (default loadtest)
  --token TOKEN          access token for every connection (or $SPLATCAST_TOKEN)
  --p99-ms MS            the latency bound for the verdict line (default 50)
  --threads N            client I/O threads (default 1)
  --batches on|off       whether the clients accept batched writes (ServerMessage.batch; default on)
  --pose-coding C        f16 (every frame whole, the default) or delta (fixed-point key frames and
                         deltas, docs/pose-coding.md) for every viewer
  --json FILE            also write the results as JSON

Latency is capture time (the publisher's schedule) to receipt, on this process's clock. Server
cores and memory come from /metrics (process_cpu_seconds_total, the RSS the connections added);
the load generator's own CPU is printed beside them, marked "saturated" at 90% of its threads.
)";

int64_t now_us() { return protocol::unix_time_us(); }

struct PhaseStats {
  std::mutex mu;
  std::vector<int64_t> latency_us;
  uint64_t frames = 0, gaps = 0, payload_bytes = 0, wire_bytes = 0, errors = 0, closed = 0, welcomed = 0;
  uint64_t undecodable = 0;  // delta frames without their reference (never, when the server is right)
  bool measuring = false;
};

size_t ws_header_bytes(size_t payload, bool masked) {
  size_t h = payload < 126 ? 2 : (payload < 65536 ? 4 : 10);
  return masked ? h + 4 : h;
}

class WsPeer : public std::enable_shared_from_this<WsPeer> {
 public:
  WsPeer(asio::io_context& io, PhaseStats& stats) : stats_(stats), ws_(asio::make_strand(io)) {}
  virtual ~WsPeer() = default;

  void start(const tcp::resolver::results_type& endpoints, std::string host, std::string target, proto::Join join) {
    join_ = std::move(join);
    host_ = std::move(host);
    target_ = std::move(target);
    beast::get_lowest_layer(ws_).expires_after(std::chrono::seconds(30));
    beast::get_lowest_layer(ws_).async_connect(endpoints, [self = shared_from_this()](beast::error_code ec, const tcp::endpoint&) {
      if (ec) return self->fail("connect", ec);
      beast::get_lowest_layer(self->ws_).socket().set_option(tcp::no_delay(true));
      self->ws_.async_handshake(self->host_, self->target_, [self](beast::error_code ec2) {
        if (ec2) return self->fail("handshake", ec2);
        beast::get_lowest_layer(self->ws_).expires_never();
        self->ws_.binary(true);
        proto::ClientMessage m;
        *m.mutable_join() = self->join_;
        m.mutable_join()->set_accept_batches(self->batches_);
        m.mutable_join()->set_pose_coding(self->pose_coding_);
        self->send(m.SerializeAsString());
        self->read();
      });
    });
  }

  void send(std::string bytes) {
    asio::post(ws_.get_executor(), [self = shared_from_this(), b = std::move(bytes)]() mutable {
      self->writes_.push_back(std::move(b));
      if (self->writes_.size() == 1) self->write_next();
    });
  }

  void close() {
    asio::post(ws_.get_executor(), [self = shared_from_this()] {
      self->closing_ = true;
      beast::error_code ec;
      beast::get_lowest_layer(self->ws_).socket().shutdown(tcp::socket::shutdown_both, ec);
      beast::get_lowest_layer(self->ws_).socket().close(ec);
    });
  }

  bool welcomed() const { return welcomed_.load(); }
  /// Ask for batches in the join (before start()).
  void accept_batches(bool on) { batches_ = on; }
  /// The coding of the frames to receive (before start()).
  void pose_coding(proto::PoseCoding coding) { pose_coding_ = coding; }

 protected:
  virtual void on_message(const proto::ServerMessage& m, size_t payload, size_t wire) = 0;
  auto executor() { return ws_.get_executor(); }
  PhaseStats& stats_;

 private:
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, size_t n) {
      if (ec) {
        if (!self->closing_) {
          std::lock_guard lock(self->stats_.mu);
          ++self->stats_.closed;
        }
        return;
      }
      proto::ServerMessage m;
      const auto data = self->buffer_.cdata();
      if (m.ParseFromArray(data.data(), static_cast<int>(data.size()))) {
        if (m.has_batch()) {
          // Each message's share of the write: its bytes, and the envelope's per-message tag and length.
          for (const auto& inner : m.batch().messages()) self->handle(inner, inner.ByteSizeLong() + 2, 0);
        } else {
          self->handle(m, n, ws_header_bytes(n, false));
        }
      }
      self->buffer_.consume(self->buffer_.size());
      self->read();
    });
  }
  void handle(const proto::ServerMessage& m, size_t bytes, size_t framing) {
    if (m.has_welcome() && !welcomed_.exchange(true)) {
      std::lock_guard lock(stats_.mu);
      ++stats_.welcomed;
    }
    if (m.has_error()) {
      std::lock_guard lock(stats_.mu);
      ++stats_.errors;
      if (stats_.errors <= 3) spdlog::warn("server error: {}", m.error().message());
    }
    on_message(m, bytes, bytes + framing);
  }
  void write_next() {
    ws_.async_write(asio::buffer(writes_.front()), [self = shared_from_this()](beast::error_code ec, size_t) {
      self->writes_.pop_front();
      if (ec) return;
      if (!self->writes_.empty()) self->write_next();
    });
  }
  void fail(const char* what, beast::error_code ec) {
    std::lock_guard lock(stats_.mu);
    ++stats_.closed;
    if (stats_.closed <= 3) spdlog::warn("{} failed: {}", what, ec.message());
  }

  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::deque<std::string> writes_;
  proto::Join join_;
  std::string host_, target_;
  bool closing_ = false;
  bool batches_ = true;
  proto::PoseCoding pose_coding_ = proto::POSE_CODING_F16;
  std::atomic<bool> welcomed_{false};
};

// Frame bookkeeping shared by WebSocket and gRPC subscribers.
class FrameCounter {
 public:
  void count(PhaseStats& stats, const proto::PoseFrame& f, size_t payload, size_t wire) {
    int64_t capture_us = f.capture_time_us();
    if (!f.coded().empty()) {  // a delta's capture time is relative to its reference: decode
      core::PoseParams pose{};
      auto& decoder = decoders_[f.stream_id()];
      if (decoder.decode(f, pose) != protocol::PoseDecode::kDecoded) {
        std::lock_guard lock(stats.mu);
        ++stats.undecodable;
        return;
      }
      capture_us = decoder.capture_time_us();
    }
    const int64_t latency = now_us() - capture_us;
    auto& last = last_sequence_[f.stream_id()];
    std::lock_guard lock(stats.mu);
    if (last != 0 && f.sequence() > last + 1 && stats.measuring) stats.gaps += f.sequence() - last - 1;
    last = std::max(last, f.sequence());
    if (!stats.measuring) return;
    ++stats.frames;
    stats.payload_bytes += payload;
    stats.wire_bytes += wire;
    stats.latency_us.push_back(latency);
  }

 private:
  std::map<uint32_t, uint64_t> last_sequence_;
  std::map<uint32_t, protocol::PoseStreamDecoder> decoders_;
};

class Subscriber final : public WsPeer {
 public:
  using WsPeer::WsPeer;

 protected:
  void on_message(const proto::ServerMessage& m, size_t payload, size_t wire) override {
    if (m.has_frame()) counter_.count(stats_, m.frame(), payload, wire);
  }

 private:
  FrameCounter counter_;
};

class Publisher final : public WsPeer {
 public:
  Publisher(asio::io_context& io, PhaseStats& stats, const core::PoseSequence& motion, double rate, float offset)
      : WsPeer(io, stats), motion_(motion), rate_(rate), offset_(offset), timer_(executor()) {}

  // Frame k is due at start + k / rate and carries that time as its capture time.
  void begin(std::chrono::steady_clock::time_point start, int64_t start_unix_us) {
    asio::post(executor(), [self = std::static_pointer_cast<Publisher>(shared_from_this()), start, start_unix_us] {
      self->start_ = start;
      self->start_unix_us_ = start_unix_us;
      self->tick();
    });
  }
  void stop() {
    asio::post(executor(), [self = std::static_pointer_cast<Publisher>(shared_from_this())] {
      self->stopped_ = true;
      self->timer_.cancel();
    });
  }
  uint64_t sent() const { return sent_.load(); }

 protected:
  // A participant that also subscribes counts the others' frames like a viewer.
  void on_message(const proto::ServerMessage& m, size_t payload, size_t wire) override {
    if (m.has_frame()) counter_.count(stats_, m.frame(), payload, wire);
  }

 private:
  void tick() {
    if (stopped_) return;
    const double t = static_cast<double>(k_) / rate_;
    const size_t n = motion_.frames.size();
    core::PoseParams pose = motion_.frames[static_cast<size_t>(std::fmod(t * motion_.fps, static_cast<double>(n))) % n];
    pose[0] += offset_;
    proto::ClientMessage m;
    protocol::encode_pose(pose, *m.mutable_frame());
    m.mutable_frame()->set_sequence(k_ + 1);
    m.mutable_frame()->set_capture_time_us(start_unix_us_ + static_cast<int64_t>(t * 1e6));
    send(m.SerializeAsString());
    ++sent_;
    ++k_;
    timer_.expires_at(start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(static_cast<double>(k_) / rate_)));
    timer_.async_wait([self = std::static_pointer_cast<Publisher>(shared_from_this())](beast::error_code ec) {
      if (!ec) self->tick();
    });
  }

  const core::PoseSequence& motion_;
  double rate_;
  float offset_;
  asio::steady_timer timer_;
  std::chrono::steady_clock::time_point start_;
  int64_t start_unix_us_ = 0;
  uint64_t k_ = 0;
  std::atomic<uint64_t> sent_{0};
  bool stopped_ = false;
  FrameCounter counter_;
};

// One room of a phase: publish-only streams, participants that publish and watch the others,
// and viewers that only watch.
struct RoomSpec {
  std::string name;
  int publishers = 0, participants = 0, viewers = 0;
  int streams() const { return publishers + participants; }
  // (receiver, stream) pairs: what a second at one frame per stream should deliver.
  int64_t deliveries() const {
    return static_cast<int64_t>(viewers) * streams() + static_cast<int64_t>(participants) * std::max(0, streams() - 1);
  }
  int connections() const { return publishers + participants + viewers; }
};

struct PhaseSpec {
  std::string label;  // what the table's first column says of it
  std::vector<RoomSpec> rooms;
  int connections() const {
    int n = 0;
    for (const auto& r : rooms) n += r.connections();
    return n;
  }
};

struct PhaseResult {
  std::string workload, label;
  int connections = 0, viewers = 0, grpc_subscribers = 0, streams = 0;
  double rate = 0, seconds = 0;
  uint64_t expected = 0, delivered = 0, gaps = 0, errors = 0, closed = 0;
  std::optional<uint64_t> server_drops;  // unknown when /metrics could not be read
  double frames_per_second = 0, p50_ms = 0, p99_ms = 0, p999_ms = 0, max_ms = 0;
  double payload_bytes = 0, wire_bytes = 0;
  double server_rss_mb = 0;
  std::optional<double> server_cores, kb_per_connection, heap_kb_per_connection;
  double loadgen_cores = 0;
  bool loadgen_saturated = false;
  int nodes = 1;
  double bus_bytes_per_message = 0, bus_messages_in = 0;
};

// A node's /metrics, or nullopt when it cannot be read (a counter then is unknown, never 0). A
// saturated server answers it behind its load: up to 30 s.
std::optional<std::string> scrape(const net::Endpoint& e) {
  auto res = net::http_request(e.host, e.port, "GET", "/metrics", {}, std::chrono::seconds(30), 1 << 20);
  if (res && res->status == 200) return res->body;
  return std::nullopt;
}

std::optional<double> metric_value(const std::optional<std::string>& text, const std::string& name) {
  if (!text) return std::nullopt;
  return net::prometheus_value(*text, name);
}

std::string known(const std::optional<uint64_t>& v) { return v ? std::to_string(*v) : "n/a"; }

}  // namespace

int run(int argc, char** argv) {
  cli::Command flags(kHelp);
  std::string server_url, grpc_url, subscriber_list = "100", room_prefix = "loadtest", token, json_path, workload = "broadcast";
  std::string batches_flag = "on", rooms_list;
  int grpc_subscribers = 0, publishers = 1, threads = 1, participants = 4, audience_rooms = 2, audience = 200;
  double rate = 60, duration = 10, warmup = 2, p99_bound = 50;
  flags.text("--server", server_url);
  flags.text("--grpc", grpc_url);
  flags.text("--subscribers", subscriber_list);
  flags.number("--grpc-subscribers", grpc_subscribers, 0, 1000);
  flags.number("--publishers", publishers, 1, 100);
  flags.number("--rate", rate, 1, 1000);
  flags.number("--duration", duration, 0.5, 3600);
  flags.number("--warmup", warmup, 0, 600);
  flags.text("--room", room_prefix);
  flags.text("--token", token);
  flags.number("--p99-ms", p99_bound, 0.1, 1e6);
  flags.number("--threads", threads, 1, 64);
  flags.text("--json", json_path);
  flags.text("--workload", workload);
  flags.text("--batches", batches_flag);
  std::string coding_flag = "f16";
  flags.text("--pose-coding", coding_flag);
  flags.text("--rooms", rooms_list);
  flags.number("--participants", participants, 2, 1000);
  flags.number("--audience-rooms", audience_rooms, 0, 1000);
  flags.number("--audience", audience, 1, 100000);
  if (!flags.parse(argc, argv)) return 0;
  const bool args_has_rooms = flags.given("rooms");
  if (batches_flag != "on" && batches_flag != "off") throw UsageError{"--batches: on or off"};
  if (coding_flag != "f16" && coding_flag != "delta") throw UsageError{"--pose-coding: f16 or delta"};
  const proto::PoseCoding coding = coding_flag == "delta" ? proto::POSE_CODING_DELTA : proto::POSE_CODING_F16;
  const bool batches = batches_flag == "on";
  if (server_url.empty()) throw UsageError{"--server ws://host:port is required"};
  if (token.empty()) token = cli::env("SPLATCAST_TOKEN");
  std::vector<net::Endpoint> nodes;
  for (const auto& url : cli::split_list(server_url)) {
    auto e = net::parse_url(url);
    if (!e) throw UsageError{"--server: " + e.message()};
    nodes.push_back(*e);
  }
  if (nodes.empty()) throw UsageError{"--server ws://host:port is required"};
  const net::Endpoint* endpoint = &nodes.front();
  std::optional<net::Endpoint> grpc_endpoint;
  if (grpc_subscribers > 0) {
    auto g = net::parse_url(grpc_url);
    if (!g || g->scheme != "grpc") throw UsageError{"--grpc-subscribers needs --grpc grpc://host:port"};
    grpc_endpoint = *g;
  }
  auto counts = [](const std::string& flag, const std::string& list) {
    std::vector<int> out;
    for (const auto& item : cli::split_list(list)) {
      char* end = nullptr;
      const long v = std::strtol(item.c_str(), &end, 10);
      if (*end != '\0' || v < 0 || v > 100000) throw UsageError{"--" + flag + ": '" + item + "' is not a count"};
      out.push_back(static_cast<int>(v));
    }
    return out;
  };
  // The phases of the workload, each a set of rooms.
  std::vector<PhaseSpec> phases;
  if (workload == "broadcast") {
    for (int n : counts("subscribers", subscriber_list)) {
      PhaseSpec p;
      p.label = std::to_string(n);
      p.rooms.push_back(RoomSpec{fmt::format("{}-{}-{}", room_prefix, phases.size(), n), publishers, 0, n});
      phases.push_back(std::move(p));
    }
  } else if (workload == "rooms" || workload == "mixed") {
    if (!args_has_rooms) throw UsageError{"--workload " + workload + " needs --rooms LIST (rooms per phase)"};
    for (int r : counts("rooms", rooms_list)) {
      PhaseSpec p;
      p.label = fmt::format("{} x {}", r, participants);
      for (int i = 0; i < r; ++i) p.rooms.push_back(RoomSpec{fmt::format("{}-{}-r{}", room_prefix, phases.size(), i), 0, participants, 0});
      if (workload == "mixed") {
        for (int i = 0; i < audience_rooms; ++i) {
          p.rooms.push_back(RoomSpec{fmt::format("{}-{}-a{}", room_prefix, phases.size(), i), 1, 0, audience});
        }
        p.label += fmt::format(" + {} x 1 -> {}", audience_rooms, audience);
      }
      phases.push_back(std::move(p));
    }
  } else {
    throw UsageError{"--workload: broadcast, rooms or mixed"};
  }

  cli::raise_open_file_limit();

  auto avatars = net::list_avatars_http(endpoint->host, endpoint->port, token);
  if (!avatars || avatars->avatars_size() == 0) {
    spdlog::error("cannot list the server's avatars: {}", avatars ? "none hosted" : avatars.message());
    return 1;
  }
  const std::string avatar = avatars->avatars(0).content_id();
  auto motion = core::procedural_motion("walk", 4.0, 60.0);
  if (!motion) return 1;

  std::vector<PhaseResult> results;
  for (size_t phase = 0; phase < phases.size(); ++phase) {
    const PhaseSpec& spec = phases[phase];
    PhaseStats stats;
    asio::io_context io;
    auto work = asio::make_work_guard(io);
    std::vector<std::thread> pool;
    for (int i = 0; i < threads; ++i) pool.emplace_back([&] { io.run(); });
    tcp::resolver resolver(io);
    std::vector<tcp::resolver::results_type> resolved;
    std::vector<std::string> hosts;
    for (const auto& node : nodes) {
      resolved.push_back(resolver.resolve(node.host, std::to_string(node.port)));
      hosts.push_back(node.host + ":" + std::to_string(node.port));
    }
    const std::string target = token.empty() ? "/v1/session" : "/v1/session?token=" + token;
    auto wait_welcomed = [&](size_t want, double seconds) {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
      while (std::chrono::steady_clock::now() < deadline) {
        {
          std::lock_guard lock(stats.mu);
          if (stats.welcomed + stats.closed >= want) return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    };
    std::vector<std::optional<std::string>> idle;
    for (const auto& node : nodes) idle.push_back(scrape(node));

    // Publishers and participants first (spread over the nodes), so every viewer's Welcome lists
    // them; connections go in batches so the accept backlog is never what is measured.
    std::vector<std::shared_ptr<Publisher>> pubs;
    std::vector<std::shared_ptr<Subscriber>> subs;
    size_t connected = 0;
    auto node_of = [&](size_t k) { return k % nodes.size(); };
    for (const auto& room : spec.rooms) {
      for (int p = 0; p < room.streams(); ++p) {
        const bool participant = p >= room.publishers;
        auto pub = std::make_shared<Publisher>(io, stats, *motion, rate, 0.8f * static_cast<float>(p));
        pub->accept_batches(batches);
        pub->pose_coding(coding);
        proto::Join join;
        join.set_room(room.name);
        join.set_identity(fmt::format("loadtest-{}-{}", participant ? "participant" : "publisher", p));
        join.set_avatar_id(avatar);
        join.set_no_subscribe(!participant);
        // Broadcast publishers join the first node, as a studio's publisher would.
        const size_t node = participant ? node_of(connected) : 0;
        pub->start(resolved[node], hosts[node], target, join);
        pubs.push_back(pub);
        if (++connected % 100 == 0) wait_welcomed(connected, 10);
      }
    }
    wait_welcomed(connected, 30);
    for (const auto& room : spec.rooms) {
      for (int v = 0; v < room.viewers; ++v) {
        auto sub = std::make_shared<Subscriber>(io, stats);
        sub->accept_batches(batches);
        sub->pose_coding(coding);
        proto::Join join;
        join.set_room(room.name);
        join.set_identity(fmt::format("loadtest-viewer-{}", v));
        const size_t node = node_of(static_cast<size_t>(v));
        sub->start(resolved[node], hosts[node], target, join);
        subs.push_back(sub);
        if (++connected % 100 == 0) wait_welcomed(connected, 10);
      }
    }
    wait_welcomed(connected, 30);

    // gRPC subscribers (broadcast only): the blocking client, one reader thread each.
    std::atomic<bool> grpc_stop{false};
    std::vector<std::thread> grpc_threads;
    for (int g = 0; g < grpc_subscribers && !spec.rooms.empty(); ++g) {
      net::SessionOptions options;
      options.token = token;
      auto client = net::connect_grpc(grpc_endpoint->host, grpc_endpoint->port, options);
      if (!client) {
        spdlog::warn("grpc subscriber: {}", client.message());
        continue;
      }
      proto::ClientMessage m;
      m.mutable_join()->set_room(spec.rooms.front().name);
      m.mutable_join()->set_identity(fmt::format("loadtest-grpc-{}", g));
      m.mutable_join()->set_pose_coding(coding);
      (void)(*client)->send(m);
      grpc_threads.emplace_back([&stats, &grpc_stop, c = std::shared_ptr<net::SessionClient>(std::move(*client))] {
        FrameCounter counter;
        while (!grpc_stop) {
          auto msg = c->receive(std::chrono::milliseconds(100));
          if (msg && msg->has_frame()) {
            const size_t bytes = msg->ByteSizeLong();
            counter.count(stats, msg->frame(), bytes, bytes + 9);  // + gRPC (5) and HTTP/2 DATA (9) framing, roughly
          }
        }
        c->close();
      });
    }

    std::vector<std::optional<std::string>> joined;
    for (const auto& node : nodes) joined.push_back(scrape(node));
    const auto start = std::chrono::steady_clock::now() + std::chrono::milliseconds(100);
    const int64_t start_unix = now_us() + 100000;
    // Each publisher starts at its own point of the frame period, as independent senders would.
    for (size_t i = 0; i < pubs.size(); ++i) {
      const auto phase_offset = std::chrono::duration<double>((static_cast<double>(i % 97) / 97.0) / rate);
      pubs[i]->begin(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(phase_offset),
                     start_unix + static_cast<int64_t>(phase_offset.count() * 1e6));
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(warmup) + std::chrono::milliseconds(100));
    std::vector<std::optional<std::string>> before;
    for (const auto& node : nodes) before.push_back(scrape(node));
    const double cpu_before = cli::process_cpu_seconds();
    const auto measured_from = std::chrono::steady_clock::now();
    {
      std::lock_guard lock(stats.mu);
      stats.measuring = true;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(duration));
    const double loadgen_cpu = cli::process_cpu_seconds() - cpu_before;
    const double measured_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - measured_from).count();
    std::vector<std::optional<std::string>> after;
    for (const auto& node : nodes) after.push_back(scrape(node));
    for (auto& p : pubs) p->stop();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // in-flight frames still count
    {
      std::lock_guard lock(stats.mu);
      stats.measuring = false;
    }
    // Summed over the nodes of a cluster; unknown when any node's /metrics could not be read
    // (or a counter went backwards: a node restarted).
    auto delta_between = [&](const std::vector<std::optional<std::string>>& from, const std::vector<std::optional<std::string>>& to,
                             const char* name) -> std::optional<double> {
      double d = 0;
      for (size_t i = 0; i < nodes.size(); ++i) {
        const auto a = metric_value(to[i], name), b = metric_value(from[i], name);
        if (!a || !b || *a < *b) return std::nullopt;
        d += *a - *b;
      }
      return d;
    };
    auto delta = [&](const char* name) { return delta_between(before, after, name); };
    auto total = [&](const char* name) {
      double t = 0;
      for (const auto& text : after) t += metric_value(text, name).value_or(0);
      return t;
    };
    grpc_stop = true;
    for (auto& t : grpc_threads) t.join();
    for (auto& s : subs) s->close();
    for (auto& p : pubs) p->close();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    work.reset();
    io.stop();
    for (auto& t : pool) t.join();

    PhaseResult r;
    r.workload = workload;
    r.label = spec.label;
    r.connections = spec.connections();
    r.grpc_subscribers = grpc_subscribers;
    for (const auto& room : spec.rooms) r.streams += room.streams(), r.viewers += room.viewers;
    r.rate = rate;
    r.seconds = duration;
    int64_t deliveries = 0;
    for (const auto& room : spec.rooms) deliveries += room.deliveries();
    if (!spec.rooms.empty()) deliveries += static_cast<int64_t>(grpc_subscribers) * spec.rooms.front().streams();
    r.expected = static_cast<uint64_t>(std::llround(duration * rate)) * static_cast<uint64_t>(deliveries);
    r.delivered = stats.frames;
    r.gaps = stats.gaps;
    if (stats.undecodable != 0) spdlog::warn("{} delta frames arrived without their reference (a server defect)", stats.undecodable);
    r.errors = stats.errors;
    r.closed = stats.closed;
    r.frames_per_second = static_cast<double>(stats.frames) / duration;
    r.p50_ms = cli::percentile(stats.latency_us, 0.50) / 1000.0;
    r.p99_ms = cli::percentile(stats.latency_us, 0.99) / 1000.0;
    r.p999_ms = cli::percentile(stats.latency_us, 0.999) / 1000.0;
    r.max_ms = stats.latency_us.empty() ? 0 : static_cast<double>(*std::max_element(stats.latency_us.begin(), stats.latency_us.end())) / 1000.0;
    r.payload_bytes = stats.frames ? static_cast<double>(stats.payload_bytes) / static_cast<double>(stats.frames) : 0;
    r.wire_bytes = stats.frames ? static_cast<double>(stats.wire_bytes) / static_cast<double>(stats.frames) : 0;
    if (const auto drops = delta("splatcast_frames_dropped_total")) r.server_drops = static_cast<uint64_t>(*drops);
    r.server_rss_mb = total("process_resident_memory_bytes") / 1e6;
    if (const auto cpu = delta("process_cpu_seconds_total")) r.server_cores = *cpu / measured_seconds;
    // Server memory per connection: what the connections added to the idle server, at rest.
    if (const auto grown = delta_between(idle, joined, "process_resident_memory_bytes"); grown && r.connections > 0) {
      r.kb_per_connection = *grown / 1024.0 / r.connections;
    }
    // The heap the connections hold (glibc's in-use bytes): resident memory also keeps what was
    // freed after the joins (Welcome encodings, arenas grown under the connect burst).
    if (const auto grown = delta_between(idle, joined, "splatcast_heap_in_use_bytes"); grown && r.connections > 0) {
      r.heap_kb_per_connection = *grown / 1024.0 / r.connections;
    }
    r.loadgen_cores = loadgen_cpu / measured_seconds;
    // The generator is the limit when its threads are busy, or when it and the server together
    // use the whole machine (then neither figure is the server's alone).
    const double cores = static_cast<double>(std::max(1u, std::thread::hardware_concurrency()));
    r.loadgen_saturated = r.loadgen_cores >= 0.9 * threads || (r.server_cores && r.loadgen_cores + *r.server_cores >= 0.9 * cores);
    r.nodes = static_cast<int>(nodes.size());
    const double bus_frames = delta("splatcast_bus_frames_out_total").value_or(0);
    r.bus_bytes_per_message = bus_frames > 0 ? delta("splatcast_bus_frame_bytes_out_total").value_or(0) / bus_frames : 0;
    r.bus_messages_in = delta("splatcast_bus_frames_in_total").value_or(0);
    spdlog::info("phase {} ({} {}): {:.0f} of {:.0f} frames/s delivered, p99 {:.2f} ms, {} gaps, {} server drops", phase + 1, workload,
                 spec.label, r.frames_per_second, static_cast<double>(r.expected) / duration, r.p99_ms, r.gaps, known(r.server_drops));
    results.push_back(r);
  }

  auto opt = [](const std::optional<double>& v, const char* format_spec) {
    return v ? fmt::format(fmt::runtime(format_spec), *v) : std::string("n/a");
  };
  fmt::print("\nsplatcast-loadtest: workload {}, {} Hz per stream, {} s measured per phase (+{} s warm-up), {} client thread(s), batches {}\n\n",
             workload, rate, duration, warmup, threads, batches_flag);
  fmt::print("| nodes | {} | connections | streams | delivered frames/s | expected | p50 ms | p99 ms | p99.9 ms | max ms | gaps | server drops | closed | bytes/frame (payload / wire) | server RSS MB | KB/connection (heap / RSS) | server cores | loadgen cores | bus bytes/frame | bus frames in |\n",
             workload == "broadcast" ? "subscribers" : "rooms x participants");
  fmt::print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  std::string best;
  int best_connections = -1;
  bool saturated = false;
  for (const auto& r : results) {
    fmt::print("| {} | {}{} | {} | {} | {:.0f} | {:.0f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {} | {} | {} | {:.0f} / {:.0f} | {:.1f} | {} | {} | {:.2f}{} | {:.0f} | {:.0f} |\n",
               r.nodes, r.label, r.grpc_subscribers ? fmt::format(" + {} gRPC", r.grpc_subscribers) : "", r.connections, r.streams,
               r.frames_per_second, static_cast<double>(r.expected) / r.seconds, r.p50_ms, r.p99_ms, r.p999_ms, r.max_ms, r.gaps,
               known(r.server_drops), r.closed, r.payload_bytes, r.wire_bytes, r.server_rss_mb, fmt::format("{} / {}", opt(r.heap_kb_per_connection, "{:.1f}"), opt(r.kb_per_connection, "{:.1f}")),
               opt(r.server_cores, "{:.2f}"), r.loadgen_cores, r.loadgen_saturated ? " (saturated)" : "", r.bus_bytes_per_message,
               r.bus_messages_in);
    saturated = saturated || r.loadgen_saturated;
    const bool held = r.p99_ms < p99_bound && r.gaps == 0 && r.server_drops == 0u && r.closed == 0 && r.delivered >= r.expected * 99 / 100;
    if (held && r.connections > best_connections) {
      best_connections = r.connections;
      best = r.label;
    }
  }
  if (best_connections >= 0) {
    fmt::print("\nlargest phase held (p99 < {} ms, no gaps, no drops, no disconnects): {} ({} connections)\n", p99_bound, best,
               best_connections);
  } else {
    fmt::print("\nno phase held p99 < {} ms without drops\n", p99_bound);
  }
  if (saturated) {
    fmt::print("\"saturated\": the load generator's threads were busy, or it and the server used the whole machine — that phase\n"
               "measures this machine, not the server alone\n");
  }
  if (!json_path.empty()) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& r : results) {
      auto optional_json = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
      out.push_back({{"workload", r.workload}, {"phase", r.label}, {"connections", r.connections}, {"subscribers", r.viewers},
                     {"grpc_subscribers", r.grpc_subscribers}, {"streams", r.streams},
                     {"rate_hz", r.rate}, {"seconds", r.seconds}, {"expected_frames", r.expected},
                     {"delivered_frames", r.delivered}, {"frames_per_second", r.frames_per_second}, {"p50_ms", r.p50_ms},
                     {"p99_ms", r.p99_ms}, {"p999_ms", r.p999_ms}, {"max_ms", r.max_ms}, {"gaps", r.gaps},
                     {"server_drops", r.server_drops ? nlohmann::json(*r.server_drops) : nlohmann::json()},
                     {"closed", r.closed}, {"errors", r.errors},
                     {"payload_bytes_per_frame", r.payload_bytes}, {"wire_bytes_per_frame", r.wire_bytes},
                     {"server_rss_mb", r.server_rss_mb}, {"kb_per_connection", optional_json(r.kb_per_connection)},
                     {"heap_kb_per_connection", optional_json(r.heap_kb_per_connection)},
                     {"server_cores", optional_json(r.server_cores)}, {"loadgen_cores", r.loadgen_cores},
                     {"loadgen_saturated", r.loadgen_saturated}, {"nodes", r.nodes},
                     {"bus_payload_bytes_per_frame", r.bus_bytes_per_message}, {"bus_frames_in", r.bus_messages_in}});
    }
    std::ofstream(json_path) << nlohmann::json{{"workload", workload}, {"phases", out}, {"largest_held", best},
                                               {"largest_held_connections", best_connections}}.dump(2) << "\n";
  }
  return 0;
}

int main(int argc, char** argv) {
  spdlog::set_pattern("[%H:%M:%S.%e] %v");
  return cli::run_program("splatcast-loadtest", [&] { return run(argc, argv); });
}
