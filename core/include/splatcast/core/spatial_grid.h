// PointGrid: a uniform grid over 3D points for k-nearest-neighbour and radius queries.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace splatcast::core {

class PointGrid {
 public:
  /// Indexes `points` ([M, 3], kept by reference) in cells of about `cell` metres (grown if the
  /// grid would exceed ~4M cells).
  PointGrid(std::span<const float> points, float cell);

  /// The k (≤ 16) nearest points to p, closest first; returns how many were found (< k only
  /// when the set is smaller). Ties go to the lower index.
  int nearest(const float p[3], int k, uint32_t* index, float* distance2) const;

  /// True when some point lies strictly within `radius` of p.
  bool any_within(const float p[3], float radius) const;

 private:
  int64_t cell_of(float v, int axis) const;
  std::span<const float> points_;
  float origin_[3] = {0, 0, 0};
  float cell_ = 1;
  int64_t dims_[3] = {1, 1, 1};
  std::vector<uint32_t> cell_start_;  // [cells + 1]
  std::vector<uint32_t> order_;       // point indices grouped by cell
};

/// Greedy Poisson-disk selection: scans `candidates` in order and keeps those at least
/// `radius` from every kept one. Returns the kept candidate indices (positions index `points`).
std::vector<uint32_t> poisson_disk_select(std::span<const float> points, std::span<const uint32_t> candidates,
                                          float radius, size_t limit);

/// Poisson-disk sampling of exactly `count` points of `points` (or all, if fewer): the largest
/// radius (by bisection) that yields at least `count`, scanned in a seeded random order.
std::vector<uint32_t> poisson_disk_sample(std::span<const float> points, size_t count, uint64_t seed);

}  // namespace splatcast::core
