// Builds coloured triangle meshes from primitives (boxes, cylinders, spheres, surfaces of
// revolution), subdivided so that no triangle edge exceeds `max_edge_m`, each face tagged with a
// material so that renders can shade hit points with the exact procedural texture.
#pragma once

#include <cstdint>
#include <vector>

#include "core/mesh.h"
#include "core/se3.h"
#include "datasets/synth/texture.h"

namespace unislam::synth {

class MeshBuilder {
 public:
  explicit MeshBuilder(double max_edge_m);

  // Adds a material and returns its id for the add_* calls.
  uint16_t add_material(const Material& m);

  // A parallelogram p0 + a e1 + b e2 (a, b in [0,1]) gridded finely; its normal is e1 x e2.
  void add_quad(const Vec3d& p0, const Vec3d& e1, const Vec3d& e2, uint16_t mat);
  // A box of half-extents `half` centred at the origin of `world_from_box`; normals outward,
  // or inward when `inward` (a room seen from inside).
  void add_box(const SE3d& world_from_box, const Vec3d& half, uint16_t mat, bool inward = false);
  // Axis-aligned convenience: box spanning [lo, hi].
  void add_aabb(const Vec3d& lo, const Vec3d& hi, uint16_t mat);
  // A closed cylinder of `radius` from a to b (side plus two caps), normals outward.
  void add_cylinder(const Vec3d& a, const Vec3d& b, double radius, uint16_t mat, bool caps = true);
  // A disk of `radius` centred at c with normal n.
  void add_disk(const Vec3d& c, const Vec3d& n, double radius, uint16_t mat);
  void add_sphere(const Vec3d& c, double radius, uint16_t mat);
  // Surface of revolution about the vertical line through `base`: profile points (z, r) relative
  // to base, in order along the surface (may go up the outside and back down the inside).
  // Caps close the first and last profile points with disks when their radius is > 0.
  void add_revolution(const Vec3d& base, const std::vector<Eigen::Vector2d>& profile_zr, uint16_t mat);

  // Finishes: vertex colours from the procedural textures at each vertex.
  TriangleMesh mesh() const;
  const std::vector<uint16_t>& face_material() const { return face_material_; }
  const std::vector<Material>& materials() const { return materials_; }
  double max_edge() const { return max_edge_; }

 private:
  int32_t add_vertex(const Vec3d& p, uint16_t mat);
  void add_face(int32_t a, int32_t b, int32_t c, uint16_t mat);
  // Number of segments so that a length is split into pieces <= the grid step.
  int segments(double length, int min_segments = 1) const;

  double max_edge_;
  double step_;  // grid step: quads of side step_ have diagonals <= max_edge_
  std::vector<Vec3f> vertices_;
  std::vector<uint16_t> vertex_material_;
  std::vector<std::array<int32_t, 3>> faces_;
  std::vector<uint16_t> face_material_;
  std::vector<Material> materials_;
};

}  // namespace unislam::synth
