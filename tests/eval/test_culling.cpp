// Culling against a brute-force per-vertex implementation written here (one projection and,
// for the occlusion modes, one single ray per vertex and camera), on a small room with an
// occluding sphere, for every mode; plus subdivision invariants.
#include <gtest/gtest.h>

#include <cmath>

#include "core/raycaster.h"
#include "eval/culling.h"
#include "eval/mesh_ops.h"
#include "tests/eval/fixtures.h"

namespace unislam::eval {
namespace {

SE3d look_at(const Vec3d& eye, const Vec3d& target) {
  const Vec3d z = (target - eye).normalized();
  const Vec3d x = Vec3d(0, 0, -1).cross(z).normalized();
  const Vec3d y = z.cross(x);
  SE3d p = SE3d::Identity();
  p.linear() << x, y, z;
  p.translation() = eye;
  return p;
}

struct Scene {
  TriangleMesh mesh;
  CullingCameras cams;
};

Scene make_scene() {
  Scene s;
  s.mesh = testing::box(Vec3f(0, 0, 0), Vec3f(4, 3, 2.5f), 12);
  s.mesh.append(testing::uv_sphere(0.4f, 12, 24, Vec3f(2.0f, 1.5f, 1.0f)));
  // A floating panel outside the room, never seen from inside.
  s.mesh.append(testing::plane_grid(1, 1, 5.0f, 3));
  PinholeCamera& k = s.cams.camera;
  k.width = 64;
  k.height = 48;
  k.fx = k.fy = 40;
  k.cx = 31.5;
  k.cy = 23.5;
  s.cams.world_from_cam = {look_at({0.5, 0.5, 1.2}, {2.0, 1.5, 1.0}), look_at({3.5, 0.5, 1.0}, {2.0, 1.5, 1.0}),
                           look_at({0.6, 2.5, 1.5}, {4.0, 3.0, 0.0}), look_at({2.0, 0.3, 2.0}, {2.0, 3.0, 0.0}),
                           look_at({3.6, 2.6, 1.2}, {0.0, 0.0, 1.0})};
  s.cams.virtual_world_from_cam = {look_at({2.0, 2.8, 1.0}, {2.0, 1.5, 1.0}), look_at({1.0, 1.5, 2.3}, {2.5, 1.5, 0.0})};
  return s;
}

// --- brute-force oracle -------------------------------------------------------------------
Vec3d to_cam(const SE3d& pose, const Vec3f& p) { return pose.inverse() * p.cast<double>(); }

std::vector<bool> brute_force_keep(const Scene& s, const CullingOptions& opt,
                                   const std::vector<DepthImage>* sensor = nullptr) {
  const TriangleMesh& m = s.mesh;
  const PinholeCamera& k = s.cams.camera;
  const size_t n = m.vertices.size();
  std::vector<bool> frustum(n, false), observed(n, false);
  const RayCaster rc(m);
  std::vector<std::pair<SE3d, bool>> cams;  // (pose, real)
  for (size_t f = 0; f < s.cams.world_from_cam.size(); f += opt.frame_stride) cams.emplace_back(s.cams.world_from_cam[f], true);
  if (opt.mode == CullingMode::kVirtualCams)
    for (const SE3d& p : s.cams.virtual_world_from_cam) cams.emplace_back(p, false);
  for (size_t i = 0; i < n; ++i) {
    for (size_t c = 0; c < cams.size(); ++c) {
      const SE3d& pose = cams[c].first;
      const Vec3d pc = to_cam(pose, m.vertices[i]);
      if (opt.mode == CullingMode::kFrustum || opt.mode == CullingMode::kSensorDepth) {
        if (pc.z() < 1e-5) continue;
        const double u = k.fx * pc.x() / pc.z() + k.cx, v = k.fy * pc.y() / pc.z() + k.cy;
        if (!(u > 0 && u < k.width && v > 0 && v < k.height)) continue;
        if (opt.mode == CullingMode::kSensorDepth) {
          const DepthImage& d = (*sensor)[c];
          const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(std::floor(v));
          double val = 0;
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx) {
              const int x = x0 + dx, y = y0 + dy;
              const double w = (dx ? u - x0 : 1 - (u - x0)) * (dy ? v - y0 : 1 - (v - y0));
              if (x >= 0 && y >= 0 && x < k.width && y < k.height) val += w * d.at(x, y);
            }
          if (!(pc.z() <= val + 0.06)) continue;
        }
        frustum[i] = observed[i] = true;
        continue;
      }
      // occlusion / virtual-cams
      if (!(pc.z() > 0)) continue;
      const double u = k.fx * pc.x() / pc.z() + k.cx, v = k.fy * pc.y() / pc.z() + k.cy;
      if (!(u >= 0 && u <= k.width - 1 && v >= 0 && v <= k.height - 1)) continue;
      if (cams[c].second) frustum[i] = true;
      // One ray through pyrender's centre of the pixel the vertex reads.
      const int px = static_cast<int>(std::floor(u)), py = static_cast<int>(std::floor(v));
      const Vec3f d_cam(static_cast<float>((px + 0.5 - k.cx) / k.fx), static_cast<float>((py + 0.5 - k.cy) / k.fy), 1.0f);
      Ray ray;
      ray.origin = pose.translation().cast<float>();
      ray.direction = pose.linear().cast<float>() * d_cam;
      ray.t_near = 0.01f;
      ray.t_far = 10.0f;
      RayHit hit;
      rc.cast(&ray, 1, &hit);
      const double depth = hit.hit() ? hit.t : 0.0;
      if (static_cast<float>(pc.z()) < depth + 0.03) observed[i] = true;
    }
  }
  std::vector<bool> keep(m.faces.size());
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const auto& t = m.faces[f];
    keep[f] = (frustum[t[0]] || frustum[t[1]] || frustum[t[2]]) && (observed[t[0]] || observed[t[1]] || observed[t[2]]);
  }
  return keep;
}

// `tolerance`: faces allowed to differ. Embree's 16-wide packet traversal and its single-ray
// traversal can disagree for rays through a shared triangle edge, so the full-render path is
// compared with a small tolerance; the single-ray path must match exactly.
void expect_same(const CullingResult& r, const std::vector<bool>& keep, const std::string& what,
                 size_t tolerance = 0) {
  ASSERT_EQ(r.face_kept.size(), keep.size());
  size_t diff = 0, kept = 0;
  for (size_t f = 0; f < keep.size(); ++f) {
    diff += (r.face_kept[f] != 0) != keep[f];
    kept += keep[f];
  }
  EXPECT_LE(diff, tolerance) << what;
  EXPECT_GT(kept, 0u) << what;
  EXPECT_LT(kept, keep.size()) << what;  // the test must cull something to mean anything
  if (tolerance == 0) {
    EXPECT_EQ(r.faces_kept, kept);
  }
}

TEST(EvalCulling, FrustumMatchesBruteForce) {
  const Scene s = make_scene();
  CullingOptions opt;
  opt.mode = CullingMode::kFrustum;
  auto r = cull_mesh(s.mesh, s.cams, opt);
  ASSERT_TRUE(r.ok()) << r.status().message();
  expect_same(*r, brute_force_keep(s, opt), "frustum");
  r->mesh.Check().message();
  EXPECT_TRUE(r->mesh.Check().message().empty());
}

size_t keep_tolerance(const TriangleMesh& m) { return m.faces.size() / 500; }  // 0.2 %

TEST(EvalCulling, OcclusionMatchesBruteForceSingleRaysAndFullRender) {
  const Scene s = make_scene();
  for (int stride : {1, 2}) {
    for (double full : {0.0, 2.0}) {  // 0: always render whole images; 2: always single rays
      CullingOptions opt;
      opt.mode = CullingMode::kOcclusion;
      opt.frame_stride = stride;
      opt.full_render_fraction = full;
      auto r = cull_mesh(s.mesh, s.cams, opt);
      ASSERT_TRUE(r.ok()) << r.status().message();
      expect_same(*r, brute_force_keep(s, opt), "occlusion stride " + std::to_string(stride) + " full " + std::to_string(full),
                  full == 0.0 ? keep_tolerance(s.mesh) : 0);
      EXPECT_GT(r->rays_cast, 0u);
    }
  }
}

TEST(EvalCulling, OcclusionRemovesHiddenSurfaceThatFrustumKeeps) {
  const Scene s = make_scene();
  CullingOptions fr, oc;
  fr.mode = CullingMode::kFrustum;
  oc.mode = CullingMode::kOcclusion;
  oc.frame_stride = 1;
  auto a = cull_mesh(s.mesh, s.cams, fr), b = cull_mesh(s.mesh, s.cams, oc);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LT(b->faces_kept, a->faces_kept);  // the wall behind the sphere and the outside panel
}

TEST(EvalCulling, VirtualCamsMatchBruteForce) {
  const Scene s = make_scene();
  CullingOptions opt;
  opt.mode = CullingMode::kVirtualCams;
  opt.full_render_fraction = 2.0;  // single rays: exact oracle
  opt.frame_stride = 2;
  auto r = cull_mesh(s.mesh, s.cams, opt);
  ASSERT_TRUE(r.ok());
  expect_same(*r, brute_force_keep(s, opt), "virtual-cams");
  opt.mode = CullingMode::kOcclusion;
  auto plain = cull_mesh(s.mesh, s.cams, opt);
  ASSERT_TRUE(plain.ok());
  EXPECT_GE(r->faces_kept, plain->faces_kept);
}

TEST(EvalCulling, SensorDepthMatchesBruteForce) {
  Scene s = make_scene();
  // Sensor depth: the room without the sphere, minus 10 cm, so that the margin matters.
  TriangleMesh room = testing::box(Vec3f(0, 0, 0), Vec3f(4, 3, 2.5f), 12);
  const RayCaster rc(room);
  std::vector<DepthImage> depths;
  for (const SE3d& p : s.cams.world_from_cam) {
    DepthImage d = rc.render(s.cams.camera, p).depth_m;
    for (float& v : d.data) v = v > 0 ? v - 0.1f : 0.0f;
    depths.push_back(d);
  }
  s.cams.sensor_depth = [&](size_t k) -> Result<DepthImage> { return depths[k]; };
  CullingOptions opt;
  opt.mode = CullingMode::kSensorDepth;
  auto r = cull_mesh(s.mesh, s.cams, opt);
  ASSERT_TRUE(r.ok()) << r.status().message();
  expect_same(*r, brute_force_keep(s, opt, &depths), "sensor-depth");
  // Missing depth source and mis-sized depth are errors.
  s.cams.sensor_depth = nullptr;
  EXPECT_FALSE(cull_mesh(s.mesh, s.cams, opt).ok());
  s.cams.sensor_depth = [](size_t) -> Result<DepthImage> { return DepthImage(10, 10, 1, 1.0f); };
  EXPECT_FALSE(cull_mesh(s.mesh, s.cams, opt).ok());
}

TEST(EvalCulling, BadInputIsAnError) {
  Scene s = make_scene();
  CullingOptions opt;
  CullingCameras none = s.cams;
  none.world_from_cam.clear();
  EXPECT_FALSE(cull_mesh(s.mesh, none, opt).ok());
  TriangleMesh bad = s.mesh;
  bad.faces[0][1] = 1 << 30;
  EXPECT_FALSE(cull_mesh(bad, s.cams, opt).ok());
}

TEST(EvalSubdivision, BoundsEdgesAndKeepsArea) {
  const TriangleMesh m = testing::uv_sphere(0.3f, 6, 10);
  const TriangleMesh d = subdivide_to_size(m, 0.05);
  EXPECT_TRUE(d.Check().message().empty());
  EXPECT_NEAR(d.area(), m.area(), 1e-4 * m.area());
  for (const auto& f : d.faces)
    for (int k = 0; k < 3; ++k) EXPECT_LE((d.vertices[f[k]] - d.vertices[f[(k + 1) % 3]]).norm(), 0.05f + 1e-6f);
  // Subdivided culling still matches the brute force on the subdivided mesh.
  Scene s = make_scene();
  s.mesh = subdivide_to_size(s.mesh, 0.3);
  CullingOptions opt;
  opt.mode = CullingMode::kOcclusion;
  opt.full_render_fraction = 2.0;
  auto r = cull_mesh(s.mesh, s.cams, opt);
  ASSERT_TRUE(r.ok());
  expect_same(*r, brute_force_keep(s, opt), "occlusion on subdivided");
}

}  // namespace
}  // namespace unislam::eval
