// Mesh checks, subdivision (plain C++) and the CGAL oriented bounding box: the only translation
// unit that includes CGAL, so its compile time is paid once.
#define CGAL_EIGEN3_ENABLED 1
#include "eval/mesh_ops.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/optimal_bounding_box.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>

namespace unislam::eval {

Status check_eval_mesh(const TriangleMesh& mesh, const std::string& what) {
  if (mesh.vertices.empty() || mesh.faces.empty())
    return Status::Error(what + ": the mesh is empty (" + std::to_string(mesh.vertices.size()) + " vertices, " +
                         std::to_string(mesh.faces.size()) + " faces); expected a triangle mesh");
  const std::string problem = mesh.Check().message();
  if (!problem.empty()) return Status::Error(what + ": " + problem);
  return Status::Ok();
}

Result<TriangleMesh> read_eval_mesh(const std::string& path) {
  auto mesh = read_ply(path);
  if (!mesh.ok()) return mesh.status();
  const Status st = check_eval_mesh(*mesh, path);
  if (!st.ok()) return st;
  return mesh;
}

TriangleMesh subdivide_to_size(const TriangleMesh& mesh, double max_edge_m, int max_iterations) {
  TriangleMesh out;
  out.vertices = mesh.vertices;
  out.colors = mesh.has_colors() ? mesh.colors : std::vector<std::array<uint8_t, 3>>{};
  const bool colors = !out.colors.empty();
  std::vector<std::array<int32_t, 3>> pending = mesh.faces;
  const float max_sq = static_cast<float>(max_edge_m * max_edge_m);
  for (int it = 0; it <= max_iterations && !pending.empty(); ++it) {
    std::vector<std::array<int32_t, 3>> next;
    std::map<std::pair<int32_t, int32_t>, int32_t> midpoint;
    auto mid = [&](int32_t a, int32_t b) {
      const auto key = std::minmax(a, b);
      auto found = midpoint.find(key);
      if (found != midpoint.end()) return found->second;
      const int32_t id = static_cast<int32_t>(out.vertices.size());
      const Vec3f p = 0.5f * (out.vertices[a] + out.vertices[b]);
      out.vertices.push_back(p);
      if (colors) {
        std::array<uint8_t, 3> c;
        for (int k = 0; k < 3; ++k) c[k] = static_cast<uint8_t>((out.colors[a][k] + out.colors[b][k] + 1) / 2);
        out.colors.push_back(c);
      }
      midpoint.emplace(key, id);
      return id;
    };
    for (const auto& f : pending) {
      const Vec3f &a = out.vertices[f[0]], &b = out.vertices[f[1]], &c = out.vertices[f[2]];
      const bool too_long = (a - b).squaredNorm() > max_sq || (b - c).squaredNorm() > max_sq ||
                            (c - a).squaredNorm() > max_sq;
      if (!too_long || it == max_iterations) {
        out.faces.push_back(f);
        continue;
      }
      const int32_t ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({ab, f[1], bc});
      next.push_back({ca, bc, f[2]});
      next.push_back({ab, bc, ca});
    }
    pending = std::move(next);
  }
  for (const auto& f : pending) out.faces.push_back(f);
  return out;
}

Result<OrientedBox> oriented_bounding_box(const std::vector<Vec3f>& points, uint64_t seed) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  if (points.size() < 4) return Status::Error("oriented bounding box needs at least 4 points");
  std::vector<K::Point_3> pts;
  pts.reserve(points.size());
  for (const Vec3f& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  // The transformation that rotates the box to be axis-aligned (box_from_world, rotation only).
  K::Aff_transformation_3 box_from_world;
  CGAL::oriented_bounding_box(pts, box_from_world,
                              CGAL::parameters::random_seed(static_cast<unsigned int>(seed & 0xffffffffu)));
  Mat3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = CGAL::to_double(box_from_world.m(i, j));
  if (!r.allFinite()) return Status::Error("oriented bounding box failed (degenerate point set)");
  Vec3d lo = Vec3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vec3f& p : points) {
    const Vec3d q = r * p.cast<double>();
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Vec3d ext = hi - lo, center_box = 0.5 * (lo + hi);
  std::array<int, 3> order{0, 1, 2};
  std::sort(order.begin(), order.end(), [&](int a, int b) { return ext[a] < ext[b]; });
  OrientedBox box;
  const Mat3d world_from_box_unsorted = r.transpose();  // r is a rotation: its inverse is r^T
  for (int k = 0; k < 3; ++k) {
    box.world_from_box.col(k) = world_from_box_unsorted.col(order[k]);
    box.extents_m[k] = ext[order[k]];
  }
  if (box.world_from_box.determinant() < 0) box.world_from_box.col(2) *= -1.0;
  box.center_world = world_from_box_unsorted * center_box;
  return box;
}

}  // namespace unislam::eval
