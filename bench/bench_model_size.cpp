// Model size: the demo avatar's file, total and per tensor, against its dense twin and an f32 export
// of the same data (the baselines).
#include <map>

#include "bench_common.h"
#include "splatcast/core/model_data.h"

using namespace splatcast;
using namespace splatcast::core;

int main(int argc, char** argv) {
  const Model pruned = bench::load_or_build(argc, argv);
  auto dense_bytes = serialize_model(densified(to_model_data(pruned)));
  if (!dense_bytes) return 1;
  const Model dense = *ModelReader::parse(*dense_bytes);
  std::map<std::string, uint64_t> dense_len;
  for (const TensorEntry& e : dense.tensor_table()) dense_len[e.name] = e.byte_length;
  fmt::print("\nModel size, {} Gaussians, {} components, {} nodes, kept {}/{}/{} of {}\n\n", pruned.counts().num_gaussians,
             pruned.counts().num_components, pruned.counts().num_nodes, pruned.counts().kept_rotation,
             pruned.counts().kept_scale, pruned.counts().kept_color, pruned.counts().num_gaussians);
  fmt::print("| tensor              | dtype | pruned MB | dense MB | f32 dense MB |\n");
  fmt::print("|---------------------|-------|----------:|---------:|-------------:|\n");
  double f32_total = 0;
  for (const TensorEntry& e : pruned.tensor_table()) {
    const double f32 = static_cast<double>(dense_len[e.name]) * (e.dtype == DType::kF16 ? 2.0 : 1.0);
    f32_total += f32;
    fmt::print("| {:<19} | {:<5} | {:>9.3f} | {:>8.3f} | {:>12.3f} |\n", e.name, dtype_name(e.dtype),
               static_cast<double>(e.byte_length) / 1e6, static_cast<double>(dense_len[e.name]) / 1e6, f32 / 1e6);
  }
  const double total = static_cast<double>(pruned.file_bytes().size()) / 1e6;
  fmt::print("| **file total**      |       | {:>9.3f} | {:>8.3f} | {:>12.3f} |\n", total,
             static_cast<double>(dense.file_bytes().size()) / 1e6, f32_total / 1e6);
  fmt::print("\npruned f16 file: {:.2f} MB ({}), {:.2f}x smaller than the dense twin, {:.2f}x smaller than dense f32\n", total,
             total <= 20.0 ? "within the 20 MB target" : "ABOVE the 20 MB target",
             static_cast<double>(dense.file_bytes().size()) / 1e6 / total, f32_total / 1e6 / total);
  return 0;
}
