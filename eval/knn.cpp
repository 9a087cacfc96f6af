// nanoflann 1.4 KD-tree (leaf size 10, exact search, eps 0).
#include "eval/knn.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

#include "core/parallel.h"

namespace unislam::eval {

namespace {
struct Cloud {
  const std::vector<Vec3f>* pts;
  size_t kdtree_get_point_count() const { return pts->size(); }
  float kdtree_get_pt(size_t i, size_t dim) const { return (*pts)[i][dim]; }
  template <class Bbox>
  bool kdtree_get_bbox(Bbox&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>, Cloud, 3, uint32_t>;
}  // namespace

namespace {
// Spreads the low 21 bits of x to every third bit (Morton / Z-order code).
uint64_t spread_bits(uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffull;
  x = (x | x << 16) & 0x1f0000ff0000ffull;
  x = (x | x << 8) & 0x100f00f00f00f00full;
  x = (x | x << 4) & 0x10c30c30c30c30c3ull;
  x = (x | x << 2) & 0x1249249249249249ull;
  return x;
}

}  // namespace

std::vector<uint32_t> spatial_order(const Vec3f* q, size_t n) {
  Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::infinity()), hi = -lo;
  for (size_t i = 0; i < n; ++i) {
    if (!q[i].allFinite()) continue;
    lo = lo.cwiseMin(q[i]);
    hi = hi.cwiseMax(q[i]);
  }
  const Vec3f scale = (hi - lo).cwiseMax(Vec3f::Constant(1e-12f)).cwiseInverse() * 2097151.0f;
  std::vector<std::pair<uint64_t, uint32_t>> keyed(n);
  for (size_t i = 0; i < n; ++i) {
    uint64_t code = 0;
    if (q[i].allFinite()) {
      const Vec3f c = (q[i] - lo).cwiseProduct(scale);
      code = spread_bits(static_cast<uint64_t>(c.x())) | spread_bits(static_cast<uint64_t>(c.y())) << 1 |
             spread_bits(static_cast<uint64_t>(c.z())) << 2;
    }
    keyed[i] = {code, static_cast<uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<uint32_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = keyed[i].second;
  return order;
}

struct PointKdTree::Impl {
  std::vector<Vec3f> points;         // as given
  std::vector<Vec3f> sorted;         // in Z-order, what the tree indexes (cache-friendly leaves)
  std::vector<uint32_t> original;    // sorted index -> index in `points`
  Cloud cloud;
  std::unique_ptr<Tree> tree;
};

PointKdTree::PointKdTree(std::vector<Vec3f> points) : impl_(std::make_unique<Impl>()) {
  impl_->points = std::move(points);
  impl_->original = spatial_order(impl_->points.data(), impl_->points.size());
  impl_->sorted.resize(impl_->points.size());
  for (size_t k = 0; k < impl_->original.size(); ++k) impl_->sorted[k] = impl_->points[impl_->original[k]];
  impl_->cloud.pts = &impl_->sorted;
  if (!impl_->points.empty())
    impl_->tree = std::make_unique<Tree>(3, impl_->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
}

PointKdTree::~PointKdTree() = default;
size_t PointKdTree::size() const { return impl_->points.size(); }
const std::vector<Vec3f>& PointKdTree::points() const { return impl_->points; }

void PointKdTree::nearest(const Vec3f* queries, size_t n, float* distance_out, int32_t* index_out) const {
  const Tree* tree = impl_->tree.get();
  const std::vector<uint32_t>& original = impl_->original;
  const std::vector<uint32_t> order = n > 4096 ? spatial_order(queries, n) : std::vector<uint32_t>{};
  parallel_for(0, static_cast<int64_t>(n), 2048, [&](int64_t lo, int64_t hi, int64_t) {
    for (int64_t k = lo; k < hi; ++k) {
      const size_t i = order.empty() ? static_cast<size_t>(k) : order[k];
      uint32_t idx = 0;
      float d2 = std::numeric_limits<float>::infinity();
      if (tree) {
        nanoflann::KNNResultSet<float, uint32_t> rs(1);
        rs.init(&idx, &d2);
        tree->findNeighbors(rs, queries[i].data(), nanoflann::SearchParams());
      }
      distance_out[i] = tree ? std::sqrt(d2) : std::numeric_limits<float>::infinity();
      if (index_out) index_out[i] = tree ? static_cast<int32_t>(original[idx]) : -1;
    }
  });
}

std::vector<float> PointKdTree::nearest_distances(const std::vector<Vec3f>& queries) const {
  std::vector<float> d(queries.size());
  nearest(queries.data(), queries.size(), d.data(), nullptr);
  return d;
}

namespace {
// A nanoflann result set that records nothing: each point found within the radius is flagged at
// once (no list per query, so no allocation per query).
struct MarkResultSet {
  float radius_sq;
  const uint32_t* original;
  uint8_t* flags;
  size_t size() const { return 0; }
  bool full() const { return true; }
  bool addPoint(float d2, uint32_t idx) {
    if (d2 < radius_sq) std::atomic_ref<uint8_t>(flags[original[idx]]).store(1, std::memory_order_relaxed);
    return true;
  }
  float worstDist() const { return radius_sq; }
};
}  // namespace

void PointKdTree::mark_within(const Vec3f* queries, size_t n, float radius, uint8_t* flags) const {
  const Tree* tree = impl_->tree.get();
  if (!tree || n == 0 || !(radius > 0)) return;
  const uint32_t* original = impl_->original.data();
  parallel_for(0, static_cast<int64_t>(n), 4096, [&](int64_t lo, int64_t hi, int64_t) {
    MarkResultSet rs{radius * radius, original, flags};
    for (int64_t k = lo; k < hi; ++k) tree->findNeighbors(rs, queries[k].data(), nanoflann::SearchParams());
  });
}

}  // namespace unislam::eval
