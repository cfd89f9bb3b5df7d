// Pruning: features per pose from the exported model's decoder, then per-Gaussian corrective
// variance, top-K by nth_element.
#include "splatcast/core/pruning.h"

#include <algorithm>
#include <numeric>

#include "splatcast/core/decoder.h"
#include "splatcast/core/model_file.h"

namespace splatcast::core {
namespace {

void prune_attribute(const std::vector<std::vector<float>>& features, uint32_t B, uint32_t width, uint32_t keep,
                     std::span<const uint16_t> component, std::vector<uint32_t>& index, std::vector<float>& rows) {
  const size_t kept = index.size();
  if (keep >= kept) return;
  std::vector<double> variance(kept, 0.0);
  std::vector<double> mean(width), m2(width);
  for (size_t r = 0; r < kept; ++r) {
    std::fill(mean.begin(), mean.end(), 0.0);
    std::fill(m2.begin(), m2.end(), 0.0);
    const float* row = &rows[r * B * width];
    const size_t c = component[index[r]];
    for (const auto& e : features) {
      for (uint32_t a = 0; a < width; ++a) {
        double d = 0;
        for (uint32_t b = 0; b < B; ++b) d += double{e[c * B + b]} * row[b * width + a];
        mean[a] += d;
        m2[a] += d * d;
      }
    }
    const double n = static_cast<double>(features.size());
    for (uint32_t a = 0; a < width; ++a) variance[r] += m2[a] / n - (mean[a] / n) * (mean[a] / n);
  }
  std::vector<uint32_t> order(kept);
  std::iota(order.begin(), order.end(), 0u);
  std::nth_element(order.begin(), order.begin() + keep, order.end(), [&](uint32_t a, uint32_t b) {
    return variance[a] != variance[b] ? variance[a] > variance[b] : a < b;
  });
  order.resize(keep);
  std::sort(order.begin(), order.end());
  std::vector<uint32_t> new_index(keep);
  std::vector<float> new_rows(size_t{keep} * B * width);
  for (size_t i = 0; i < keep; ++i) {
    new_index[i] = index[order[i]];
    std::copy_n(&rows[size_t{order[i]} * B * width], B * width, &new_rows[i * B * width]);
  }
  index = std::move(new_index);
  rows = std::move(new_rows);
}

}  // namespace

Result<ModelData> prune_blendshapes(const ModelData& data, std::span<const PoseParams> poses, const PruneCounts& keep) {
  if (poses.empty()) return make_error("prune: no poses to measure corrective variance over");
  auto bytes = serialize_model(data);
  if (!bytes) return bytes.error();
  auto model = ModelReader::parse(*bytes, ModelReadOptions{UINT64_MAX});
  if (!model) return model.error();
  Decoder decoder(*model);
  std::vector<std::vector<float>> features;
  for (const PoseParams& pose : poses) {
    decoder.compute_features(pose);
    features.push_back(decoder.features());
  }
  ModelData out = data;
  const uint32_t B = data.feature_size;
  prune_attribute(features, B, 4, keep.rotation, model->tensors().component, out.bs_rotation_index, out.bs_rotation);
  prune_attribute(features, B, 3, keep.scale, model->tensors().component, out.bs_scale_index, out.bs_scale);
  prune_attribute(features, B, 3, keep.color, model->tensors().component, out.bs_color_index, out.bs_color);
  return out;
}

}  // namespace splatcast::core
