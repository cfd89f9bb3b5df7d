// Rasterizer stages: project (parallel), stable radix sort by depth, tile binning, tile blending
// (parallel over tiles; each pixel is independent, so the image does not depend on threading).
#include "splatcast/core/rasterizer.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>

namespace splatcast::core {
namespace {

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}


// LSD radix sort of 64-bit keys, 16 bits a pass over the bits that vary. Stable.
void radix_sort(std::vector<uint64_t>& keys, std::vector<uint64_t>& tmp, std::vector<uint32_t>& count) {
  tmp.resize(keys.size());
  uint64_t all_or = 0, all_and = ~0ull;
  for (uint64_t k : keys) {
    all_or |= k;
    all_and &= k;
  }
  const uint64_t varying = all_or ^ all_and;
  count.resize(1u << 16);
  for (int shift = 0; shift < 64; shift += 16) {
    if (((varying >> shift) & 0xffffu) == 0) continue;
    std::fill(count.begin(), count.end(), 0u);
    for (uint64_t k : keys) ++count[(k >> shift) & 0xffffu];
    uint32_t sum = 0;
    for (uint32_t& c : count) {
      const uint32_t v = c;
      c = sum;
      sum += v;
    }
    for (uint64_t k : keys) tmp[count[(k >> shift) & 0xffffu]++] = k;
    keys.swap(tmp);
  }
}

}  // namespace

bool project_gaussian(const GaussianCloud& cloud, size_t i, const Camera& camera, Splat& out) {
  const float opacity = cloud.opacity[i];
  if (!(opacity >= kMinAlpha)) return false;  // α = o·exp(·) ≤ o can never reach 1/255
  float r[9], t[3];
  for (size_t k = 0; k < 9; ++k) r[k] = static_cast<float>(camera.rotation[k]);
  for (size_t k = 0; k < 3; ++k) t[k] = static_cast<float>(camera.translation[k]);
  const float* m = &cloud.mean[3 * i];
  const float x = r[0] * m[0] + r[1] * m[1] + r[2] * m[2] + t[0];
  const float y = r[3] * m[0] + r[4] * m[1] + r[5] * m[2] + t[1];
  const float z = r[6] * m[0] + r[7] * m[1] + r[8] * m[2] + t[2];
  if (!(z >= kNearPlane)) return false;
  const float fx = static_cast<float>(camera.fx), fy = static_cast<float>(camera.fy);
  const float lim_x = kFrustumClamp * 0.5f * static_cast<float>(camera.width) / fx;
  const float lim_y = kFrustumClamp * 0.5f * static_cast<float>(camera.height) / fy;
  const float tx = std::clamp(x / z, -lim_x, lim_x);
  const float ty = std::clamp(y / z, -lim_y, lim_y);
  // J = [[fx/z, 0, -fx tx/z], [0, fy/z, -fy ty/z]] (tx, ty are the clamped X/Z, Y/Z); T = J R_c.
  const float j00 = fx / z, j02 = -fx * tx / z, j11 = fy / z, j12 = -fy * ty / z;
  float tm[6];
  for (int c = 0; c < 3; ++c) {
    tm[c] = j00 * r[c] + j02 * r[6 + c];
    tm[3 + c] = j11 * r[3 + c] + j12 * r[6 + c];
  }
  const float* s = &cloud.cov[6 * i];
  const float sigma[9] = {s[0], s[1], s[2], s[1], s[3], s[4], s[2], s[4], s[5]};
  float ts[6];  // T Σ, 2x3
  for (int row = 0; row < 2; ++row) {
    for (int c = 0; c < 3; ++c) {
      ts[3 * row + c] = tm[3 * row] * sigma[c] + tm[3 * row + 1] * sigma[3 + c] + tm[3 * row + 2] * sigma[6 + c];
    }
  }
  const float a = ts[0] * tm[0] + ts[1] * tm[1] + ts[2] * tm[2] + kCovarianceBlur;
  const float b = ts[0] * tm[3] + ts[1] * tm[4] + ts[2] * tm[5];
  const float c = ts[3] * tm[3] + ts[4] * tm[4] + ts[5] * tm[5] + kCovarianceBlur;
  const float det = a * c - b * b;
  if (!(det > 0.0f)) return false;
  const float mid = 0.5f * (a + c);
  const float lambda_max = mid + std::sqrt(std::max(mid * mid - det, 0.0f));
  const float radius = std::ceil(3.0f * std::sqrt(lambda_max));
  const float mx = fx * x / z + static_cast<float>(camera.cx);
  const float my = fy * y / z + static_cast<float>(camera.cy);
  // Pixels whose centre (u + 0.5) lies within [mx - r, mx + r].
  const float fu0 = std::ceil(mx - radius - 0.5f), fu1 = std::floor(mx + radius - 0.5f);
  const float fv0 = std::ceil(my - radius - 0.5f), fv1 = std::floor(my + radius - 0.5f);
  if (!(fu1 >= 0.0f && fv1 >= 0.0f && fu0 <= static_cast<float>(camera.width - 1) &&
        fv0 <= static_cast<float>(camera.height - 1))) {
    return false;
  }
  out.mean_x = mx;
  out.mean_y = my;
  out.conic[0] = c / det;
  out.conic[1] = -b / det;
  out.conic[2] = a / det;
  out.depth = z;
  out.opacity = opacity;
  out.skip_below = std::log(kMinAlpha / opacity) - 1e-3f;
  for (int k = 0; k < 3; ++k) out.color[k] = cloud.color[3 * i + static_cast<size_t>(k)];
  out.u0 = static_cast<int32_t>(std::max(fu0, 0.0f));
  out.u1 = static_cast<int32_t>(std::min(fu1, static_cast<float>(camera.width - 1)));
  out.v0 = static_cast<int32_t>(std::max(fv0, 0.0f));
  out.v1 = static_cast<int32_t>(std::min(fv1, static_cast<float>(camera.height - 1)));
  out.index = static_cast<uint32_t>(i);
  return true;
}

Rasterizer::Rasterizer(ThreadPool* pool) : pool_(pool) {}

void Rasterizer::render(const GaussianCloud& cloud, const Camera& camera, const RasterOptions& options, ImageF& out,
                        RasterTimings* timings) {
  const auto start = std::chrono::steady_clock::now();
  const size_t n = cloud.size();
  projected_.resize(n);
  visible_.resize(n);
  run_parallel(pool_, n, 8192, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) visible_[i] = project_gaussian(cloud, i, camera, projected_[i]) ? 1 : 0;
  });
  const double project_ms = ms_since(start);

  // Sort visible Gaussians by (depth, index): the key's low half is the visible ordinal, which
  // increases with the index, so equal depths keep index order.
  keys_.clear();
  for (size_t i = 0; i < n; ++i) {
    if (visible_[i]) {
      const uint64_t depth_bits = std::bit_cast<uint32_t>(projected_[i].depth);  // positive: monotone
      keys_.push_back(depth_bits << 32 | static_cast<uint32_t>(i));
    }
  }
  radix_sort(keys_, keys_tmp_, radix_count_);
  sorted_.resize(keys_.size());
  for (size_t s = 0; s < keys_.size(); ++s) sorted_[s] = projected_[keys_[s] & 0xffffffffu];
  const double sort_ms = ms_since(start) - project_ms;

  // Bin into tiles in sorted order (counting sort: stable).
  const int tiles_x = (camera.width + kTileSize - 1) / kTileSize;
  const int tiles_y = (camera.height + kTileSize - 1) / kTileSize;
  const size_t num_tiles = static_cast<size_t>(tiles_x) * static_cast<size_t>(tiles_y);
  tile_offsets_.assign(num_tiles + 1, 0);
  for (const Splat& sp : sorted_) {
    for (int ty = sp.v0 / kTileSize; ty <= sp.v1 / kTileSize; ++ty) {
      for (int tx = sp.u0 / kTileSize; tx <= sp.u1 / kTileSize; ++tx) ++tile_offsets_[static_cast<size_t>(ty * tiles_x + tx) + 1];
    }
  }
  for (size_t t = 0; t < num_tiles; ++t) tile_offsets_[t + 1] += tile_offsets_[t];
  tile_lists_.resize(tile_offsets_[num_tiles]);
  tile_fill_.assign(tile_offsets_.begin(), tile_offsets_.end() - 1);
  for (size_t s = 0; s < sorted_.size(); ++s) {
    const Splat& sp = sorted_[s];
    for (int ty = sp.v0 / kTileSize; ty <= sp.v1 / kTileSize; ++ty) {
      for (int tx = sp.u0 / kTileSize; tx <= sp.u1 / kTileSize; ++tx) {
        tile_lists_[tile_fill_[static_cast<size_t>(ty * tiles_x + tx)]++] = static_cast<uint32_t>(s);
      }
    }
  }
  const double bin_ms = ms_since(start) - project_ms - sort_ms;

  out.width = camera.width;
  out.height = camera.height;
  out.rgb.resize(static_cast<size_t>(camera.width) * static_cast<size_t>(camera.height) * 3);
  const auto bg = options.background;
  run_parallel(pool_, num_tiles, 1, [&](size_t begin, size_t end) {
    // The tile's splats, copied in blending order into a compact per-thread array so the pixel
    // loops stay in cache. `skip_below` is a power under which α < 1/255 for certain (with a
    // margin far above float rounding), so most pixels far from a splat's centre skip exp();
    // pixels near the threshold take the exact test, so the image is unchanged.
    struct TileSplat {
      float mean_x, mean_y, conic0, conic1, conic2, opacity, skip_below, color[3];
      int32_t u0, u1, v0, v1;
    };
    thread_local std::vector<TileSplat> local;
    for (size_t tile = begin; tile < end; ++tile) {
      const int tx = static_cast<int>(tile % static_cast<size_t>(tiles_x));
      const int ty = static_cast<int>(tile / static_cast<size_t>(tiles_x));
      const uint32_t* list = tile_lists_.data() + tile_offsets_[tile];
      const size_t count = tile_offsets_[tile + 1] - tile_offsets_[tile];
      local.resize(count);
      for (size_t g = 0; g < count; ++g) {
        const Splat& sp = sorted_[list[g]];
        local[g] = {sp.mean_x, sp.mean_y, sp.conic[0], sp.conic[1], sp.conic[2], sp.opacity,
                    sp.skip_below, {sp.color[0], sp.color[1], sp.color[2]},
                    sp.u0, sp.u1, sp.v0, sp.v1};
      }
      const int y_end = std::min(camera.height, (ty + 1) * kTileSize);
      const int x_end = std::min(camera.width, (tx + 1) * kTileSize);
      for (int v = ty * kTileSize; v < y_end; ++v) {
        for (int u = tx * kTileSize; u < x_end; ++u) {
          const float px = static_cast<float>(u) + 0.5f, py = static_cast<float>(v) + 0.5f;
          float cr = 0, cg = 0, cb = 0, transmittance = 1.0f;
          for (size_t g = 0; g < count; ++g) {
            const TileSplat& sp = local[g];
            if (u < sp.u0 || u > sp.u1 || v < sp.v0 || v > sp.v1) continue;
            const float dx = px - sp.mean_x, dy = py - sp.mean_y;
            const float power = -0.5f * (sp.conic0 * dx * dx + sp.conic2 * dy * dy) - sp.conic1 * dx * dy;
            if (power < sp.skip_below) continue;
            const float alpha = std::min(kMaxAlpha, sp.opacity * std::exp(power));
            if (alpha < kMinAlpha) continue;
            const float next = transmittance * (1.0f - alpha);
            if (next < kMinTransmittance) break;
            const float weight = transmittance * alpha;
            cr += weight * sp.color[0];
            cg += weight * sp.color[1];
            cb += weight * sp.color[2];
            transmittance = next;
          }
          float* px_out = &out.rgb[(static_cast<size_t>(v) * static_cast<size_t>(camera.width) + static_cast<size_t>(u)) * 3];
          px_out[0] = cr + transmittance * bg[0];
          px_out[1] = cg + transmittance * bg[1];
          px_out[2] = cb + transmittance * bg[2];
        }
      }
    }
  });
  if (timings) {
    timings->project_ms = project_ms;
    timings->sort_ms = sort_ms;
    timings->bin_ms = bin_ms;
    timings->total_ms = ms_since(start);
    timings->raster_ms = timings->total_ms - project_ms - sort_ms - bin_ms;
    timings->visible = sorted_.size();
    timings->tile_pairs = tile_lists_.size();
  }
}

}  // namespace splatcast::core
