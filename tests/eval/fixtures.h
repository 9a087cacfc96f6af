// Small procedural meshes for the eval tests (generated in memory, no files committed).
#pragma once

#include <cmath>

#include "core/mesh.h"
#include "core/rng.h"

namespace unislam::eval::testing {

// A size_x x size_y rectangle at height z, n x n quads, normal +z.
inline TriangleMesh plane_grid(float size_x, float size_y, float z, int n, float x0 = 0, float y0 = 0) {
  TriangleMesh m;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) m.vertices.emplace_back(x0 + size_x * j / n, y0 + size_y * i / n, z);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = a + 1, c = a + n + 1, d = c + 1;
      m.faces.push_back({a, b, d});
      m.faces.push_back({a, d, c});
    }
  return m;
}

// UV sphere of radius r around c.
inline TriangleMesh uv_sphere(float r, int rings, int segments, const Vec3f& c = Vec3f::Zero()) {
  TriangleMesh m;
  for (int i = 0; i <= rings; ++i) {
    const double th = M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * M_PI * j / segments;
      m.vertices.push_back(c + r * Vec3f(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
    }
  }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const int a = i * segments + j, b = i * segments + (j + 1) % segments;
      const int c2 = a + segments, d = b + segments;
      if (i > 0) m.faces.push_back({a, b, d});
      if (i < rings - 1) m.faces.push_back({a, d, c2});
    }
  return m;
}

// Closed axis-aligned box [lo, hi] made of 6 grids (vertices duplicated along edges).
inline TriangleMesh box(const Vec3f& lo, const Vec3f& hi, int n) {
  TriangleMesh out;
  const Vec3f e = hi - lo;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      TriangleMesh g = plane_grid(1.0f, 1.0f, 0.0f, n);
      for (auto& v : g.vertices) {
        Vec3f p;
        p[axis] = side ? hi[axis] : lo[axis];
        p[(axis + 1) % 3] = lo[(axis + 1) % 3] + v.x() * e[(axis + 1) % 3];
        p[(axis + 2) % 3] = lo[(axis + 2) % 3] + v.y() * e[(axis + 2) % 3];
        v = p;
      }
      out.append(g);
    }
  return out;
}

}  // namespace unislam::eval::testing
