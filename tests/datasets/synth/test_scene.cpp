// Procedural scenes: mesh validity and subdivision, inward-facing room, thin parts at their
// radius (checked against the ray caster's closest points), determinism, textures.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/raycaster.h"
#include "core/rng.h"
#include "datasets/synth/mesh_builder.h"
#include "datasets/synth/scene.h"
#include "datasets/synth/texture.h"

namespace unislam::synth {
namespace {

SynthScene build(const std::string& name, uint64_t seed = 0) {
  SceneOptions o;
  o.name = name;
  o.seed = seed;
  auto s = make_scene(o);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return std::move(s).value();
}

Vec3f face_normal(const TriangleMesh& m, size_t f) {
  const auto& t = m.faces[f];
  return (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
}

TEST(SynthScene, AtLeastThreeNamedScenes) {
  const auto names = scene_names();
  const std::set<std::string> set(names.begin(), names.end());
  EXPECT_TRUE(set.count("room") && set.count("office") && set.count("thin"));
  for (const auto& n : names) EXPECT_FALSE(scene_description(n).empty()) << n;
}

TEST(SynthScene, UnknownSceneNamesTheKnownOnes) {
  SceneOptions o;
  o.name = "garage";
  auto s = make_scene(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("garage"), std::string::npos);
  EXPECT_NE(s.status().message().find("office"), std::string::npos);
}

class EachScene : public ::testing::TestWithParam<std::string> {};

TEST_P(EachScene, ValidColouredFinelySubdividedMeshInsideRoom) {
  const SynthScene s = build(GetParam(), 3);
  EXPECT_EQ(s.mesh.Check().message(), "");
  ASSERT_TRUE(s.mesh.has_colors());
  EXPECT_EQ(s.face_material.size(), s.mesh.faces.size());
  EXPECT_LT(s.mesh.faces.size(), 400000u);
  // Room size ranges from the issue.
  const Vec3d size = s.room_hi - s.room_lo;
  EXPECT_GE(size.x(), 4.0);
  EXPECT_LE(size.x(), 6.0);
  EXPECT_GE(size.y(), 3.0);
  EXPECT_LE(size.y(), 5.0);
  EXPECT_GE(size.z(), 2.5);
  EXPECT_LE(size.z(), 3.0);
  double longest = 0;
  for (const auto& f : s.mesh.faces)
    for (int k = 0; k < 3; ++k)
      longest = std::max(longest, static_cast<double>((s.mesh.vertices[f[k]] - s.mesh.vertices[f[(k + 1) % 3]]).norm()));
  EXPECT_LE(longest, 0.05 * (1 + 1e-5));
  Vec3f lo, hi;
  s.mesh.bounds(&lo, &hi);
  for (int ax = 0; ax < 3; ++ax) EXPECT_NEAR(lo[ax], 0.0, 1e-6) << "axis " << ax;  // nothing pokes out
  EXPECT_NEAR(hi.z(), size.z(), 1e-5);
  EXPECT_LE(hi.x(), size.x() + 1e-5);
  EXPECT_LE(hi.y(), size.y() + 1e-5);
}

TEST_P(EachScene, VisibleFacesFaceTheViewerFromInsideTheRoom) {
  // Room normals point inward and furniture normals outward, so from any free point every
  // visible triangle faces the ray (n . d < 0).
  const SynthScene s = build(GetParam(), 4);
  RayCaster caster(s.mesh);
  Rng rng(5);
  std::vector<Ray> rays;
  for (int i = 0; i < 4000; ++i) {
    Ray r;
    r.origin = (s.free_center + Vec3d(rng.uniform(-1, 1) * s.free_half.x(), rng.uniform(-1, 1) * s.free_half.y(), 1.45))
                   .cast<float>();
    r.direction = Vec3f(static_cast<float>(rng.normal()), static_cast<float>(rng.normal()), static_cast<float>(rng.normal()))
                      .normalized();
    rays.push_back(r);
  }
  const auto hits = caster.cast(rays);
  int facing = 0, total = 0, escaped = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (!hits[i].hit()) {  // only possible through an edge slip (Embree is not watertight)
      ++escaped;
      continue;
    }
    ++total;
    if (face_normal(s.mesh, hits[i].prim_id).dot(rays[i].direction) < 0) ++facing;
  }
  EXPECT_GE(facing, total * 0.995) << facing << " of " << total;
  EXPECT_LE(escaped, 2) << "rays escaped the closed room";
}

TEST_P(EachScene, ThinPartsExistAtTheirRadius) {
  const SynthScene s = build(GetParam(), 0);
  RayCaster caster(s.mesh);
  ASSERT_GE(s.thin_parts.size(), 4u);
  for (const auto& p : s.thin_parts) {
    EXPECT_LE(p.radius_m, 0.02) << p.name;
    // Generic fractions along the axis (not on a ring of vertices: see the edge note below).
    for (double t : {0.31, 0.53, 0.77}) {
      // From a point on the axis, the nearest surface is the part's own wall: at the radius, up
      // to the polygon's inscribed-circle factor cos(pi / 12) (at least 12 sides).
      const Vec3d q = p.a + t * (p.b - p.a);
      const ClosestPoint c = caster.closest_point(q.cast<float>());
      EXPECT_LE(c.distance, p.radius_m * (1 + 1e-4) + 1e-6) << p.name;
      EXPECT_GE(c.distance, p.radius_m * std::cos(3.14159265 / 12) - 1e-6) << p.name;
      // And the surface really is that close: a ray from 10 cm away towards the axis stops at the
      // part's wall, i.e. the part is not hidden inside a bigger solid.
      // (The side direction is turned by a generic angle: a ray exactly through a polygon edge
      // can slip between Embree's non-watertight triangles.)
      const Vec3d axis = (p.b - p.a).normalized();
      const Vec3d side = Eigen::AngleAxisd(0.37, axis) * axis.unitOrthogonal();
      Ray r;
      r.origin = (q + 0.1 * side).cast<float>();
      r.direction = (-side).cast<float>();
      const RayHit h = caster.cast({r})[0];
      ASSERT_TRUE(h.hit());
      EXPECT_LE(h.t, 0.1 - p.radius_m * std::cos(3.14159265 / 12) + 1e-5) << p.name;
    }
  }
}

TEST_P(EachScene, SameSeedSameMeshOtherSeedOtherLayout) {
  const SynthScene a = build(GetParam(), 11), b = build(GetParam(), 11), c = build(GetParam(), 12);
  ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
  EXPECT_TRUE(a.mesh.vertices == b.mesh.vertices);
  EXPECT_TRUE(a.mesh.colors == b.mesh.colors);
  EXPECT_TRUE(a.mesh.faces == b.mesh.faces);
  EXPECT_FALSE(a.mesh.vertices.size() == c.mesh.vertices.size() && a.mesh.vertices == c.mesh.vertices);
}

TEST_P(EachScene, NotMirrorSymmetric) {
  // Symmetric layouts make tracking ambiguous. From the room centre, compare the depth along random
  // directions with the depth along their images under the mirrors x -> -x, y -> -y and the half
  // turn about z: a symmetric scene would agree everywhere.
  const SynthScene s = build(GetParam(), 0);
  RayCaster caster(s.mesh);
  const Vec3f c = (s.free_center + Vec3d(0, 0, 1.0)).cast<float>();
  Rng rng(8);
  std::vector<Ray> rays;
  for (int i = 0; i < 3000; ++i) {
    Ray r;
    r.origin = c;
    r.direction = Vec3f(static_cast<float>(rng.normal()), static_cast<float>(rng.normal()), static_cast<float>(rng.normal()));
    rays.push_back(r);
  }
  const auto base = caster.cast(rays);
  for (const Vec3f& flip : {Vec3f(-1, 1, 1), Vec3f(1, -1, 1), Vec3f(-1, -1, 1)}) {
    std::vector<Ray> images = rays;
    for (auto& r : images) r.direction = r.direction.cwiseProduct(flip);
    const auto img = caster.cast(images);
    int differ = 0;
    for (size_t i = 0; i < rays.size(); ++i) differ += std::abs(base[i].distance - img[i].distance) > 0.02f;
    EXPECT_GT(differ, 0.05 * rays.size()) << flip.transpose();
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, EachScene, ::testing::Values("room", "office", "thin"));

TEST(SynthScene, ThinSceneIsDenseWithThinStructures) {
  const SynthScene thin = build("thin"), room = build("room");
  int fine = 0;
  for (const auto& p : thin.thin_parts) fine += p.radius_m <= 0.01;
  EXPECT_GE(fine, 20);
  EXPECT_GT(thin.thin_parts.size(), 2 * room.thin_parts.size());
}

TEST(SynthTexture, VertexColoursSampleTheTexture) {
  const SynthScene s = build("office", 2);
  std::vector<int> material_of_vertex(s.mesh.vertices.size(), -1);
  for (size_t f = 0; f < s.mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k) material_of_vertex[s.mesh.faces[f][k]] = s.face_material[f];
  for (size_t i = 0; i < s.mesh.vertices.size(); i += 97) {
    ASSERT_GE(material_of_vertex[i], 0);
    const Vec3f c = shade(s.materials[material_of_vertex[i]], s.mesh.vertices[i]) * 255.0f;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(s.mesh.colors[i][k], c[k], 0.5 + 1e-3);
  }
}

TEST(SynthTexture, ValueNoiseInterpolatesLatticeValuesContinuously) {
  Rng rng(9);
  for (int i = 0; i < 200; ++i) {
    const Vec3f p(static_cast<float>(rng.uniform(-20, 20)), static_cast<float>(rng.uniform(-20, 20)),
                  static_cast<float>(rng.uniform(-20, 20)));
    const float v = value_noise(p, 3);
    EXPECT_GE(v, 0.0f);
    EXPECT_LT(v, 1.0f);
    // Continuity: a 1e-4 step changes the value by at most the slope bound (1.5 per unit per axis).
    const Vec3f q = p + Vec3f(1e-4f, -1e-4f, 1e-4f);
    EXPECT_LE(std::abs(value_noise(q, 3) - v), 3 * 1.5f * 1e-4f + 1e-6f);
  }
  // At integer lattice points the smoothstep weights are 0: the value is that corner's alone, so
  // neighbouring cells agree there (approach from both sides).
  const Vec3f corner(3, -2, 5);
  EXPECT_NEAR(value_noise(corner + Vec3f(1e-6f, 1e-6f, 1e-6f), 1), value_noise(corner - Vec3f(1e-6f, 1e-6f, 1e-6f), 1),
              1e-4f);
  EXPECT_NE(value_noise(Vec3f(0.5f, 0.5f, 0.5f), 1), value_noise(Vec3f(0.5f, 0.5f, 0.5f), 2));
}

TEST(SynthTexture, PatternsStayInRangeAndVaryInSpace) {
  Rng rng(4);
  for (Pattern pat : {Pattern::kWood, Pattern::kChecker, Pattern::kNoise, Pattern::kStripes}) {
    Material m;
    m.pattern = pat;
    m.color_a = Vec3f(0.9f, 0.7f, 0.5f);
    m.color_b = Vec3f(0.1f, 0.2f, 0.3f);
    m.scale_m = 0.05f;
    m.axis = Vec3f(0.6f, 0.8f, 0.0f);
    double var = 0;
    Vec3f mean = Vec3f::Zero();
    std::vector<Vec3f> cs;
    for (int i = 0; i < 500; ++i) {
      const Vec3f p(static_cast<float>(rng.uniform(0, 1)), static_cast<float>(rng.uniform(0, 1)), static_cast<float>(rng.uniform(0, 1)));
      const Vec3f c = shade(m, p);
      EXPECT_TRUE((c.array() >= 0).all() && (c.array() <= 1).all());
      EXPECT_EQ(c, shade(m, p));  // a pure function of position
      cs.push_back(c);
      mean += c / 500.0f;
    }
    for (const auto& c : cs) var += (c - mean).squaredNorm() / 500.0;
    EXPECT_GT(var, 0.005) << static_cast<int>(pat);
  }
}

TEST(SynthMeshBuilder, PrimitivesAreClosedOutwardAndFine) {
  // Each primitive alone: every edge <= max edge, and the signed volume (divergence theorem) is
  // positive (outward normals) and close to the analytic volume.
  auto volume = [](const TriangleMesh& m) {
    double v = 0;
    for (const auto& f : m.faces)
      v += m.vertices[f[0]].cast<double>().dot(m.vertices[f[1]].cast<double>().cross(m.vertices[f[2]].cast<double>())) / 6.0;
    return v;
  };
  const double pi = 3.14159265358979323846;
  {
    MeshBuilder b(0.05);
    b.add_aabb(Vec3d(0.1, 0.2, 0.3), Vec3d(0.5, 0.35, 1.0), b.add_material({}));
    EXPECT_NEAR(volume(b.mesh()), 0.4 * 0.15 * 0.7, 1e-6);
  }
  {
    MeshBuilder b(0.05);
    b.add_cylinder(Vec3d(0, 0, 0), Vec3d(0.3, 0.2, 0.5), 0.1, b.add_material({}));
    const double v = volume(b.mesh()), exact = pi * 0.01 * std::sqrt(0.09 + 0.04 + 0.25);
    EXPECT_GT(v, 0.97 * exact);
    EXPECT_LE(v, exact);
  }
  {
    MeshBuilder b(0.05);
    b.add_sphere(Vec3d(1, 2, 3), 0.2, b.add_material({}));
    const double v = volume(b.mesh()), exact = 4.0 / 3.0 * pi * 0.008;
    EXPECT_GT(v, 0.97 * exact);
    EXPECT_LE(v, exact);
  }
  {
    MeshBuilder b(0.05);
    b.add_revolution(Vec3d(0, 0, 0), {{0.0, 0.1}, {0.3, 0.1}}, b.add_material({}));  // a closed cylinder
    const double v = volume(b.mesh()), exact = pi * 0.01 * 0.3;
    EXPECT_GT(v, 0.97 * exact);
    EXPECT_LE(v, exact);
    for (const auto& f : b.mesh().faces)
      for (int k = 0; k < 3; ++k)
        EXPECT_LE((b.mesh().vertices[f[k]] - b.mesh().vertices[f[(k + 1) % 3]]).norm(), 0.05 * (1 + 1e-5));
  }
}

}  // namespace
}  // namespace unislam::synth
