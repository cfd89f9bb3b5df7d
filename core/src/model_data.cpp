// Dequantizing a Model into ModelData, and densifying kept sets.
#include "splatcast/core/model_data.h"

#include <type_traits>

#include "splatcast/core/half.h"
#include "splatcast/model.pb.h"

namespace splatcast::core {
namespace {

// One tensor's values as ModelData holds them: f16 bit patterns become floats, the rest is copied.
template <typename Out, typename In>
void load(std::vector<Out>& out, std::span<const In> in) {
  if constexpr (std::is_same_v<Out, float> && std::is_same_v<In, uint16_t>) {
    out = halves_to_floats(in);
  } else {
    out.assign(in.begin(), in.end());
  }
}

void densify_attribute(uint32_t n, uint32_t row_width, std::vector<uint32_t>& index, std::vector<float>& rows) {
  std::vector<float> dense(static_cast<size_t>(n) * row_width, 0.0f);
  for (size_t r = 0; r < index.size(); ++r) {
    std::copy_n(rows.begin() + static_cast<std::ptrdiff_t>(r * row_width), row_width,
                dense.begin() + static_cast<std::ptrdiff_t>(size_t{index[r]} * row_width));
  }
  index.resize(n);
  for (uint32_t k = 0; k < n; ++k) index[k] = k;
  rows = std::move(dense);
}

}  // namespace

ModelData to_model_data(const Model& model) {
  const ModelTensors& t = model.tensors();
  const ModelCounts& c = model.counts();
  const auto& prov = model.manifest().provenance();
  ModelData d;
  d.name = model.name();
  d.num_components = c.num_components;
  d.feature_size = c.feature_size;
  d.hidden_size = c.hidden_size;
  d.num_nodes = c.num_nodes;
  d.parents = model.parents();
#define SPLATCAST_LOAD(name) load(d.name, t.name);
  SPLATCAST_FIXED_TENSORS(SPLATCAST_LOAD)
#undef SPLATCAST_LOAD
  d.node_index.resize(size_t{c.num_gaussians} * 3);
  for (size_t k = 0; k < c.num_gaussians; ++k) {
    for (size_t j = 0; j < 3; ++j) d.node_index[3 * k + j] = t.node_of(k, j);
  }
  d.default_camera = model.default_camera();
  d.generator = prov.generator();
  d.training_set = prov.training_set();
  d.seed = prov.seed();
  d.notes = prov.notes();
  for (const auto& [k, v] : prov.metrics()) d.metrics[k] = v;
  return d;
}

ModelData densified(const ModelData& data) {
  ModelData d = data;
  const uint32_t n = d.num_gaussians();
  densify_attribute(n, d.feature_size * 4, d.bs_rotation_index, d.bs_rotation);
  densify_attribute(n, d.feature_size * 3, d.bs_scale_index, d.bs_scale);
  densify_attribute(n, d.feature_size * 3, d.bs_color_index, d.bs_color);
  return d;
}

}  // namespace splatcast::core
