// Surface sampling, KD-tree 1-NN, reconstruction metrics and ICP against analytic cases and
// brute-force oracles.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/parallel.h"
#include "core/rng.h"
#include "eval/icp.h"
#include "eval/knn.h"
#include "eval/recon_metrics.h"
#include "eval/surface_sampling.h"
#include "tests/eval/fixtures.h"

namespace unislam::eval {
namespace {

using testing::box;
using testing::plane_grid;
using testing::uv_sphere;

TEST(EvalSampling, AreaWeightedAndOnTheSurface) {
  // Two disjoint triangles of areas 0.5 and 1.5: a quarter of the samples on the first.
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 5}, {3, 0, 5}, {0, 1, 5}};
  m.faces = {{0, 1, 2}, {3, 4, 5}};
  const size_t n = 40000;
  auto s = sample_surface(m, n, 7);
  ASSERT_TRUE(s.ok());
  size_t first = 0;
  Eigen::Vector3d mean_first = Eigen::Vector3d::Zero();
  for (const Vec3f& p : *s) {
    const bool lower = p.z() == 0.0f;
    EXPECT_TRUE(lower || p.z() == 5.0f);
    const double a = lower ? 1.0 : 3.0;
    EXPECT_LE(p.x() / a + p.y(), 1.0 + 1e-6);  // inside the triangle
    EXPECT_GE(p.x(), -1e-7);
    EXPECT_GE(p.y(), -1e-7);
    if (lower) {
      ++first;
      mean_first += p.cast<double>();
    }
  }
  const double frac = static_cast<double>(first) / n;
  EXPECT_NEAR(frac, 0.25, 4 * std::sqrt(0.25 * 0.75 / n));
  mean_first /= first;  // uniform in the triangle: mean = centroid (1/3, 1/3)
  EXPECT_NEAR(mean_first.x(), 1.0 / 3, 0.01);
  EXPECT_NEAR(mean_first.y(), 1.0 / 3, 0.01);
}

TEST(EvalSampling, SeededAndThreadCountIndependent) {
  const TriangleMesh m = uv_sphere(1.0f, 20, 40);
  set_num_threads(1);
  auto a = sample_surface(m, 50000, 3);
  set_num_threads(2);
  auto b = sample_surface(m, 50000, 3);
  auto c = sample_surface(m, 50000, 4);
  set_num_threads(0);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(*a, *b);
  EXPECT_NE(*a, *c);
}

TEST(EvalSampling, RejectsBadMeshes) {
  TriangleMesh empty;
  EXPECT_FALSE(sample_surface(empty, 10, 0).ok());
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.faces = {{0, 1, 2}};
  EXPECT_FALSE(sample_surface(flat, 10, 0).ok());  // zero area
  TriangleMesh bad = flat;
  bad.faces = {{0, 1, 7}};
  EXPECT_FALSE(sample_surface(bad, 10, 0).ok());
  TriangleMesh nan = plane_grid(1, 1, 0, 2);
  nan.vertices[3].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(sample_surface(nan, 10, 0).ok());
}

TEST(EvalKdTree, NearestEqualsBruteForce) {
  Rng rng(11);
  std::vector<Vec3f> pts(3000), queries(5000);  // > 4096: the Z-ordered query path
  for (auto& p : pts) p = Vec3f(rng.uniformf(), rng.uniformf(), rng.uniformf() * 0.1f);
  for (auto& q : queries) q = Vec3f(rng.uniformf() * 1.2f - 0.1f, rng.uniformf(), rng.uniformf() * 0.3f);
  PointKdTree tree(pts);
  std::vector<float> d(queries.size());
  std::vector<int32_t> idx(queries.size());
  tree.nearest(queries.data(), queries.size(), d.data(), idx.data());
  for (size_t i = 0; i < queries.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    size_t best_j = 0;
    for (size_t j = 0; j < pts.size(); ++j) {
      const double dd = (pts[j].cast<double>() - queries[i].cast<double>()).norm();
      if (dd < best) {
        best = dd;
        best_j = j;
      }
    }
    EXPECT_NEAR(d[i], best, 1e-6);
    EXPECT_NEAR((pts[idx[i]].cast<double>() - queries[i].cast<double>()).norm(), best, 1e-6) << best_j;
  }
  PointKdTree empty(std::vector<Vec3f>{});
  float de;
  int32_t ie;
  empty.nearest(queries.data(), 1, &de, &ie);
  EXPECT_EQ(ie, -1);
  EXPECT_TRUE(std::isinf(de));
}

TEST(EvalReconMetrics, ParallelPlanesGiveTheGap) {
  const float gap = 0.02f;
  const TriangleMesh gt = plane_grid(1, 1, 0, 10), rec = plane_grid(1, 1, gap, 7);
  auto sg = sample_surface(gt, 100000, 1), sr = sample_surface(rec, 100000, 2);
  ASSERT_TRUE(sg.ok() && sr.ok());
  ReconMetricsOptions opt;
  opt.completion_ratio_thresholds_m = {0.01, 0.0199, 0.0201, 0.03, 0.05};
  opt.fscore_threshold_m = 0.05;
  const ReconMetrics p2m = point_to_mesh_metrics(*sr, rec, *sg, gt, opt);
  EXPECT_NEAR(p2m.accuracy_m, gap, 1e-6);
  EXPECT_NEAR(p2m.completion_m, gap, 1e-6);
  EXPECT_NEAR(p2m.chamfer_l1_m, gap, 1e-6);
  ASSERT_EQ(p2m.completion_ratio.size(), 5u);
  EXPECT_EQ(p2m.completion_ratio[0].second, 0.0);
  EXPECT_EQ(p2m.completion_ratio[1].second, 0.0);  // switches exactly at the gap
  EXPECT_EQ(p2m.completion_ratio[2].second, 1.0);
  EXPECT_EQ(p2m.completion_ratio[3].second, 1.0);
  EXPECT_EQ(p2m.fscore, 1.0);
  // Sample-to-sample adds the in-plane sampling floor (~0.5 / sqrt(N) = 1.6 mm).
  const ReconMetrics s2s = sample_to_sample_metrics(*sr, *sg, opt);
  EXPECT_GE(s2s.accuracy_m, gap - 1e-6);
  EXPECT_NEAR(s2s.accuracy_m, gap, 1e-3);
  EXPECT_NEAR(s2s.completion_m, gap, 1e-3);
  EXPECT_EQ(s2s.completion_ratio[0].second, 0.0);
  EXPECT_EQ(s2s.completion_ratio[3].second, 1.0);
  EXPECT_EQ(s2s.precision, 1.0);
}

TEST(EvalReconMetrics, ConcentricSpheres) {
  const TriangleMesh gt = uv_sphere(1.0f, 120, 240), rec = uv_sphere(1.05f, 120, 240);
  auto sg = sample_surface(gt, 100000, 1), sr = sample_surface(rec, 100000, 2);
  ASSERT_TRUE(sg.ok() && sr.ok());
  ReconMetricsOptions opt;
  opt.completion_ratio_thresholds_m = {0.03, 0.06};
  const ReconMetrics p2m = point_to_mesh_metrics(*sr, rec, *sg, gt, opt);
  // Tessellation moves each sphere inward by at most r (1 - cos(pi / 120)) = 0.35 mm.
  EXPECT_NEAR(p2m.accuracy_m, 0.05, 1e-3);
  EXPECT_NEAR(p2m.completion_m, 0.05, 1e-3);
  EXPECT_EQ(p2m.completion_ratio[0].second, 0.0);
  EXPECT_EQ(p2m.completion_ratio[1].second, 1.0);
  const ReconMetrics s2s = sample_to_sample_metrics(*sr, *sg, opt);
  EXPECT_NEAR(s2s.accuracy_m, 0.05, 2e-3);
  EXPECT_NEAR(s2s.completion_m, 0.05, 2e-3);
}

TEST(EvalReconMetrics, SameMeshSameSeedIsExactlyZero) {
  const TriangleMesh m = uv_sphere(0.5f, 30, 60);
  auto a = sample_surface(m, 20000, 9), b = sample_surface(m, 20000, 9);
  ASSERT_TRUE(a.ok() && b.ok());
  const ReconMetrics s = sample_to_sample_metrics(*a, *b, {});
  EXPECT_EQ(s.accuracy_m, 0.0);
  EXPECT_EQ(s.completion_m, 0.0);
  EXPECT_EQ(s.completion_ratio[0].second, 1.0);
  // Point-to-mesh is ~0 for any sampling of a perfect mesh.
  auto c = sample_surface(m, 20000, 10);
  const ReconMetrics p = point_to_mesh_metrics(*c, m, *a, m, {});
  EXPECT_LT(p.accuracy_m, 1e-6);
  EXPECT_LT(p.completion_m, 1e-6);
}

TEST(EvalIcp, RecoversAKnownSmallMotion) {
  const TriangleMesh room = box(Vec3f(0, 0, 0), Vec3f(3.0f, 2.0f, 1.4f), 20);
  auto target = sample_surface(room, 20000, 5);
  ASSERT_TRUE(target.ok());
  Eigen::Matrix<double, 6, 1> tw;
  tw << 0.02, -0.015, 0.01, 0.01, -0.02, 0.015;  // ~1.6 deg, ~2.7 cm
  const SE3d moved_from_target = se3_exp(tw);
  std::vector<Vec3f> source;
  for (const Vec3f& p : *target) source.push_back((moved_from_target * p.cast<double>()).cast<float>());
  IcpOptions opt;
  opt.max_iterations = 100;
  const IcpResult r = icp_point_to_point(source, *target, opt);
  const SE3d residual = r.target_from_source * moved_from_target;
  EXPECT_LT(residual.translation().norm(), 1e-4);
  EXPECT_LT(rotation_angle(residual.linear()), 1e-4);
  EXPECT_NEAR(r.fitness, 1.0, 1e-9);
  EXPECT_LT(r.inlier_rmse_m, 1e-4);
  // Identity input: converged at once, identity out.
  const IcpResult same = icp_point_to_point(*target, *target, {});
  EXPECT_LT(se3_log(same.target_from_source).norm(), 1e-9);
}

}  // namespace
}  // namespace unislam::eval
