// Camera loops: per-frame motion within the hand-held bounds (except in the burst), loop closure,
// clearance from every surface, burst speed, and views that always see geometry.
#include <gtest/gtest.h>

#include <cmath>

#include "core/raycaster.h"
#include "datasets/synth/path.h"
#include "datasets/synth/scene.h"

namespace unislam::synth {
namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct Built {
  SynthScene scene;
  std::unique_ptr<RayCaster> caster;
};

const Built& scene(const std::string& name) {
  static std::map<std::string, Built> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    SceneOptions o;
    o.name = name;
    o.seed = 1;
    Built b;
    b.scene = make_scene(o).value();
    b.caster = std::make_unique<RayCaster>(b.scene.mesh);
    it = cache.emplace(name, std::move(b)).first;
  }
  return it->second;
}

SynthPath path_for(const std::string& name, int frames, bool burst, uint64_t seed = 1) {
  const Built& b = scene(name);
  PathOptions o;
  o.frames = frames;
  o.seed = seed;
  o.burst = burst;
  auto p = make_path(b.scene, *b.caster, o);
  EXPECT_TRUE(p.ok()) << p.status().message();
  return std::move(p).value();
}

struct Case {
  std::string scene;
  int frames;
};

class PathCase : public ::testing::TestWithParam<Case> {};

TEST_P(PathCase, HandHeldMotionPerFrame) {
  const Case c = GetParam();
  const SynthPath p = path_for(c.scene, c.frames, false);
  ASSERT_EQ(p.world_from_cam.size(), static_cast<size_t>(c.frames));
  double sum_t = 0;
  for (int k = 1; k < c.frames; ++k) {
    const double t = translation_between(p.world_from_cam[k - 1], p.world_from_cam[k]);
    const double r = rotation_angle_between(p.world_from_cam[k - 1], p.world_from_cam[k]);
    EXPECT_GE(t, 0.005) << "frame " << k;
    EXPECT_LE(t, 0.025) << "frame " << k;
    EXPECT_LE(r, 2.0 * kDeg) << "frame " << k;
    sum_t += t;
  }
  const double mean_t = sum_t / (c.frames - 1);
  EXPECT_GE(mean_t, 0.01);
  EXPECT_LE(mean_t, 0.02);
  for (const SE3d& pose : p.world_from_cam) {
    EXPECT_NEAR(pose.linear().determinant(), 1.0, 1e-9);
    EXPECT_LT((pose.linear().transpose() * pose.linear() - Mat3d::Identity()).norm(), 1e-9);
  }
}

TEST_P(PathCase, LoopClosesNearItsStart) {
  const Case c = GetParam();
  const SynthPath p = path_for(c.scene, c.frames, false);
  // The last frame is one normal step before the start.
  EXPECT_LE(translation_between(p.world_from_cam.back(), p.world_from_cam.front()), 0.025);
  EXPECT_LE(rotation_angle_between(p.world_from_cam.back(), p.world_from_cam.front()), 2.0 * kDeg);
  // ... while the path really went somewhere in between.
  double far = 0;
  for (const SE3d& pose : p.world_from_cam) far = std::max(far, translation_between(pose, p.world_from_cam.front()));
  EXPECT_GT(far, 0.05 * c.frames * 0.015);
}

TEST_P(PathCase, ClearOfSurfacesAndAlwaysSeesGeometry) {
  const Case c = GetParam();
  const Built& b = scene(c.scene);
  const SynthPath p = path_for(c.scene, c.frames, false);
  EXPECT_GE(p.min_clearance_m, 0.3);
  PinholeCamera cam;
  cam.width = 32;
  cam.height = 24;
  cam.fx = cam.fy = 26.25;
  cam.cx = 15.5;
  cam.cy = 11.5;
  for (size_t k = 0; k < p.world_from_cam.size(); k += 5) {
    const Vec3f o = p.world_from_cam[k].translation().cast<float>();
    EXPECT_GE(b.caster->closest_point(o).distance, 0.3f) << "frame " << k;
    const CameraRender r = b.caster->render(cam, p.world_from_cam[k]);
    size_t valid = 0;
    for (float d : r.depth_m.data) valid += d > 0.3f && d < 10.0f;
    // Every pixel sees a surface at >= 0.3 m (one edge slip of the ray caster tolerated).
    EXPECT_GE(valid + 1, r.depth_m.pixel_count()) << "frame " << k;
  }
}

TEST_P(PathCase, SameSeedSamePath) {
  const Case c = GetParam();
  const SynthPath a = path_for(c.scene, c.frames, false, 5), b = path_for(c.scene, c.frames, false, 5);
  const SynthPath other = path_for(c.scene, c.frames, false, 6);
  for (size_t k = 0; k < a.world_from_cam.size(); ++k)
    EXPECT_TRUE(a.world_from_cam[k].matrix() == b.world_from_cam[k].matrix());
  EXPECT_GT(translation_between(a.world_from_cam[0], other.world_from_cam[0]) +
                rotation_angle_between(a.world_from_cam[0], other.world_from_cam[0]),
            1e-3);
}

INSTANTIATE_TEST_SUITE_P(Paths, PathCase,
                         ::testing::Values(Case{"room", 40}, Case{"room", 300}, Case{"office", 120},
                                           Case{"office", 300}, Case{"thin", 60}, Case{"thin", 300},
                                           Case{"thin", 900}),
                         [](const auto& info) { return info.param.scene + std::to_string(info.param.frames); });

TEST(SynthPath, BurstIsFastOnlyInsideAndKeepsTheFrameCount) {
  for (const char* name : {"room", "thin"}) {
    const SynthPath p = path_for(name, 120, true);
    ASSERT_EQ(p.world_from_cam.size(), 120u);
    ASSERT_GE(p.burst_begin, 1);
    EXPECT_EQ(p.burst_end - p.burst_begin, 15);
    double normal = 0, fast_min = 1e9;
    int n_normal = 0;
    for (int k = 0; k + 1 < 120; ++k) {
      const double t = translation_between(p.world_from_cam[k], p.world_from_cam[k + 1]);
      const double r = rotation_angle_between(p.world_from_cam[k], p.world_from_cam[k + 1]);
      if (k >= p.burst_begin && k < p.burst_end) {
        fast_min = std::min(fast_min, t);
      } else {
        EXPECT_LE(t, 0.025) << name << " step " << k;
        EXPECT_LE(r, 2.0 * kDeg) << name << " step " << k;
        normal += t;
        ++n_normal;
      }
    }
    normal /= n_normal;
    // 4x speed: each burst step covers 3-5 normal steps (the arc-length parametrisation is exact up
    // to curvature: chords are slightly shorter than arcs).
    EXPECT_GE(fast_min / normal, 3.0) << name;
    // The same loop: the degraded path still closes.
    EXPECT_LE(translation_between(p.world_from_cam.back(), p.world_from_cam.front()), 0.025);
  }
}

TEST(SynthPath, InvalidOptionsAreReported) {
  const Built& b = scene("room");
  PathOptions o;
  o.frames = 1;
  auto p = make_path(b.scene, *b.caster, o);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("frames"), std::string::npos);
  o.frames = 50;
  o.clearance_m = 0.99;  // no loop can stay 1 m from everything at camera height in these rooms
  o.height_m = 0.5;
  p = make_path(b.scene, *b.caster, o);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("clearance"), std::string::npos);
}

TEST(SynthPath, LookRotationUsesOpenCvAxes) {
  // Looking along +x with z up: camera x (right) is world -y, camera y (down) is world -z.
  const Mat3d r = look_rotation(Vec3d(1, 0, 0), 0.0);
  EXPECT_LT((r.col(0) - Vec3d(0, -1, 0)).norm(), 1e-12);
  EXPECT_LT((r.col(1) - Vec3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_LT((r.col(2) - Vec3d(1, 0, 0)).norm(), 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace unislam::synth
