// Depth L1: zero for a mesh against itself, the shift for a fronto-parallel shifted copy, the
// two pixel-mask variants on a mesh with a hole, seeded view sampling inside the oriented
// bounding box (CGAL) and pose files that round-trip.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "core/trajectory.h"
#include "eval/depth_l1.h"
#include "eval/mesh_ops.h"
#include "tests/eval/fixtures.h"
#include "tests/support/temp_dir.h"

namespace unislam::eval {
namespace {

// Cameras at height h looking straight down (-z world) at the floor z = 0.
std::vector<SE3d> downward_views(int n) {
  std::vector<SE3d> v;
  for (int i = 0; i < n; ++i) {
    SE3d p = SE3d::Identity();
    p.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // x right, y = -world y, z = -world z
    p.translation() = Vec3d(0.2 * i, 0.1 * i, 1.0 + 0.1 * i);
    v.push_back(p);
  }
  return v;
}

DepthL1Options small_options() {
  DepthL1Options o;
  o.width = o.height = 60;
  o.focal_px = 36;
  o.principal_px = 29.5;
  o.views = 20;
  return o;
}

TEST(EvalDepthL1, MeshAgainstItselfIsZero) {
  const TriangleMesh room = testing::box(Vec3f(0, 0, 0), Vec3f(4, 3, 2.5f), 8);
  DepthL1Options o = small_options();
  o.origin_shift_m = Vec3d::Zero();
  auto views = sample_depth_l1_views(room, o, 3);
  ASSERT_TRUE(views.ok()) << views.status().message();
  for (auto variant : {DepthL1Variant::kAllPixels, DepthL1Variant::kGtValid}) {
    o.variant = variant;
    auto r = depth_l1(room, room, *views, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->depth_l1_m, 0.0);
    EXPECT_EQ(r->views_used, 20u);
  }
}

TEST(EvalDepthL1, FrontoParallelShiftIsTheShift) {
  const TriangleMesh floor = testing::plane_grid(20, 20, 0.0f, 4, -10, -10);
  const TriangleMesh shifted = testing::plane_grid(20, 20, 0.05f, 4, -10, -10);
  DepthL1Options o = small_options();
  for (auto variant : {DepthL1Variant::kAllPixels, DepthL1Variant::kGtValid}) {
    o.variant = variant;
    auto r = depth_l1(floor, shifted, downward_views(5), o);
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r->depth_l1_m, 0.05, 1e-5);
    EXPECT_NEAR(r->per_view_m.std, 0.0, 1e-5);
  }
}

TEST(EvalDepthL1, VariantsDifferOnMissingGeometry) {
  // GT: the floor only under x < 0 (from -10); the reconstruction covers everything at z = 0.
  // From a camera at height 1 over x = 0, the left half of the image sees GT, the right half
  // sees nothing in GT (depth 0) but the reconstruction at depth 1.
  const TriangleMesh gt = testing::plane_grid(10, 20, 0.0f, 4, -10, -10);
  const TriangleMesh rec = testing::plane_grid(20, 20, 0.0f, 4, -10, -10);
  DepthL1Options o = small_options();
  SE3d p = downward_views(1)[0];
  o.variant = DepthL1Variant::kAllPixels;
  auto all = depth_l1(gt, rec, {p}, o);
  o.variant = DepthL1Variant::kGtValid;
  auto valid = depth_l1(gt, rec, {p}, o);
  ASSERT_TRUE(all.ok() && valid.ok());
  EXPECT_EQ(valid->depth_l1_m, 0.0);
  // Pixels with u > cx (x > 0) miss the GT: 30 of 60 columns, each |0 - 1|.
  EXPECT_NEAR(all->depth_l1_m, 0.5, 1e-6);
  // A view that sees no GT at all is skipped by gt-valid; with no usable view it is an error.
  SE3d away = p;
  away.translation() = Vec3d(8, 0, 1);
  EXPECT_FALSE(depth_l1(gt, rec, {away}, o).ok());
}

TEST(EvalDepthL1, ViewsAreSeededAndInsideTheScaledBox) {
  const Vec3f lo(1, 2, 0), hi(5, 4, 3);  // extents 4, 2, 3 -> sorted 2 (y), 3 (z), 4 (x)
  const TriangleMesh room = testing::box(lo, hi, 4);
  DepthL1Options o = small_options();
  o.views = 200;
  o.origin_shift_m = Vec3d(0, 0, 0.4);
  auto a = sample_depth_l1_views(room, o, 5), b = sample_depth_l1_views(room, o, 5), c = sample_depth_l1_views(room, o, 6);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  ASSERT_EQ(a->size(), 200u);
  for (size_t i = 0; i < a->size(); ++i) EXPECT_TRUE((*a)[i].isApprox((*b)[i], 0));
  EXPECT_FALSE((*a)[0].isApprox((*c)[0], 1e-6));
  // Scaled extents: y 2 * 0.3, z 3 * 0.7, x 4 * 0.7 around the centre (3, 3, 1.5) + 0.4 z.
  const Vec3d centre(3, 3, 1.9), half(0.5 * 2.8, 0.5 * 0.6, 0.5 * 2.1);
  for (const SE3d& v : *a) {
    const Vec3d d = (v.translation() - centre).cwiseAbs();
    EXPECT_LE(d.x(), half.x() + 1e-3);
    EXPECT_LE(d.y(), half.y() + 1e-3);
    EXPECT_LE(d.z(), half.z() + 1e-3);
    EXPECT_LT((v.linear().transpose() * v.linear() - Mat3d::Identity()).norm(), 1e-9);
    EXPECT_NEAR(v.linear().determinant(), 1.0, 1e-9);
    // x is perpendicular to the up hint (0, 0, -1).
    EXPECT_NEAR(v.linear().col(0).z(), 0.0, 1e-9);
  }
}

TEST(EvalDepthL1, UnseenPointsRejectViews) {
  const TriangleMesh room = testing::box(Vec3f(0, 0, 0), Vec3f(4, 3, 2.5f), 4);
  DepthL1Options o = small_options();
  o.origin_shift_m = Vec3d::Zero();
  const std::vector<Vec3f> unseen = {{2.0f, 1.5f, 0.05f}};
  auto views = sample_depth_l1_views(room, o, 8, unseen);
  ASSERT_TRUE(views.ok());
  const PinholeCamera k = o.camera();
  for (const SE3d& v : *views) {
    const Vec3d pc = v.inverse() * unseen[0].cast<double>();
    const bool inside = pc.z() > 0 && std::abs(k.fx * pc.x() / pc.z() + k.cx - 29.5) <= 29.5 &&
                        std::abs(k.fy * pc.y() / pc.z() + k.cy - 29.5) <= 29.5;
    EXPECT_FALSE(inside);
  }
}

TEST(EvalDepthL1, PosesFileRoundTrip) {
  const TriangleMesh room = testing::box(Vec3f(0, 0, 0), Vec3f(4, 3, 2.5f), 8);
  TriangleMesh moved = room;
  SE3d t = SE3d::Identity();
  t.translation() = Vec3d(0.02, 0, 0.01);
  moved.transform(t);
  DepthL1Options o = small_options();
  o.origin_shift_m = Vec3d::Zero();
  auto views = sample_depth_l1_views(room, o, 2);
  ASSERT_TRUE(views.ok());
  Trajectory traj;
  for (size_t i = 0; i < views->size(); ++i) traj.push_back(i, (*views)[i]);
  const test::TempDir tmp;
  const std::string path = tmp.file("poses.txt");
  ASSERT_TRUE(write_trajectory(path, traj, TrajectoryFormat::kReplica).ok());
  auto back = read_trajectory(path, TrajectoryFormat::kReplica);
  ASSERT_TRUE(back.ok());
  auto a = depth_l1(room, moved, *views, o), b = depth_l1(room, moved, back->world_from_cam, o);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_GT(a->depth_l1_m, 0.001);
  EXPECT_NEAR(a->depth_l1_m, b->depth_l1_m, 1e-6);
}

TEST(EvalObb, RotatedBoxExtentsAscending) {
  TriangleMesh m = testing::box(Vec3f(-2, -0.5f, -1), Vec3f(2, 0.5f, 1), 2);  // 4 x 1 x 2
  SE3d r = SE3d::Identity();
  r.linear() = so3_exp(Vec3d(0.3, -0.5, 0.8));
  r.translation() = Vec3d(1, 2, 3);
  m.transform(r);
  auto box = oriented_bounding_box(m.vertices, 1);
  ASSERT_TRUE(box.ok());
  EXPECT_NEAR(box->extents_m[0], 1.0, 1e-3);
  EXPECT_NEAR(box->extents_m[1], 2.0, 1e-3);
  EXPECT_NEAR(box->extents_m[2], 4.0, 1e-3);
  EXPECT_LT((box->center_world - Vec3d(1, 2, 3)).norm(), 1e-3);
  EXPECT_NEAR(std::abs(box->world_from_box.col(2).dot(r.linear().col(0))), 1.0, 1e-3);  // long axis
  EXPECT_NEAR(box->world_from_box.determinant(), 1.0, 1e-9);
  EXPECT_FALSE(oriented_bounding_box({Vec3f(0, 0, 0), Vec3f(1, 0, 0)}, 1).ok());
}

}  // namespace
}  // namespace unislam::eval
