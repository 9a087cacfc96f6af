// Embree-backed ray casting against a triangle mesh (Embree hidden behind a pImpl).
// Double-sided (Embree triangles have no back-face culling by default), thread-safe queries.
// Camera rays use direction ((u - cx)/fx, (v - cy)/fy, 1) in the camera frame, so the ray
// parameter t equals z-depth (docs/evaluation.md, Conventions).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/mesh.h"
#include "core/se3.h"

namespace unislam {

struct Ray {
  Vec3f origin = Vec3f::Zero();
  Vec3f direction = Vec3f::UnitZ();  // need not be unit length; t is in its units
  float t_near = 0.0f;
  float t_far = std::numeric_limits<float>::infinity();
};

struct RayHit {
  float t = 0.0f;          // ray parameter of the hit (0 on a miss)
  float distance = 0.0f;   // metric distance origin -> hit, t * |direction|
  int32_t prim_id = -1;    // face index, -1 on a miss
  float u = 0.0f, v = 0.0f;  // barycentrics: hit = (1-u-v) v0 + u v1 + v v2
  bool hit() const { return prim_id >= 0; }
};

struct CameraRenderOptions {
  float near_m = 0.01f;   // docs/evaluation.md: near 0.01 m, far 10 m
  float far_m = 10.0f;
  // 0 = OpenCV pixel centres (pixel j at u = j); 0.5 = pyrender's (pixel j at u = j + 0.5).
  float pixel_offset = 0.0f;
  bool want_prim_id = false;
  bool want_barycentrics = false;
  bool want_distance = false;
};

struct CameraRender {
  DepthImage depth_m;          // z-depth, 0 where nothing was hit within [near, far]
  Image<int32_t> prim_id;      // when asked: face id, -1 on a miss
  ImageF barycentrics;         // when asked: 2 channels (u, v)
  ImageF distance_m;           // when asked: metric hit distance, 0 on a miss
};

struct ClosestPoint {
  Vec3f point = Vec3f::Zero();
  float distance = std::numeric_limits<float>::infinity();
  int32_t prim_id = -1;
};

class RayCaster {
 public:
  // Builds the BVH. The mesh must pass TriangleMesh::Check() (a contract).
  explicit RayCaster(const TriangleMesh& mesh);
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // Casts arbitrary rays (in parallel over the batch).
  void cast(const Ray* rays, size_t n, RayHit* hits) const;
  std::vector<RayHit> cast(const std::vector<Ray>& rays) const;
  // Casts one pinhole camera's rays through every pixel with 16-wide Embree packets (4x4 tiles).
  // Distortion, when present, is removed per pixel before casting.
  CameraRender render(const PinholeCamera& cam, const SE3d& world_from_cam,
                      const CameraRenderOptions& opt = {}) const;
  // Closest point on the mesh to p within max_distance (Embree point query).
  ClosestPoint closest_point(const Vec3f& p, float max_distance = std::numeric_limits<float>::infinity()) const;
  size_t face_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Exact closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5);
// zero-area triangles are treated as the union of their edges (always a finite answer).
Vec3f closest_point_on_triangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c);

}  // namespace unislam
