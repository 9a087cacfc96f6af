// Ray caster against brute-force oracles on small random meshes (house rule 5): a double-precision
// Moller-Trumbore ray-triangle test over every triangle, camera render() against the same rays
// cast one by one, double-sidedness, closest_point against a brute force over all triangles, and
// parallel queries against serial ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "core/parallel.h"
#include "core/raycaster.h"
#include "core/rng.h"

namespace unislam {
namespace {

// Tolerance rule for oracle comparisons (float BVH kernel vs double oracle): a ray is compared
// only when its answer is not a near tie, i.e. the oracle's nearest hit has every barycentric
// coordinate >= kEdgeEps (not at an edge or vertex, where float round-off may flip hit/miss or
// pick the neighbour), the second-nearest hit is at least kTieEps * t farther (no two triangles
// at the same depth), and the hit t is not within kTieEps * t of t_near / t_far. For a miss, the
// ray is compared only when no triangle is "almost hit" (barycentric >= -kEdgeEps).
constexpr double kEdgeEps = 1e-4;
constexpr double kTieEps = 1e-4;

struct OracleHit {
  bool hit = false;
  double t = 0, u = 0, v = 0;
  int prim = -1;
  double second_t = std::numeric_limits<double>::infinity();
  bool near_tie = false;
};

// Moller & Trumbore (1997), "Fast, minimum storage ray-triangle intersection", in double, with
// no culling (double-sided). Returns false when the ray is parallel to the plane.
bool moller_trumbore(const Vec3d& o, const Vec3d& d, const Vec3d& v0, const Vec3d& v1, const Vec3d& v2, double* t,
                     double* u, double* v) {
  const Vec3d e1 = v1 - v0, e2 = v2 - v0;
  const Vec3d p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-14) return false;
  const double inv = 1.0 / det;
  const Vec3d s = o - v0;
  *u = s.dot(p) * inv;
  const Vec3d q = s.cross(e1);
  *v = d.dot(q) * inv;
  *t = e2.dot(q) * inv;
  return true;
}

OracleHit brute_force_cast(const TriangleMesh& m, const Ray& r) {
  OracleHit best;
  best.t = std::numeric_limits<double>::infinity();
  const Vec3d o = r.origin.cast<double>(), d = r.direction.cast<double>();
  std::vector<double> ts;
  for (size_t f = 0; f < m.faces.size(); ++f) {
    double t, u, v;
    const auto& fc = m.faces[f];
    if (!moller_trumbore(o, d, m.vertices[fc[0]].cast<double>(), m.vertices[fc[1]].cast<double>(),
                         m.vertices[fc[2]].cast<double>(), &t, &u, &v))
      continue;
    const double w = 1 - u - v;
    const double min_bary = std::min({u, v, w});
    const bool in_range = t >= r.t_near && t <= r.t_far;
    const bool inside = min_bary >= 0;
    // Anything within the tolerance band of a hit is a potential flip.
    if (std::abs(min_bary) < kEdgeEps && t > r.t_near - kTieEps * std::abs(t) && t < r.t_far + kTieEps * std::abs(t))
      best.near_tie = true;
    if (inside && (std::abs(t - r.t_near) < kTieEps * std::max(1.0, std::abs(t)) ||
                   (std::isfinite(r.t_far) && std::abs(t - r.t_far) < kTieEps * std::max(1.0, std::abs(t)))))
      best.near_tie = true;
    if (!inside || !in_range) continue;
    ts.push_back(t);
    if (t < best.t) {
      best = OracleHit{true, t, u, v, static_cast<int>(f), best.second_t, best.near_tie};
    }
  }
  std::sort(ts.begin(), ts.end());
  if (ts.size() >= 2) best.second_t = ts[1];
  if (best.hit && best.second_t - best.t < kTieEps * std::max(1.0, best.t)) best.near_tie = true;
  if (!best.hit) best.t = 0;
  return best;
}

// Random triangles of mixed size inside the cube [-1, 1]^3.
TriangleMesh random_soup(uint64_t seed, int n) {
  Rng rng(seed);
  TriangleMesh m;
  for (int f = 0; f < n; ++f) {
    const Vec3d c(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const double size = rng.uniform(0.05, 0.8);
    for (int k = 0; k < 3; ++k)
      m.vertices.push_back((c + size * Vec3d(rng.normal(), rng.normal(), rng.normal())).cast<float>());
    m.faces.push_back({3 * f, 3 * f + 1, 3 * f + 2});
  }
  return m;
}

std::vector<Ray> random_rays(uint64_t seed, int n) {
  Rng rng(seed);
  std::vector<Ray> rays(n);
  for (auto& r : rays) {
    r.origin = Vec3f(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    // Aim roughly at the soup so that many rays hit; directions of random length (t is in
    // the direction's units, not metres).
    const Vec3f target(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    r.direction = (target - r.origin).normalized() * static_cast<float>(rng.uniform(0.5, 2.0));
    if (rng.uniform() < 0.3) r.t_near = static_cast<float>(rng.uniform(0, 1.0));
    if (rng.uniform() < 0.3) r.t_far = static_cast<float>(rng.uniform(1.0, 3.0));
  }
  return rays;
}

TEST(RayCaster, AgreesWithBruteForceMollerTrumbore) {
  int compared = 0, hits = 0, skipped = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    const TriangleMesh mesh = random_soup(100 + seed, 10 + 10 * static_cast<int>(seed));
    const RayCaster rc(mesh);
    EXPECT_EQ(rc.face_count(), mesh.faces.size());
    const std::vector<Ray> rays = random_rays(200 + seed, 2000);
    const std::vector<RayHit> got = rc.cast(rays);
    for (size_t i = 0; i < rays.size(); ++i) {
      const OracleHit want = brute_force_cast(mesh, rays[i]);
      if (want.near_tie) {
        ++skipped;
        continue;
      }
      ++compared;
      ASSERT_EQ(got[i].hit(), want.hit) << "seed " << seed << " ray " << i;
      if (!want.hit) {
        EXPECT_EQ(got[i].prim_id, -1);
        continue;
      }
      ++hits;
      EXPECT_EQ(got[i].prim_id, want.prim) << "seed " << seed << " ray " << i;
      EXPECT_NEAR(got[i].t, want.t, 2e-5 * std::max(1.0, want.t));
      EXPECT_NEAR(got[i].u, want.u, 1e-4);
      EXPECT_NEAR(got[i].v, want.v, 1e-4);
      EXPECT_NEAR(got[i].distance, want.t * rays[i].direction.cast<double>().norm(), 1e-4 * std::max(1.0, want.t));
      // The reported hit point lies on the triangle at the barycentrics.
      const auto& f = mesh.faces[got[i].prim_id];
      const Vec3f on_tri = (1 - got[i].u - got[i].v) * mesh.vertices[f[0]] + got[i].u * mesh.vertices[f[1]] +
                           got[i].v * mesh.vertices[f[2]];
      const Vec3f on_ray = rays[i].origin + got[i].t * rays[i].direction;
      EXPECT_LT((on_tri - on_ray).norm(), 1e-4f);
    }
  }
  // The comparison is meaningful: most rays are compared, and both hits and misses occur.
  EXPECT_GT(compared, 15000);
  EXPECT_LT(skipped, 1000);
  EXPECT_GT(hits, 3000);
  EXPECT_LT(hits, compared - 1000);
}

TEST(RayCaster, DoubleSidedHitsFromBothSides) {
  TriangleMesh m;
  m.vertices = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}};  // counter-clockwise seen from +z
  m.faces = {{0, 1, 2}};
  const RayCaster rc(m);
  Ray front, back;
  front.origin = Vec3f(0, 0, 2);
  front.direction = Vec3f(0, 0, -1);
  back.origin = Vec3f(0, 0, -3);
  back.direction = Vec3f(0, 0, 2);  // t in units of |direction| = 2
  const auto hits = rc.cast({front, back});
  ASSERT_TRUE(hits[0].hit());
  ASSERT_TRUE(hits[1].hit());
  EXPECT_FLOAT_EQ(hits[0].t, 2.0f);
  EXPECT_FLOAT_EQ(hits[1].t, 1.5f);
  EXPECT_FLOAT_EQ(hits[1].distance, 3.0f);
  // Same barycentrics from both sides: (0, 0) = 1/4 v0 + 1/4 v1 + 1/2 v2.
  EXPECT_NEAR(hits[0].u, 0.25f, 1e-6);
  EXPECT_NEAR(hits[0].v, 0.5f, 1e-6);
  EXPECT_NEAR(hits[1].u, 0.25f, 1e-6);
  EXPECT_NEAR(hits[1].v, 0.5f, 1e-6);
  // t_far before the plane: a miss, reported as t = 0, prim -1.
  back.t_far = 1.4f;
  const auto miss = rc.cast({back});
  EXPECT_FALSE(miss[0].hit());
  EXPECT_EQ(miss[0].t, 0.0f);
}

TEST(RayCaster, EmptyMeshHitsNothing) {
  const RayCaster rc{TriangleMesh{}};
  EXPECT_EQ(rc.face_count(), 0u);
  EXPECT_FALSE(rc.cast({Ray{}})[0].hit());
  EXPECT_EQ(rc.closest_point(Vec3f::Zero()).prim_id, -1);
  PinholeCamera cam;
  cam.width = 5;
  cam.height = 3;
  cam.fx = cam.fy = 10;
  cam.cx = 2;
  cam.cy = 1;
  const CameraRender r = rc.render(cam, SE3d::Identity());
  for (float d : r.depth_m.data) EXPECT_EQ(d, 0.0f);
}

TEST(RayCaster, InvalidMeshIsAContractError) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}};
  m.faces = {{0, 0, 1}};
  EXPECT_THROW(RayCaster{m}, ContractError);
  // So is rendering with a camera that fails Check().
  const RayCaster ok{TriangleMesh{}};
  PinholeCamera cam;
  cam.width = -4;
  cam.height = 3;
  cam.fx = cam.fy = 1;
  EXPECT_THROW(ok.render(cam, SE3d::Identity()), ContractError);
}

// A quad at z = 2 m in front of an identity camera: depth is z-depth (2 everywhere), distance
// is the Euclidean length along the pixel ray.
TEST(RayCaster, RenderOfAPlaneIsItsZDepth) {
  TriangleMesh m;
  m.vertices = {{-10, -10, 2}, {10, -10, 2}, {10, 10, 2}, {-10, 10, 2}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  const RayCaster rc(m);
  PinholeCamera cam;
  cam.width = 21;
  cam.height = 13;
  cam.fx = 15;
  cam.fy = 17;
  cam.cx = 10;
  cam.cy = 6;
  CameraRenderOptions opt;
  opt.want_distance = true;
  opt.want_prim_id = true;
  const CameraRender r = rc.render(cam, SE3d::Identity(), opt);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      EXPECT_NEAR(r.depth_m.at(x, y), 2.0f, 1e-6f);
      EXPECT_NEAR(r.distance_m.at(x, y), 2.0 * cam.pixel_center_ray(x, y).norm(), 1e-5);
      EXPECT_GE(r.prim_id.at(x, y), 0);
    }
  // Beyond the far plane nothing is hit.
  opt.far_m = 1.5f;
  const CameraRender far = rc.render(cam, SE3d::Identity(), opt);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      EXPECT_EQ(far.depth_m.at(x, y), 0.0f);
      EXPECT_EQ(far.prim_id.at(x, y), -1);
      EXPECT_EQ(far.distance_m.at(x, y), 0.0f);
    }
}

// A box room of random triangles around a camera.
TriangleMesh scene_for_render(uint64_t seed) {
  TriangleMesh m = random_soup(seed, 60);
  m.transform(se3_from_quat_trans(Quatd::Identity(), Vec3d(0, 0, 3)));
  TriangleMesh wall;
  wall.vertices = {{-6, -6, 6}, {6, -6, 6}, {6, 6, 6}, {-6, 6, 6}};
  wall.faces = {{0, 1, 2}, {0, 2, 3}};
  m.append(wall);
  return m;
}

TEST(RayCaster, RenderMatchesRaysCastOneByOne) {
  const TriangleMesh mesh = scene_for_render(7);
  const RayCaster rc(mesh);
  PinholeCamera cam;
  cam.width = 37;  // not a multiple of the 4x4 packet tile
  cam.height = 29;
  cam.fx = 30;
  cam.fy = 32;
  cam.cx = 18.3;
  cam.cy = 13.9;
  const SE3d world_from_cam = se3_from_quat_trans(Quatd(Eigen::AngleAxisd(0.1, Vec3d(0.2, 1, 0.3).normalized())),
                                                  Vec3d(0.1, -0.2, 0.05));
  const Eigen::Matrix3f r = world_from_cam.linear().cast<float>();
  const Vec3f o = world_from_cam.translation().cast<float>();
  for (float offset : {0.0f, 0.5f}) {
    CameraRenderOptions opt;
    opt.pixel_offset = offset;
    opt.want_prim_id = true;
    opt.want_barycentrics = true;
    opt.want_distance = true;
    const CameraRender img = rc.render(cam, world_from_cam, opt);
    int hits = 0, mismatches = 0;
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x) {
        // The same ray, built independently: through (x + offset, y + offset), z = 1 in camera.
        const Vec3f d_cam(static_cast<float>((x + offset - cam.cx) / cam.fx),
                          static_cast<float>((y + offset - cam.cy) / cam.fy), 1.0f);
        Ray ray;
        ray.origin = o;
        ray.direction = r * d_cam;
        ray.t_near = opt.near_m;
        ray.t_far = opt.far_m;
        const RayHit h = rc.cast({ray})[0];
        const OracleHit want = brute_force_cast(mesh, ray);
        if (h.prim_id != img.prim_id.at(x, y)) {
          // Packet and single-ray kernels may round differently; only near ties may differ.
          EXPECT_TRUE(want.near_tie) << x << "," << y;
          ++mismatches;
          continue;
        }
        if (!h.hit()) {
          EXPECT_EQ(img.depth_m.at(x, y), 0.0f);
          continue;
        }
        ++hits;
        EXPECT_NEAR(img.depth_m.at(x, y), h.t, 1e-5f * h.t);
        EXPECT_NEAR(img.barycentrics.at(x, y, 0), h.u, 1e-4f);
        EXPECT_NEAR(img.barycentrics.at(x, y, 1), h.v, 1e-4f);
        EXPECT_NEAR(img.distance_m.at(x, y), h.distance, 1e-5f * h.distance);
        // Depth is z-depth: the hit point's z in the camera frame.
        const Vec3d p_world = (o + h.t * ray.direction).cast<double>();
        const Vec3d p_in_cam = world_from_cam.inverse() * p_world;
        EXPECT_NEAR(img.depth_m.at(x, y), p_in_cam.z(), 1e-4 * p_in_cam.z());
      }
    EXPECT_EQ(hits + mismatches > 0, true);
    EXPECT_GT(hits, cam.width * cam.height * 9 / 10);  // the wall fills the view
    EXPECT_LE(mismatches, 3);
  }
}

TEST(RayCaster, PixelOffsetShiftsRaysByHalfAPixel) {
  // A wall at z = 1 covering x >= 0 only; the principal point is at u = 2.25, so pixel column 2
  // looks at x = (2 - 2.25) / 10 < 0 (a miss) with offset 0 but at x = (2.5 - 2.25) / 10 > 0 (a
  // hit) with pyrender's offset 0.5; columns 1 and 3 are a miss and a hit either way.
  TriangleMesh m;
  m.vertices = {{0, -5, 1}, {5, -5, 1}, {5, 5, 1}, {0, 5, 1}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  const RayCaster rc(m);
  PinholeCamera cam;
  cam.width = 5;
  cam.height = 4;
  cam.fx = cam.fy = 10;
  cam.cx = 2.25;
  cam.cy = 1.5;
  CameraRenderOptions opt;
  opt.pixel_offset = 0.5f;
  const CameraRender r5 = rc.render(cam, SE3d::Identity(), opt);
  opt.pixel_offset = 0.0f;
  const CameraRender r0 = rc.render(cam, SE3d::Identity(), opt);
  for (int y = 0; y < cam.height; ++y) {
    EXPECT_EQ(r0.depth_m.at(1, y), 0.0f);
    EXPECT_EQ(r5.depth_m.at(1, y), 0.0f);
    EXPECT_EQ(r0.depth_m.at(2, y), 0.0f);
    EXPECT_NEAR(r5.depth_m.at(2, y), 1.0f, 1e-6f);
    EXPECT_NEAR(r0.depth_m.at(3, y), 1.0f, 1e-6f);
    EXPECT_NEAR(r5.depth_m.at(3, y), 1.0f, 1e-6f);
  }
}

TEST(RayCaster, RenderOfATessellatedSurfaceHasNoCracks) {
  // Rays through shared edges and vertices of a fine, slightly jittered grid must hit one of
  // the neighbours: a render of a surface that fills the view has no holes.
  const int n = 60;
  Rng rng(81);
  TriangleMesh m;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      m.vertices.emplace_back(static_cast<float>(-4 + 8.0 * j / n + 0.01 * rng.uniform()),
                              static_cast<float>(-4 + 8.0 * i / n), static_cast<float>(2 + 0.1 * std::sin(i * 0.3)));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = a + 1, c = a + n + 1, d = c + 1;
      m.faces.push_back({a, b, d});
      m.faces.push_back({a, d, c});
    }
  const RayCaster rc(m);
  PinholeCamera cam;
  cam.width = 160;
  cam.height = 120;
  cam.fx = cam.fy = 120;
  cam.cx = 79.5;
  cam.cy = 59.5;
  for (int k = 0; k < 5; ++k) {
    const SE3d pose = se3_from_quat_trans(Quatd(1, 0.03 * rng.normal(), 0.03 * rng.normal(), 0.03 * rng.normal()),
                                          Vec3d(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), 0));
    const CameraRender r = rc.render(cam, pose);
    int holes = 0;
    for (float d : r.depth_m.data) holes += d == 0.0f;
    EXPECT_EQ(holes, 0) << "pose " << k;
  }
}

TEST(RayCaster, RenderWithDistortionUsesUndistortedRays) {
  TriangleMesh m;
  m.vertices = {{-10, -10, 2}, {10, -10, 2}, {10, 10, 2}, {-10, 10, 2}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  const RayCaster rc(m);
  PinholeCamera cam;
  cam.width = 16;
  cam.height = 12;
  cam.fx = cam.fy = 12;
  cam.cx = 7.5;
  cam.cy = 5.5;
  cam.distortion = {0.1, -0.05, 0.001, -0.002, 0.01};
  CameraRenderOptions opt;
  opt.want_distance = true;
  const CameraRender r = rc.render(cam, SE3d::Identity(), opt);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      EXPECT_NEAR(r.depth_m.at(x, y), 2.0f, 1e-6f);
      // The hit point projects back (through the distortion) to the pixel centre.
      const Vec3d p = cam.pixel_center_ray(x, y) * 2.0;
      const auto uv = cam.project(p);
      EXPECT_NEAR(uv->x(), x, 1e-6);
      EXPECT_NEAR(uv->y(), y, 1e-6);
      EXPECT_NEAR(r.distance_m.at(x, y), p.norm(), 1e-5);
    }
}

// Independent closest point on a triangle: the plane projection when it falls inside, else the
// nearest of the three clamped edge projections (not Ericson's Voronoi-region walk).
Vec3d closest_on_triangle_oracle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d n = (b - a).cross(c - a);
  if (n.squaredNorm() > 1e-20) {
    const Vec3d q = p - n * (n.dot(p - a) / n.squaredNorm());
    const double area = n.norm();
    const double wa = (b - q).cross(c - q).dot(n) / (area * area);
    const double wb = (c - q).cross(a - q).dot(n) / (area * area);
    const double wc = 1 - wa - wb;
    if (wa >= 0 && wb >= 0 && wc >= 0) return q;
  }
  auto seg = [&](const Vec3d& s0, const Vec3d& s1) {
    const Vec3d e = s1 - s0;
    const double l2 = e.squaredNorm();
    const double t = l2 > 0 ? std::clamp((p - s0).dot(e) / l2, 0.0, 1.0) : 0.0;
    return Vec3d(s0 + t * e);
  };
  Vec3d best = seg(a, b);
  for (const Vec3d& cand : {seg(b, c), seg(c, a)})
    if ((cand - p).squaredNorm() < (best - p).squaredNorm()) best = cand;
  return best;
}

TEST(RayCaster, ClosestPointOnTriangleMatchesOracle) {
  Rng rng(41);
  for (int i = 0; i < 5000; ++i) {
    Vec3f v[3], p;
    for (auto& x : v) x = Vec3f(rng.normal(), rng.normal(), rng.normal());
    p = Vec3f(2 * rng.normal(), 2 * rng.normal(), 2 * rng.normal());
    const Vec3d want = closest_on_triangle_oracle(p.cast<double>(), v[0].cast<double>(), v[1].cast<double>(),
                                                  v[2].cast<double>());
    const Vec3f got = closest_point_on_triangle(p, v[0], v[1], v[2]);
    EXPECT_LT((got.cast<double>() - want).norm(), 1e-4) << i;
  }
}

TEST(RayCaster, ClosestPointMatchesBruteForceOverAllTriangles) {
  const TriangleMesh mesh = random_soup(51, 80);
  const RayCaster rc(mesh);
  Rng rng(52);
  int compared = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3f p(rng.uniform(-2.5, 2.5), rng.uniform(-2.5, 2.5), rng.uniform(-2.5, 2.5));
    double best = std::numeric_limits<double>::infinity(), second = best;
    int best_f = -1;
    Vec3d best_pt;
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      const auto& fc = mesh.faces[f];
      const Vec3d q = closest_on_triangle_oracle(p.cast<double>(), mesh.vertices[fc[0]].cast<double>(),
                                                 mesh.vertices[fc[1]].cast<double>(),
                                                 mesh.vertices[fc[2]].cast<double>());
      const double d = (q - p.cast<double>()).norm();
      if (d < best) {
        second = best;
        best = d;
        best_f = static_cast<int>(f);
        best_pt = q;
      } else if (d < second) {
        second = d;
      }
    }
    const ClosestPoint cp = rc.closest_point(p);
    ASSERT_GE(cp.prim_id, 0);
    EXPECT_NEAR(cp.distance, best, 1e-5);
    EXPECT_NEAR((cp.point - p).norm(), cp.distance, 1e-5);
    if (second - best > 1e-4) {  // a unique nearest triangle (ties: either answer is right)
      ++compared;
      EXPECT_EQ(cp.prim_id, best_f);
      EXPECT_LT((cp.point.cast<double>() - best_pt).norm(), 1e-4);
    }
    // A search radius below the true distance finds nothing; one above it finds the same.
    if (best > 1e-3) {
      const ClosestPoint none = rc.closest_point(p, static_cast<float>(best * 0.99));
      EXPECT_EQ(none.prim_id, -1);
      EXPECT_TRUE(std::isinf(none.distance));
      const ClosestPoint within = rc.closest_point(p, static_cast<float>(best * 1.01 + 1e-6));
      EXPECT_NEAR(within.distance, best, 1e-5);
    }
  }
  EXPECT_GT(compared, 1900);
}

TEST(RayCaster, DegenerateTrianglesGiveFiniteAnswers) {
  // Zero-area faces (a repeated vertex, three collinear vertices) occur in marching-cubes output.
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {5, 5, 5}};
  m.faces = {{0, 1, 2}, {4, 4, 4}, {0, 0, 3}, {0, 1, 3}};
  const RayCaster rc(m);
  Rng rng(71);
  for (int i = 0; i < 500; ++i) {
    const Vec3f p(rng.uniform(-3, 6), rng.uniform(-3, 6), rng.uniform(-3, 6));
    const ClosestPoint cp = rc.closest_point(p);
    ASSERT_GE(cp.prim_id, 0);
    ASSERT_TRUE(cp.point.allFinite()) << p.transpose();
    ASSERT_TRUE(std::isfinite(cp.distance));
    for (const auto& f : m.faces) {
      const Vec3f c = closest_point_on_triangle(p, m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]);
      ASSERT_TRUE(c.allFinite());
      EXPECT_LE(cp.distance, (c - p).norm() + 1e-5f);
    }
  }
  Ray r;
  r.origin = Vec3f(0.2f, 0.2f, 1);
  r.direction = Vec3f(0, 0, -1);
  const RayHit h = rc.cast({r})[0];
  EXPECT_EQ(h.prim_id, 3);
  EXPECT_FLOAT_EQ(h.t, 1.0f);
}

TEST(RayCaster, ParallelQueriesEqualSerialOnes) {
  const TriangleMesh mesh = random_soup(61, 200);
  const RayCaster rc(mesh);
  const std::vector<Ray> rays = random_rays(62, 20000);
  // Serial reference: one ray at a time on this thread.
  std::vector<RayHit> serial(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) rc.cast(&rays[i], 1, &serial[i]);
  Rng rng(63);
  std::vector<Vec3f> queries(2000);
  for (auto& q : queries) q = Vec3f(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
  std::vector<ClosestPoint> serial_cp(queries.size());
  for (size_t i = 0; i < queries.size(); ++i) serial_cp[i] = rc.closest_point(queries[i]);

  auto same_hit = [](const RayHit& a, const RayHit& b) {
    return a.prim_id == b.prim_id && a.t == b.t && a.u == b.u && a.v == b.v && a.distance == b.distance;
  };
  // The batch path (parallel_for inside) with 2 workers.
  set_num_threads(2);
  const std::vector<RayHit> batch = rc.cast(rays);
  for (size_t i = 0; i < rays.size(); ++i) ASSERT_TRUE(same_hit(batch[i], serial[i])) << i;
  // Several user threads querying the same caster at once.
  const int kThreads = 4;
  std::vector<std::vector<RayHit>> per_thread(kThreads, std::vector<RayHit>(rays.size()));
  std::vector<std::vector<ClosestPoint>> per_thread_cp(kThreads, std::vector<ClosestPoint>(queries.size()));
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      // Each thread starts at a different place in the ray list.
      for (size_t k = 0; k < rays.size(); ++k) {
        const size_t i = (k + 7919 * static_cast<size_t>(t)) % rays.size();
        rc.cast(&rays[i], 1, &per_thread[t][i]);
      }
      for (size_t i = 0; i < queries.size(); ++i) per_thread_cp[t][i] = rc.closest_point(queries[i]);
    });
  for (auto& th : threads) th.join();
  set_num_threads(0);
  for (int t = 0; t < kThreads; ++t) {
    for (size_t i = 0; i < rays.size(); ++i) ASSERT_TRUE(same_hit(per_thread[t][i], serial[i])) << t << " " << i;
    for (size_t i = 0; i < queries.size(); ++i) {
      ASSERT_EQ(per_thread_cp[t][i].prim_id, serial_cp[i].prim_id);
      ASSERT_EQ(per_thread_cp[t][i].distance, serial_cp[i].distance);
    }
  }
}

}  // namespace
}  // namespace unislam
