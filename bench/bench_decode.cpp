// Decode benchmark: pruned vs dense twin, one thread and all threads, against the memory floor
// (the bytes one decode must touch ÷ the memcpy bandwidth measured in this run).
#include <cstring>
#include <thread>

#include "bench_common.h"
#include "splatcast/core/decoder.h"
#include "splatcast/core/motion.h"

using namespace splatcast;
using namespace splatcast::core;

namespace {

// Bytes a decode reads (every tensor but the dropped blendshape rows, which do not exist) and writes.
double bytes_touched(const Model& m) {
  double bytes = 0;
  for (const TensorEntry& e : m.tensor_table()) bytes += static_cast<double>(e.byte_length);
  const double n = m.counts().num_gaussians;
  return bytes + n * (3 + 6 + 3 + 1) * 4.0;  // output: mean, covariance, colour, opacity (f32)
}

// memcpy bandwidth in bytes moved (read + written) per millisecond, best of several copies.
double memcpy_bytes_per_ms() {
  const size_t size = 256u << 20;
  std::vector<char> a(size, 1), b(size, 2);
  double best = 1e30;
  for (int i = 0; i < 5; ++i) {
    const double t0 = bench::now_ms();
    std::memcpy(b.data(), a.data(), size);
    best = std::min(best, bench::now_ms() - t0);
    a[static_cast<size_t>(i)] = b[static_cast<size_t>(i) + 1];
  }
  return 2.0 * static_cast<double>(size) / best;
}

struct Timing {
  double total, features, nodes, gaussians;
};

Timing time_decode(Decoder& d, const std::vector<PoseParams>& poses, int frames, GaussianCloud& out) {
  d.decode(poses[0], out);  // warm-up: first-call allocation
  std::vector<double> t, fe, no, ga;
  for (int f = 0; f < frames; ++f) {
    DecodeTimings dt;
    const double t0 = bench::now_ms();
    d.decode(poses[static_cast<size_t>(f) % poses.size()], out, &dt);
    t.push_back(bench::now_ms() - t0);
    fe.push_back(dt.features_ms), no.push_back(dt.nodes_ms), ga.push_back(dt.gaussians_ms);
  }
  return {bench::median(t), bench::median(fe), bench::median(no), bench::median(ga)};
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = bench::has_flag(argc, argv, "--quick") ? 5 : 30;
  const Model pruned = bench::load_or_build(argc, argv);
  fmt::print(stderr, "building the dense twin (every Gaussian in every kept set)...\n");
  auto dense_bytes = serialize_model(densified(to_model_data(pruned)));
  if (!dense_bytes) {
    fmt::print(stderr, "error: {}\n", dense_bytes.message());
    return 1;
  }
  const Model dense = *ModelReader::parse(*dense_bytes);
  const auto walk = procedural_motion("walk", 2.0, 30.0);
  const double bandwidth = memcpy_bytes_per_ms();
  ThreadPool& all = ThreadPool::shared();
  const unsigned threads = all.num_threads();

  struct Row {
    const char* model;
    const Model* m;
    ThreadPool* pool;
    unsigned threads;
  };
  const Row rows[] = {{"dense", &dense, nullptr, 1}, {"pruned", &pruned, nullptr, 1},
                      {"dense", &dense, &all, threads}, {"pruned", &pruned, &all, threads}};
  double dense_ms[2] = {0, 0};
  fmt::print("\nDecode, {} Gaussians, kept per attribute {} (pruned) vs {} (dense); median of {} frames of the walk\n",
             pruned.counts().num_gaussians, pruned.counts().kept_color, dense.counts().kept_color, frames);
  fmt::print("memcpy bandwidth in this run: {:.2f} GB/s (read + write)\n\n", bandwidth / 1e6);
  fmt::print("| model  | threads | ms/frame | MLPs+FK | nodes | Gaussians | MB touched | floor ms | x floor | speed-up vs dense |\n");
  fmt::print("|--------|--------:|---------:|--------:|------:|----------:|-----------:|---------:|--------:|------------------:|\n");
  GaussianCloud out;
  for (const Row& r : rows) {
    Decoder d(*r.m, r.pool);
    const Timing tm = time_decode(d, walk->frames, frames, out);
    const double ms = tm.total;
    const double touched = bytes_touched(*r.m);
    const double floor_ms = touched / bandwidth;
    const int slot = r.threads == 1 ? 0 : 1;
    if (std::string(r.model) == "dense") dense_ms[slot] = ms;
    fmt::print("| {:<6} | {:>7} | {:>8.2f} | {:>7.2f} | {:>5.2f} | {:>9.2f} | {:>10.1f} | {:>8.2f} | {:>7.2f} | {:>17} |\n", r.model,
               r.threads, ms, tm.features, tm.nodes, tm.gaussians, touched / 1e6,
               floor_ms, ms / floor_ms, std::string(r.model) == "dense" ? std::string("1.00 (baseline)") : fmt::format("{:.2f}", dense_ms[slot] / ms));
  }
  return 0;
}
