// Exact 1-nearest-neighbour queries on a 3-D point set (nanoflann KD-tree behind a pImpl), with
// queries parallel over the batch (core parallel_for).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/se3.h"

namespace unislam::eval {

// Indices of the points in Z-order (Morton code over their bounding box; non-finite points
// first). Queries in this order walk nearby tree nodes and stay in cache: random-order queries
// are several times slower. Callers write results back at the original indices, so outputs do
// not depend on the order. The tree also stores its points in this order.
std::vector<uint32_t> spatial_order(const Vec3f* points, size_t n);

class PointKdTree {
 public:
  // Keeps a copy of the points. An empty set answers every query with distance +inf, index -1.
  explicit PointKdTree(std::vector<Vec3f> points);
  ~PointKdTree();
  PointKdTree(const PointKdTree&) = delete;
  PointKdTree& operator=(const PointKdTree&) = delete;

  // Euclidean distance to, and index of, the nearest point, for each query (in parallel).
  // `index_out` may be null.
  void nearest(const Vec3f* queries, size_t n, float* distance_out, int32_t* index_out) const;
  std::vector<float> nearest_distances(const std::vector<Vec3f>& queries) const;
  // Sets flags[i] = 1 for every tree point i closer than `radius` (strictly) to some query, in
  // parallel over the queries; other flags are left as they are. `flags` has size() entries.
  void mark_within(const Vec3f* queries, size_t n, float radius, uint8_t* flags) const;
  size_t size() const;
  const std::vector<Vec3f>& points() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace unislam::eval
