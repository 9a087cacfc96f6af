// ICP: nearest neighbour within the correspondence radius (KD-tree), Kabsch/Umeyama update.
#include "eval/icp.h"

#include <Eigen/Geometry>
#include <cmath>

#include "core/mesh.h"
#include "eval/knn.h"

namespace unislam::eval {

namespace {
struct Matches {
  std::vector<int32_t> src, dst;
  double fitness = 0, rmse = 0;
};

Matches correspond(const std::vector<Vec3f>& moved, const PointKdTree& tree, double max_dist) {
  std::vector<float> d(moved.size());
  std::vector<int32_t> idx(moved.size());
  tree.nearest(moved.data(), moved.size(), d.data(), idx.data());
  Matches m;
  double sq = 0;
  for (size_t i = 0; i < moved.size(); ++i) {
    if (idx[i] >= 0 && d[i] <= max_dist) {
      m.src.push_back(static_cast<int32_t>(i));
      m.dst.push_back(idx[i]);
      sq += static_cast<double>(d[i]) * d[i];
    }
  }
  if (!m.src.empty()) {
    m.fitness = static_cast<double>(m.src.size()) / moved.size();
    m.rmse = std::sqrt(sq / m.src.size());
  }
  return m;
}
}  // namespace

IcpResult icp_point_to_point(const std::vector<Vec3f>& source, const std::vector<Vec3f>& target,
                             const IcpOptions& opt) {
  IcpResult r;
  if (source.empty() || target.empty()) return r;
  PointKdTree tree(target);
  std::vector<Vec3f> moved = source;
  Matches m = correspond(moved, tree, opt.max_correspondence_m);
  r.fitness = m.fitness;
  r.inlier_rmse_m = m.rmse;
  for (int it = 0; it < opt.max_iterations; ++it) {
    if (m.src.size() < 3) break;
    if (m.fitness == 1.0 && m.rmse == 0.0) break;  // already aligned exactly (a mesh against itself)
    Eigen::Matrix3Xd a(3, m.src.size()), b(3, m.src.size());
    for (size_t k = 0; k < m.src.size(); ++k) {
      a.col(k) = moved[m.src[k]].cast<double>();
      b.col(k) = target[m.dst[k]].cast<double>();
    }
    const Mat4d u = Eigen::umeyama(a, b, false);
    if (!u.allFinite()) break;
    SE3d update = SE3d::Identity();
    update.linear() = u.topLeftCorner<3, 3>();
    update.translation() = u.topRightCorner<3, 1>();
    r.target_from_source = update * r.target_from_source;
    const SE3d& total = r.target_from_source;
    for (size_t i = 0; i < source.size(); ++i) moved[i] = (total * source[i].cast<double>()).cast<float>();
    r.iterations = it + 1;
    const Matches prev = std::move(m);
    m = correspond(moved, tree, opt.max_correspondence_m);
    r.fitness = m.fitness;
    r.inlier_rmse_m = m.rmse;
    if (std::abs(prev.fitness - m.fitness) < opt.relative_fitness &&
        std::abs(prev.rmse - m.rmse) < opt.relative_rmse)
      break;
  }
  return r;
}

IcpResult align_mesh_icp(TriangleMesh* rec, const TriangleMesh& gt, const IcpOptions& opt) {
  const IcpResult r = icp_point_to_point(rec->vertices, gt.vertices, opt);
  rec->transform(r.target_from_source);
  return r;
}

}  // namespace unislam::eval
