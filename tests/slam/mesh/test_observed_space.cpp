// The space the camera looked at (slam/mesh/observed_space.h) and marching cubes limited to it:
// analytic views (a camera facing a wall at a known depth; a box room seen from its middle,
// looking one way) against the definition, and a mesh of the room with no vertex near the wall
// behind the camera, while the whole-box mesh has that wall.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "slam/mesh/marching_cubes.h"
#include "slam/mesh/observed_space.h"

namespace unislam {
namespace {

PinholeCamera camera() {
  PinholeCamera c;
  c.width = 64;
  c.height = 48;
  c.fx = c.fy = 40;
  c.cx = 31.5;
  c.cy = 23.5;
  return c;
}

// Every `stride`-th pixel with depth depth_of(x, y) (0 = invalid).
template <class F>
std::vector<PixelDepth> pixels(const PinholeCamera& c, int stride, F depth_of) {
  std::vector<PixelDepth> out;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x)
      if ((y * c.width + x) % stride == 0) out.push_back({float(x), float(y), float(depth_of(x, y))});
  return out;
}

TEST(ObservedSpace, AViewObservesItsFrustumUpToTheDepthPlusTheMargin) {
  const PinholeCamera c = camera();
  ObservedSpace space(c, /*margin_m=*/0.1);
  space.add_view(SE3d::Identity(), pixels(c, 1, [](int, int) { return 2.0; }));
  EXPECT_TRUE(space.contains(Vec3d(0, 0, 1)));      // free space in front of the wall
  EXPECT_TRUE(space.contains(Vec3d(0, 0, 2.05)));   // within the margin behind it
  EXPECT_FALSE(space.contains(Vec3d(0, 0, 2.15)));  // beyond it
  EXPECT_FALSE(space.contains(Vec3d(0, 0, -1)));    // behind the camera
  EXPECT_FALSE(space.contains(Vec3d(3, 0, 1)));     // outside the image (u = 151.5)
  EXPECT_TRUE(space.contains(Vec3d(0.75, 0, 1)));   // inside it (u = 61.5)
}

// Behind a near surface within the view's deepest reach: the depth of the point's own cell decides.
TEST(ObservedSpace, APointBehindItsPixelsDepthIsNotObserved) {
  const PinholeCamera c = camera();
  ObservedSpace space(c, 0.1);
  space.add_view(SE3d::Identity(), pixels(c, 1, [](int x, int) { return x < 32 ? 2.0 : 4.0; }));
  EXPECT_FALSE(space.contains(Vec3d(-0.6, 0, 3)));  // u = 23.5: behind the 2 m surface
  EXPECT_TRUE(space.contains(Vec3d(-0.6, 0, 1.5)));
  EXPECT_TRUE(space.contains(Vec3d(0.6, 0, 3)));    // u = 39.5: in front of the 4 m surface
}

TEST(ObservedSpace, InvalidDepthObservesNothingAndSparsePixelsStillCover) {
  const PinholeCamera c = camera();
  ObservedSpace space(c, 0.1);
  // Left half without depth; of the right half only every 7th pixel (a keyframe's fraction).
  space.add_view(SE3d::Identity(), pixels(c, 7, [](int x, int) { return x < 32 ? 0.0 : 2.0; }));
  EXPECT_FALSE(space.contains(Vec3d(-0.4, 0, 1)));  // u = 15.5: no depth there
  EXPECT_TRUE(space.contains(Vec3d(0.4, 0, 1)));    // u = 47.5
  EXPECT_TRUE(space.contains(Vec3d(0.2, 0.2, 1.5)));
}

TEST(ObservedSpace, ViewsAreTheirPosesAndTheBatchEqualsThePointwiseAnswer) {
  const PinholeCamera c = camera();
  ObservedSpace space(c, 0.05);
  // A camera at (5, 0, 0) looking along -x: camera z = world -x, camera x = world z.
  SE3d pose = SE3d::Identity();
  pose.linear() << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  pose.translation() = Vec3d(5, 0, 0);
  space.add_view(pose, pixels(c, 3, [](int, int) { return 1.0; }));
  EXPECT_TRUE(space.contains(Vec3d(4.5, 0, 0)));
  EXPECT_FALSE(space.contains(Vec3d(3.9, 0, 0)));
  EXPECT_FALSE(space.contains(Vec3d(5.5, 0, 0)));
  std::vector<float> xyz;
  std::vector<uint8_t> expected;
  for (int k = 0; k < 20000; ++k) {
    const Vec3d p(3.5 + 0.0002 * k, std::sin(0.37 * k) * 0.6, std::cos(0.11 * k) * 0.6);
    xyz.insert(xyz.end(), {float(p.x()), float(p.y()), float(p.z())});
    expected.push_back(space.contains(p) ? 1 : 0);
  }
  std::vector<uint8_t> got(expected.size(), 7);
  space.contains(xyz.data(), expected.size(), got.data());
  EXPECT_EQ(got, expected);
  EXPECT_GT(std::count(got.begin(), got.end(), 1), 1000);  // both answers occur
  EXPECT_GT(std::count(got.begin(), got.end(), 0), 1000);
}

// A box room, |x| <= 1, |y| <= 1, -1 <= z <= 3: the distance to the nearest wall, positive inside.
float room_sdf(float x, float y, float z) { return std::min({x + 1, 1 - x, y + 1, 1 - y, z + 1, 3 - z}); }

// The z-depth of pixel (x, y) of camera() at the origin facing +z: where its ray leaves the room.
double room_depth(const PinholeCamera& c, int x, int y) {
  const double dx = (x - c.cx) / c.fx, dy = (y - c.cy) / c.fy;
  double t = 3.0;
  if (dx != 0) t = std::min(t, 1.0 / std::abs(dx));
  if (dy != 0) t = std::min(t, 1.0 / std::abs(dy));
  return t;
}

TEST(ObservedSpace, MarchingCubesWithinItMeshesNoWallTheCameraNeverSaw) {
  const PinholeCamera c = camera();
  ObservedSpace space(c, 0.06);
  space.add_view(SE3d::Identity(), pixels(c, 5, [&](int x, int y) { return room_depth(c, x, y); }));
  bool queried_outside = false;
  SdfBatchFn sdf = [&](const float* xyz, size_t n, float* out) {
    for (size_t k = 0; k < n; ++k) {
      out[k] = room_sdf(xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]);
      queried_outside |= !space.contains(Vec3d(xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]));
    }
  };
  MarchingCubesOptions opt;
  opt.voxel_m = 0.05;
  const Vec3d lo(-1.5, -1.5, -1.5), hi(1.5, 1.5, 3.5);
  const TriangleMesh whole = marching_cubes(lo, hi, sdf, nullptr, opt);
  EXPECT_TRUE(queried_outside);  // the whole box is evaluated without `within`
  auto near_back_wall = [](const TriangleMesh& m) {
    return std::count_if(m.vertices.begin(), m.vertices.end(), [](const Vec3f& v) { return v.z() < -0.9f; });
  };
  auto near_far_wall = [](const TriangleMesh& m) {
    return std::count_if(m.vertices.begin(), m.vertices.end(),
                         [](const Vec3f& v) { return std::abs(v.z() - 3) < 0.05f && std::abs(v.x()) < 0.5f; });
  };
  ASSERT_GT(near_back_wall(whole), 100);

  opt.within = [&](const float* xyz, size_t n, uint8_t* in) { space.contains(xyz, n, in); };
  queried_outside = false;
  MarchingCubesStats st;
  const TriangleMesh seen = marching_cubes(lo, hi, sdf, nullptr, opt, &st);
  EXPECT_FALSE(queried_outside);  // points outside are never evaluated
  EXPECT_GT(st.outside_queries, 0);
  EXPECT_EQ(near_back_wall(seen), 0);  // no vertex within 10 cm of the wall behind the camera
  EXPECT_GT(near_far_wall(seen), 50);  // the wall it faces is there
  for (const Vec3f& v : seen.vertices) EXPECT_TRUE(space.contains(v.cast<double>())) << v.transpose();
  EXPECT_LT(seen.vertices.size(), whole.vertices.size());
}

}  // namespace
}  // namespace unislam
