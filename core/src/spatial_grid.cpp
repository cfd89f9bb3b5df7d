// PointGrid: points bucketed by cell with a counting sort; queries walk rings of cells outward.
#include "splatcast/core/spatial_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "splatcast/core/random.h"

namespace splatcast::core {

PointGrid::PointGrid(std::span<const float> points, float cell) : points_(points) {
  const size_t m = points.size() / 3;
  float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
  float hi[3] = {std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest()};
  for (size_t i = 0; i < m; ++i) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], points[3 * i + static_cast<size_t>(a)]);
      hi[a] = std::max(hi[a], points[3 * i + static_cast<size_t>(a)]);
    }
  }
  if (m == 0) {
    for (int a = 0; a < 3; ++a) lo[a] = hi[a] = 0;
  }
  cell_ = std::max(cell, 1e-6f);
  while (true) {
    int64_t total = 1;
    for (int a = 0; a < 3; ++a) {
      dims_[a] = std::max<int64_t>(1, static_cast<int64_t>(std::floor((hi[a] - lo[a]) / cell_)) + 1);
      total *= dims_[a];
    }
    if (total <= (4 << 20)) break;
    cell_ *= 1.5f;
  }
  for (int a = 0; a < 3; ++a) origin_[a] = lo[a];
  const auto cells = static_cast<size_t>(dims_[0] * dims_[1] * dims_[2]);
  cell_start_.assign(cells + 1, 0);
  std::vector<uint32_t> cell_index(m);
  for (size_t i = 0; i < m; ++i) {
    const int64_t c = (cell_of(points[3 * i + 2], 2) * dims_[1] + cell_of(points[3 * i + 1], 1)) * dims_[0] + cell_of(points[3 * i], 0);
    cell_index[i] = static_cast<uint32_t>(c);
    ++cell_start_[static_cast<size_t>(c) + 1];
  }
  for (size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  order_.resize(m);
  std::vector<uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t i = 0; i < m; ++i) order_[fill[cell_index[i]]++] = static_cast<uint32_t>(i);
}

int64_t PointGrid::cell_of(float v, int axis) const {
  const auto c = static_cast<int64_t>(std::floor((v - origin_[axis]) / cell_));
  return std::clamp<int64_t>(c, 0, dims_[axis] - 1);
}

int PointGrid::nearest(const float p[3], int k, uint32_t* index, float* distance2) const {
  k = std::clamp(k, 0, 16);
  int found = 0;
  const int64_t c[3] = {cell_of(p[0], 0), cell_of(p[1], 1), cell_of(p[2], 2)};
  const int64_t max_ring = std::max({dims_[0], dims_[1], dims_[2]});
  auto consider = [&](uint32_t i) {
    const float* q = &points_[3 * size_t{i}];
    const float d2 = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) + (q[2] - p[2]) * (q[2] - p[2]);
    int pos = found;
    while (pos > 0 && (distance2[pos - 1] > d2 || (distance2[pos - 1] == d2 && index[pos - 1] > i))) --pos;
    if (pos >= k) return;
    const int last = std::min(found, k - 1);
    for (int s = last; s > pos; --s) {
      distance2[s] = distance2[s - 1];
      index[s] = index[s - 1];
    }
    distance2[pos] = d2;
    index[pos] = i;
    found = std::min(found + 1, k);
  };
  for (int64_t ring = 0; ring <= max_ring; ++ring) {
    for (int64_t z = c[2] - ring; z <= c[2] + ring; ++z) {
      if (z < 0 || z >= dims_[2]) continue;
      for (int64_t y = c[1] - ring; y <= c[1] + ring; ++y) {
        if (y < 0 || y >= dims_[1]) continue;
        const bool shell_zy = std::abs(z - c[2]) == ring || std::abs(y - c[1]) == ring;
        for (int64_t x = c[0] - ring; x <= c[0] + ring; ++x) {
          if (x < 0 || x >= dims_[0]) continue;
          if (!shell_zy && std::abs(x - c[0]) != ring) continue;
          const auto cell = static_cast<size_t>((z * dims_[1] + y) * dims_[0] + x);
          for (uint32_t s = cell_start_[cell]; s < cell_start_[cell + 1]; ++s) consider(order_[s]);
        }
      }
    }
    // Points in later rings are at least ring * cell away from p.
    const float reach = static_cast<float>(ring) * cell_;
    if (found == k && distance2[k - 1] <= reach * reach) break;
  }
  return found;
}

bool PointGrid::any_within(const float p[3], float radius) const {
  const float r2 = radius * radius;
  const int64_t lo[3] = {cell_of(p[0] - radius, 0), cell_of(p[1] - radius, 1), cell_of(p[2] - radius, 2)};
  const int64_t hi[3] = {cell_of(p[0] + radius, 0), cell_of(p[1] + radius, 1), cell_of(p[2] + radius, 2)};
  for (int64_t z = lo[2]; z <= hi[2]; ++z) {
    for (int64_t y = lo[1]; y <= hi[1]; ++y) {
      for (int64_t x = lo[0]; x <= hi[0]; ++x) {
        const auto cell = static_cast<size_t>((z * dims_[1] + y) * dims_[0] + x);
        for (uint32_t s = cell_start_[cell]; s < cell_start_[cell + 1]; ++s) {
          const float* q = &points_[3 * size_t{order_[s]}];
          const float d2 = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) + (q[2] - p[2]) * (q[2] - p[2]);
          if (d2 < r2) return true;
        }
      }
    }
  }
  return false;
}

std::vector<uint32_t> poisson_disk_select(std::span<const float> points, std::span<const uint32_t> candidates,
                                          float radius, size_t limit) {
  std::vector<uint32_t> kept;
  std::vector<float> kept_points;
  // A dynamic grid of kept points: a hash from cell to the kept ids in it.
  const float cell = std::max(radius, 1e-6f);
  struct Key {
    int64_t x, y, z;
  };
  auto hash = [](int64_t x, int64_t y, int64_t z) {
    return static_cast<uint64_t>(x) * 73856093ull ^ static_cast<uint64_t>(y) * 19349663ull ^ static_cast<uint64_t>(z) * 83492791ull;
  };
  const size_t table_size = 1u << 16;
  std::vector<std::vector<uint32_t>> table(table_size);
  for (uint32_t cand : candidates) {
    if (kept.size() >= limit) break;
    const float* p = &points[3 * size_t{cand}];
    const Key k{static_cast<int64_t>(std::floor(p[0] / cell)), static_cast<int64_t>(std::floor(p[1] / cell)),
                static_cast<int64_t>(std::floor(p[2] / cell))};
    bool ok = true;
    for (int64_t dz = -1; dz <= 1 && ok; ++dz) {
      for (int64_t dy = -1; dy <= 1 && ok; ++dy) {
        for (int64_t dx = -1; dx <= 1 && ok; ++dx) {
          for (uint32_t id : table[hash(k.x + dx, k.y + dy, k.z + dz) & (table_size - 1)]) {
            const float* q = &kept_points[3 * size_t{id}];
            const float d2 = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) + (q[2] - p[2]) * (q[2] - p[2]);
            if (d2 < radius * radius) {
              ok = false;
              break;
            }
          }
        }
      }
    }
    if (!ok) continue;
    table[hash(k.x, k.y, k.z) & (table_size - 1)].push_back(static_cast<uint32_t>(kept.size()));
    kept.push_back(cand);
    kept_points.insert(kept_points.end(), p, p + 3);
  }
  return kept;
}

std::vector<uint32_t> poisson_disk_sample(std::span<const float> points, size_t count, uint64_t seed) {
  const size_t m = points.size() / 3;
  std::vector<uint32_t> order(m);
  std::iota(order.begin(), order.end(), 0u);
  if (count >= m) return order;
  Rng rng(seed);
  for (size_t i = m - 1; i > 0; --i) std::swap(order[i], order[rng.below(i + 1)]);
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<float>::max();
    hi[a] = std::numeric_limits<float>::lowest();
  }
  for (size_t i = 0; i < m; ++i) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], points[3 * i + static_cast<size_t>(a)]);
      hi[a] = std::max(hi[a], points[3 * i + static_cast<size_t>(a)]);
    }
  }
  float r_hi = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  float r_lo = 0.0f;
  std::vector<uint32_t> best = std::vector<uint32_t>(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(count));
  for (int iter = 0; iter < 24; ++iter) {
    const float r = 0.5f * (r_lo + r_hi);
    auto kept = poisson_disk_select(points, order, r, count);
    if (kept.size() >= count) {
      best = std::move(kept);
      r_lo = r;
    } else {
      r_hi = r;
    }
  }
  return best;
}

}  // namespace splatcast::core
