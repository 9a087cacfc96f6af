// Marching cubes on analytic signed distance functions: surface position, watertightness,
// topology (Euler characteristic), orientation, and near-surface blocks == dense evaluation.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "slam/mesh/marching_cubes.h"

namespace unislam {
namespace {

SdfBatchFn sphere(const Vec3f& c, float r) {
  return [=](const float* xyz, size_t n, float* out) {
    for (size_t i = 0; i < n; ++i) out[i] = (Vec3f(xyz + 3 * i) - c).norm() - r;
  };
}

SdfBatchFn torus(float big_r, float small_r) {
  return [=](const float* xyz, size_t n, float* out) {
    for (size_t i = 0; i < n; ++i) {
      const Vec3f p(xyz + 3 * i);
      const float q = std::sqrt(p.x() * p.x() + p.y() * p.y()) - big_r;
      out[i] = std::sqrt(q * q + p.z() * p.z()) - small_r;
    }
  };
}

// Every undirected edge is used by exactly two faces, once in each direction (closed, oriented).
void expect_closed_oriented(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) directed[{f[k], f[(k + 1) % 3]}]++;
  int bad = 0;
  for (const auto& [e, n] : directed) {
    auto it = directed.find({e.second, e.first});
    if (n != 1 || it == directed.end() || it->second != 1) ++bad;
  }
  EXPECT_EQ(bad, 0);
}

int euler_characteristic(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> edges;
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) edges[{std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3])}]++;
  return static_cast<int>(m.vertices.size()) - static_cast<int>(edges.size()) + static_cast<int>(m.faces.size());
}

TEST(MarchingCubes, TableHasEmptyExtremesAndComplementaryCounts) {
  const auto* t = marching_cubes_table();
  EXPECT_EQ(t[0][0], -1);
  EXPECT_EQ(t[255][0], -1);
  int max_tris = 0;
  for (int m = 1; m < 255; ++m) {
    int n = 0;
    while (t[m][n] >= 0) ++n;
    EXPECT_GT(n, 0) << m;
    EXPECT_EQ(n % 3, 0) << m;
    max_tris = std::max(max_tris, n / 3);
  }
  EXPECT_LE(max_tris, 10);
}

TEST(MarchingCubes, SphereIsClosedOrientedGenusZeroOnTheSurface) {
  const float r = 0.3f;
  MarchingCubesOptions opt;
  opt.voxel_m = 0.02;
  const TriangleMesh m = marching_cubes(Vec3d(-0.5, -0.45, -0.4), Vec3d(0.5, 0.5, 0.5),
                                        sphere(Vec3f::Zero(), r), nullptr, opt);
  ASSERT_GT(m.faces.size(), 100u);
  EXPECT_EQ(m.Check().message(), "");
  expect_closed_oriented(m);
  EXPECT_EQ(euler_characteristic(m), 2);
  // Linear interpolation error of a sphere is O(h^2 / r).
  for (const auto& v : m.vertices) EXPECT_NEAR(v.norm(), r, 0.1 * opt.voxel_m);
  // Normals point outwards (towards increasing SDF).
  int outward = 0;
  for (const auto& f : m.faces) {
    const Vec3f n = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]);
    outward += n.dot(m.vertices[f[0]] + m.vertices[f[1]] + m.vertices[f[2]]) > 0;
  }
  EXPECT_EQ(outward, static_cast<int>(m.faces.size()));
  EXPECT_NEAR(m.area(), 4 * M_PI * r * r, 0.02 * 4 * M_PI * r * r);
}

TEST(MarchingCubes, TorusHasEulerCharacteristicZero) {
  MarchingCubesOptions opt;
  opt.voxel_m = 0.015;
  const TriangleMesh m =
      marching_cubes(Vec3d(-0.5, -0.5, -0.2), Vec3d(0.5, 0.5, 0.2), torus(0.3f, 0.1f), nullptr, opt);
  expect_closed_oriented(m);
  EXPECT_EQ(euler_characteristic(m), 0);
}

TEST(MarchingCubes, NearSurfaceBlocksGiveTheDenseResultWithFewerQueries) {
  MarchingCubesOptions sparse;
  sparse.voxel_m = 0.02;
  sparse.block_cells = 4;
  MarchingCubesOptions dense = sparse;
  dense.block_cells = 1000;  // one block: everything evaluated
  MarchingCubesStats ss, ds;
  const auto f = sphere(Vec3f(0.05f, -0.02f, 0.01f), 0.25f);
  const TriangleMesh a = marching_cubes(Vec3d(-1, -1, -1), Vec3d(1, 1, 1), f, nullptr, sparse, &ss);
  const TriangleMesh b = marching_cubes(Vec3d(-1, -1, -1), Vec3d(1, 1, 1), f, nullptr, dense, &ds);
  ASSERT_EQ(a.faces.size(), b.faces.size());
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  for (size_t i = 0; i < a.vertices.size(); ++i) EXPECT_LT((a.vertices[i] - b.vertices[i]).norm(), 1e-6f);
  EXPECT_LT(ss.coarse_queries + ss.dense_queries, ds.coarse_queries + ds.dense_queries / 2);
  EXPECT_LT(ss.active_blocks, ss.total_blocks);
}

TEST(MarchingCubes, ThinCylinderSmallerThanABlockIsFound) {
  // A 1.5 cm radius vertical rod (a table leg) inside 3-cell blocks of 1 cm voxels.
  const float radius = 0.015f;
  SdfBatchFn rod = [&](const float* xyz, size_t n, float* out) {
    for (size_t i = 0; i < n; ++i) {
      const Vec3f p(xyz + 3 * i);
      const float radial = std::hypot(p.x() - 0.013f, p.y() + 0.007f) - radius;
      out[i] = std::max(radial, std::abs(p.z()) - 0.2f);
    }
  };
  MarchingCubesOptions opt;
  opt.voxel_m = 0.01;
  const TriangleMesh m = marching_cubes(Vec3d(-0.2, -0.2, -0.3), Vec3d(0.2, 0.2, 0.3), rod, nullptr, opt);
  ASSERT_GT(m.faces.size(), 50u);
  expect_closed_oriented(m);
  EXPECT_EQ(euler_characteristic(m), 2);
}

TEST(MarchingCubes, ColoursComeFromTheColourFunction) {
  ColorBatchFn col = [](const float* xyz, size_t n, float* rgb) {
    for (size_t i = 0; i < n; ++i) {
      rgb[3 * i] = xyz[3 * i] > 0 ? 1.0f : 0.0f;
      rgb[3 * i + 1] = 0.5f;
      rgb[3 * i + 2] = 2.0f;  // clamped to 1
    }
  };
  MarchingCubesOptions opt;
  opt.voxel_m = 0.05;
  const TriangleMesh m = marching_cubes(Vec3d(-0.5, -0.5, -0.5), Vec3d(0.5, 0.5, 0.5), sphere(Vec3f::Zero(), 0.3f), &col, opt);
  ASSERT_TRUE(m.has_colors());
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    EXPECT_EQ(m.colors[i][0], m.vertices[i].x() > 0 ? 255 : 0);
    EXPECT_EQ(m.colors[i][1], 128);
    EXPECT_EQ(m.colors[i][2], 255);
  }
}

TEST(MarchingCubes, NonFiniteValuesAreSkippedNotPropagated) {
  SdfBatchFn f = [](const float* xyz, size_t n, float* out) {
    for (size_t i = 0; i < n; ++i) {
      const Vec3f p(xyz + 3 * i);
      out[i] = p.x() > 0.2f ? std::numeric_limits<float>::quiet_NaN() : p.norm() - 0.3f;
    }
  };
  MarchingCubesOptions opt;
  opt.voxel_m = 0.05;
  const TriangleMesh m = marching_cubes(Vec3d(-0.5, -0.5, -0.5), Vec3d(0.5, 0.5, 0.5), f, nullptr, opt);
  EXPECT_EQ(m.Check().message(), "");
  for (const auto& v : m.vertices) EXPECT_TRUE(v.allFinite());
}

}  // namespace
}  // namespace unislam
