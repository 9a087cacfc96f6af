// Mesh processing steps the protocols need: input checks, subdivision to a maximum edge length
// (Neural-RGBD / Co-SLAM culling pre-step, trimesh.remeshing.subdivide_to_size) and the oriented
// bounding box of the Depth L1 pose sampling (CGAL, kept inside mesh_ops.cpp).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/se3.h"
#include "core/status.h"

namespace unislam::eval {

// Reads a PLY and checks it is usable for evaluation (faces present, finite vertices, indices in
// range); the message names the file.
Result<TriangleMesh> read_eval_mesh(const std::string& path);
// Same checks on a mesh in memory; `what` names it in the message.
Status check_eval_mesh(const TriangleMesh& mesh, const std::string& what);

// Splits every face with an edge longer than max_edge_m into four (edge midpoints shared
// between split neighbours), repeated up to max_iterations times; colours are interpolated.
TriangleMesh subdivide_to_size(const TriangleMesh& mesh, double max_edge_m, int max_iterations = 10);

struct OrientedBox {
  Mat3d world_from_box = Mat3d::Identity();  // columns: box axes, extents ascending (right-handed)
  Vec3d center_world = Vec3d::Zero();
  Vec3d extents_m = Vec3d::Zero();           // full side lengths, ascending
};
// Near-optimal oriented bounding box (CGAL::oriented_bounding_box, seeded). Needs >= 4 points
// not all coplanar-degenerate; else an error.
Result<OrientedBox> oriented_bounding_box(const std::vector<Vec3f>& points, uint64_t seed);

}  // namespace unislam::eval
