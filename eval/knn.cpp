// nanoflann 1.4 KD-tree (leaf size 10, exact search, eps 0).
#include "eval/knn.h"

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

struct PointKdTree::Impl {
  std::vector<Vec3f> points;
  Cloud cloud;
  std::unique_ptr<Tree> tree;
};

PointKdTree::PointKdTree(std::vector<Vec3f> points) : impl_(std::make_unique<Impl>()) {
  impl_->points = std::move(points);
  impl_->cloud.pts = &impl_->points;
  if (!impl_->points.empty())
    impl_->tree = std::make_unique<Tree>(3, impl_->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
}

PointKdTree::~PointKdTree() = default;
size_t PointKdTree::size() const { return impl_->points.size(); }
const std::vector<Vec3f>& PointKdTree::points() const { return impl_->points; }

void PointKdTree::nearest(const Vec3f* queries, size_t n, float* distance_out, int32_t* index_out) const {
  const Tree* tree = impl_->tree.get();
  parallel_for(0, static_cast<int64_t>(n), 2048, [&](int64_t lo, int64_t hi, int64_t) {
    for (int64_t i = lo; i < hi; ++i) {
      uint32_t idx = 0;
      float d2 = std::numeric_limits<float>::infinity();
      if (tree) {
        nanoflann::KNNResultSet<float, uint32_t> rs(1);
        rs.init(&idx, &d2);
        tree->findNeighbors(rs, queries[i].data(), nanoflann::SearchParams());
      }
      distance_out[i] = tree ? std::sqrt(d2) : std::numeric_limits<float>::infinity();
      if (index_out) index_out[i] = tree ? static_cast<int32_t>(idx) : -1;
    }
  });
}

std::vector<float> PointKdTree::nearest_distances(const std::vector<Vec3f>& queries) const {
  std::vector<float> d(queries.size());
  nearest(queries.data(), queries.size(), d.data(), nullptr);
  return d;
}

}  // namespace unislam::eval
