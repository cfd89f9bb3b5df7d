// The fan-out yardstick: nats-server delivering the same frame bytes to the same number of
// subscribers on the same schedule as splatcast-loadtest's broadcast workload, through cnats.
//
// One publisher connection publishes an encoded PoseFrame (the bytes a Splatcast viewer gets,
// capture time from the schedule) at --rate to one subject; N subscriber connections — one TCP
// connection each, as N viewers would have — receive it. Latency is capture time to the
// subscriber's callback on this process's clock; gaps come from the frames' sequence numbers.
// nats-server's CPU and RSS are read from /proc (--server-pid), this process's CPU from rusage.
// The table's columns match splatcast-loadtest's, so the two rows sit side by side.
#include <nats/nats.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "splatcast/core/motion.h"
#include "splatcast/protocol/protocol.h"
#include "splatcast/cli/command.h"

using namespace splatcast;
using cli::UsageError;

namespace {

constexpr const char* kHelp = R"(bench_nats_fanout — nats-server fanning out Splatcast frames, the yardstick.

usage: bench_nats_fanout --nats nats://127.0.0.1:4222 [flags]

  --subscribers LIST   subscriber connections; a list runs one phase each (default 100)
  --rate HZ            frames per second (default 60)
  --duration SECS      measured seconds per phase (default 10)
  --warmup SECS        unmeasured seconds first (default 2)
  --server-pid PID     nats-server's pid, for its CPU and memory (optional)
  --delivery-threads N cnats delivery threads shared by the subscribers (default 1)
  --p99-ms MS          the latency bound of the verdict line (default 50)
  --json FILE          also write the results as JSON
)";

struct Stats {
  std::mutex mu;
  std::vector<int64_t> latency_us;
  uint64_t frames = 0, gaps = 0, bytes = 0;
  bool measuring = false;
};

struct Sub {
  Stats* stats = nullptr;
  uint64_t last = 0;
  natsConnection* conn = nullptr;
  natsSubscription* sub = nullptr;
};

void on_message(natsConnection*, natsSubscription*, natsMsg* msg, void* closure) {
  auto* s = static_cast<Sub*>(closure);
  proto::PoseFrame f;
  const bool ok = f.ParseFromArray(natsMsg_GetData(msg), natsMsg_GetDataLength(msg));
  const auto bytes = static_cast<uint64_t>(natsMsg_GetDataLength(msg));
  natsMsg_Destroy(msg);
  if (!ok) return;
  const int64_t latency = protocol::unix_time_us() - f.capture_time_us();
  std::lock_guard lock(s->stats->mu);
  if (s->last != 0 && f.sequence() > s->last + 1 && s->stats->measuring) s->stats->gaps += f.sequence() - s->last - 1;
  s->last = std::max(s->last, f.sequence());
  if (!s->stats->measuring) return;
  ++s->stats->frames;
  s->stats->bytes += bytes;
  s->stats->latency_us.push_back(latency);
}

// utime + stime of a process, seconds, and its RSS in bytes; nullopt when it cannot be read.
std::optional<std::pair<double, double>> process_usage(long pid) {
  if (pid <= 0) return std::nullopt;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const size_t close = text.rfind(')');
  if (close == std::string::npos) return std::nullopt;
  std::istringstream in(text.substr(close + 2));
  std::vector<std::string> fields;
  for (std::string f; in >> f;) fields.push_back(f);
  if (fields.size() < 22) return std::nullopt;
  const double ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
  const double cpu = (std::stod(fields[11]) + std::stod(fields[12])) / ticks;  // utime, stime (fields 14, 15)
  const double rss = std::stod(fields[21]) * static_cast<double>(sysconf(_SC_PAGESIZE));  // field 24
  return std::make_pair(cpu, rss);
}

double percentile(std::vector<int64_t>& v, double p) { return cli::percentile(v, p) / 1000.0; }

}  // namespace

int run(int argc, char** argv) {
  cli::Command flags(kHelp);
  std::string url, list = "100", json_path;
  double rate = 60, duration = 10, warmup = 2, p99_bound = 50;
  long server_pid = 0;
  int delivery_threads = 1;
  flags.text("--nats", url);
  flags.text("--subscribers", list);
  flags.number("--rate", rate, 1, 1000);
  flags.number("--duration", duration, 0.5, 3600);
  flags.number("--warmup", warmup, 0, 600);
  flags.number("--server-pid", server_pid, 0, 1e9);
  flags.number("--delivery-threads", delivery_threads, 1, 64);
  flags.number("--p99-ms", p99_bound, 0.1, 1e6);
  flags.text("--json", json_path);
  if (!flags.parse(argc, argv)) return 0;
  if (url.empty()) throw UsageError{"--nats nats://host:port is required"};
  std::vector<int> phases;
  for (const auto& item : cli::split_list(list)) phases.push_back(std::stoi(item));

  cli::raise_open_file_limit();
  nats_Open(-1);
  nats_SetMessageDeliveryPoolSize(delivery_threads);
  auto motion = core::procedural_motion("walk", 4.0, 60.0);
  if (!motion) return 1;

  struct Row {
    int subscribers;
    double delivered, expected, p50, p99, p999, max, bytes, server_cores = -1, server_rss_mb = -1, kb_per_connection = -1, loadgen_cores;
    uint64_t gaps;
  };
  std::vector<Row> rows;
  for (size_t phase = 0; phase < phases.size(); ++phase) {
    const int n = phases[phase];
    const std::string subject = "splatcast.yardstick." + std::to_string(phase);
    Stats stats;
    natsOptions* opts = nullptr;
    natsOptions_Create(&opts);
    natsOptions_SetURL(opts, url.c_str());
    natsOptions_UseGlobalMessageDelivery(opts, true);
    natsOptions_SetMaxReconnect(opts, 0);
    const auto idle = process_usage(server_pid);
    std::vector<std::unique_ptr<Sub>> subs;
    for (int i = 0; i < n; ++i) {
      auto s = std::make_unique<Sub>();
      s->stats = &stats;
      if (natsConnection_Connect(&s->conn, opts) != NATS_OK) {
        std::fprintf(stderr, "bench_nats_fanout: connection %d: %s\n", i, nats_GetLastError(nullptr));
        return 1;
      }
      natsConnection_Subscribe(&s->sub, s->conn, subject.c_str(), on_message, s.get());
      natsSubscription_SetPendingLimits(s->sub, 1 << 16, 64 << 20);
      natsConnection_Flush(s->conn);
      subs.push_back(std::move(s));
    }
    const auto joined = process_usage(server_pid);
    natsConnection* pub = nullptr;
    if (natsConnection_Connect(&pub, opts) != NATS_OK) {
      std::fprintf(stderr, "bench_nats_fanout: publisher: %s\n", nats_GetLastError(nullptr));
      return 1;
    }
    // The publisher's schedule, frame k at start + k / rate with that capture time.
    std::atomic<bool> stop{false};
    std::thread publisher([&] {
      const auto start = std::chrono::steady_clock::now();
      const int64_t start_us = protocol::unix_time_us();
      for (uint64_t k = 0; !stop; ++k) {
        const double t = static_cast<double>(k) / rate;
        std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t)));
        const size_t frames = motion->frames.size();
        proto::PoseFrame f;
        protocol::encode_pose(motion->frames[static_cast<size_t>(std::fmod(t * motion->fps, static_cast<double>(frames))) % frames], f);
        f.set_stream_id(1);
        f.set_sequence(k + 1);
        f.set_capture_time_us(start_us + static_cast<int64_t>(t * 1e6));
        f.set_server_delay_us(150);  // the bytes a viewer gets carry one: same size
        const std::string bytes = f.SerializeAsString();
        natsConnection_Publish(pub, subject.c_str(), bytes.data(), static_cast<int>(bytes.size()));
      }
    });
    std::this_thread::sleep_for(std::chrono::duration<double>(warmup));
    const auto before = process_usage(server_pid);
    const double cpu_before = cli::process_cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    {
      std::lock_guard lock(stats.mu);
      stats.measuring = true;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(duration));
    const auto after = process_usage(server_pid);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double loadgen = (cli::process_cpu_seconds() - cpu_before) / seconds;
    stop = true;
    publisher.join();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    {
      std::lock_guard lock(stats.mu);
      stats.measuring = false;
    }
    for (auto& s : subs) {
      natsSubscription_Unsubscribe(s->sub);
      natsSubscription_Destroy(s->sub);
      natsConnection_Destroy(s->conn);
    }
    natsConnection_Destroy(pub);
    natsOptions_Destroy(opts);

    Row r{};
    r.subscribers = n;
    r.delivered = static_cast<double>(stats.frames) / duration;
    r.expected = rate * n;
    r.p50 = percentile(stats.latency_us, 0.5);
    r.p99 = percentile(stats.latency_us, 0.99);
    r.p999 = percentile(stats.latency_us, 0.999);
    r.max = stats.latency_us.empty() ? 0 : static_cast<double>(*std::max_element(stats.latency_us.begin(), stats.latency_us.end())) / 1000.0;
    r.bytes = stats.frames ? static_cast<double>(stats.bytes) / static_cast<double>(stats.frames) : 0;
    r.gaps = stats.gaps;
    r.loadgen_cores = loadgen;
    if (before && after) {
      r.server_cores = (after->first - before->first) / seconds;
      r.server_rss_mb = after->second / 1e6;
    }
    if (idle && joined && n > 0) r.kb_per_connection = (joined->second - idle->second) / 1024.0 / n;
    std::fprintf(stderr, "[nats] phase %zu: %d subscribers: %.0f of %.0f frames/s, p99 %.2f ms, %llu gaps\n", phase + 1, n, r.delivered,
                 r.expected, r.p99, static_cast<unsigned long long>(r.gaps));
    rows.push_back(r);
  }
  nats_Close();

  // cnats runs a reader thread per connection, so its thread count says nothing: the generator is
  // the limit when it and the server together use the whole machine.
  const double cores = static_cast<double>(std::max(1u, std::thread::hardware_concurrency()));
  auto saturated = [&](const Row& r) { return r.server_cores >= 0 && r.loadgen_cores + r.server_cores >= 0.9 * cores; };
  auto known = [](double v, const char* spec) { return v < 0 ? std::string("n/a") : fmt::format(fmt::runtime(spec), v); };
  fmt::print("\nbench_nats_fanout: nats-server, 1 publisher at {} Hz, {} s measured per phase (+{} s warm-up), cnats with {} delivery thread(s)\n\n",
             rate, duration, warmup, delivery_threads);
  fmt::print("| server | subscribers | delivered frames/s | expected | p50 ms | p99 ms | p99.9 ms | max ms | gaps | bytes/frame (payload) | server RSS MB | KB/connection | server cores | loadgen cores |\n");
  fmt::print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  int best = -1;
  nlohmann::json out = nlohmann::json::array();
  for (const auto& r : rows) {
    fmt::print("| nats-server | {} | {:.0f} | {:.0f} | {:.2f} | {:.2f} | {:.2f} | {:.2f} | {} | {:.0f} | {} | {} | {} | {:.2f}{} |\n", r.subscribers, r.delivered,
               r.expected, r.p50, r.p99, r.p999, r.max, r.gaps, r.bytes, known(r.server_rss_mb, "{:.1f}"),
               known(r.kb_per_connection, "{:.1f}"), known(r.server_cores, "{:.2f}"), r.loadgen_cores,
               saturated(r) ? " (saturated)" : "");
    if (r.p99 < p99_bound && r.gaps == 0 && r.delivered >= 0.99 * r.expected) best = std::max(best, r.subscribers);
    out.push_back({{"subscribers", r.subscribers}, {"frames_per_second", r.delivered}, {"expected", r.expected}, {"p50_ms", r.p50},
                   {"p99_ms", r.p99}, {"p999_ms", r.p999}, {"max_ms", r.max}, {"gaps", r.gaps}, {"bytes_per_frame", r.bytes},
                   {"server_cores", r.server_cores}, {"server_rss_mb", r.server_rss_mb}, {"kb_per_connection", r.kb_per_connection},
                   {"loadgen_cores", r.loadgen_cores}, {"saturated", saturated(r)}});
  }
  if (best >= 0) {
    fmt::print("\nlargest phase held (p99 < {} ms, no gaps): {} subscribers\n", p99_bound, best);
  } else {
    fmt::print("\nno phase held p99 < {} ms without gaps\n", p99_bound);
  }
  if (std::any_of(rows.begin(), rows.end(), saturated)) {
    fmt::print("\"saturated\": the load generator and nats-server together used the whole machine in that phase\n");
  }
  if (!json_path.empty()) std::ofstream(json_path) << nlohmann::json{{"phases", out}, {"largest_held", best}}.dump(2) << "\n";
  return 0;
}

int main(int argc, char** argv) { return cli::run_program("bench_nats_fanout", [&] { return run(argc, argv); }); }
