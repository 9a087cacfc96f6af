// The mapper's bundle adjustment on a small analytic scene (a box room, frames traced exactly):
// a keyframe whose stored pose is off moves towards its true pose, the first keyframe never
// moves (it fixes the gauge), and with pose optimisation off no pose changes.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.h"
#include "core/se3.h"
#include "slam/mapping/mapper.h"

namespace unislam {
namespace {

constexpr double kRoom = 1.0;  // interior of [-1, 1]^3

PinholeCamera camera() {
  PinholeCamera c;
  c.width = 64;
  c.height = 48;
  c.fx = c.fy = 45;
  c.cx = 31.5;
  c.cy = 23.5;
  return c;
}

SE3d look_at(const Vec3d& eye, const Vec3d& target) {
  const Vec3d z = (target - eye).normalized();
  const Vec3d x = Vec3d(0, 1, 0).cross(z).normalized();
  SE3d pose = SE3d::Identity();
  pose.linear().col(0) = x;
  pose.linear().col(1) = z.cross(x);
  pose.linear().col(2) = z;
  pose.translation() = eye;
  return pose;
}

// Exact RGB-D frame of the room's walls (a colour pattern per face) seen from `pose`.
RgbdFrame trace_frame(const PinholeCamera& cam, const SE3d& pose, int index) {
  RgbdFrame f;
  f.index = index;
  f.color = ImageF(cam.width, cam.height, 3);
  f.depth_m = DepthImage(cam.width, cam.height, 1);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const Vec3d dc = cam.pixel_center_ray(x, y);
      const Vec3d o = pose.translation(), d = pose.linear() * dc;
      double t = 1e30;
      int axis = 0;
      for (int a = 0; a < 3; ++a) {
        if (std::abs(d[a]) < 1e-12) continue;
        const double ta = ((d[a] > 0 ? kRoom : -kRoom) - o[a]) / d[a];
        if (ta < t) t = ta, axis = a;
      }
      const Vec3d p = o + t * d;
      const double s = 0.5 + 0.3 * std::sin(5 * p[(axis + 1) % 3]) * std::cos(4 * p[(axis + 2) % 3]);
      f.color.at(x, y, 0) = static_cast<float>(s);
      f.color.at(x, y, 1) = static_cast<float>(0.3 + 0.2 * axis);
      f.color.at(x, y, 2) = static_cast<float>(1.0 - s);
      f.depth_m.at(x, y) = static_cast<float>(t * dc.z());
    }
  return f;
}

field::SceneFieldConfig field_config() {
  field::SceneFieldConfig c;
  c.bounds_min_m = {-1.1, -1.1, -1.1};
  c.bounds_max_m = {1.1, 1.1, 1.1};
  c.voxel_m = 0.04;
  c.log2_table_geometry = 14;
  c.log2_table_appearance = 14;
  return c;
}

struct MappedRoom {
  PinholeCamera cam = camera();
  std::vector<SE3d> truth;
  std::vector<RgbdFrame> frames;
  field::SceneField<float> field{field_config(), 1};
  field::FieldOptimizer<float> opt{field, field::FieldOptimizerConfig()};
  render::Renderer<float> renderer;
  KeyframeDatabase kfs{0.3};
  Rng rng{4};

  // Three views; the field is first fitted with poses fixed at the truth.
  MappedRoom() {
    for (int k = 0; k < 3; ++k) {
      const double a = 0.5 * k;
      truth.push_back(look_at(Vec3d(0.3 * std::cos(a), 0.1 * k, 0.3 * std::sin(a)),
                              Vec3d(std::cos(a + 1.2), -0.1, std::sin(a + 1.2))));
      frames.push_back(trace_frame(cam, truth.back(), k));
      kfs.add(frames.back(), truth.back(), rng);
    }
    MapperConfig mc;
    mc.rays = 1024;
    mc.optimize_poses = false;
    Mapper fit(mc);
    fit.run(&field, &opt, renderer, &kfs, {0, 1, 2}, nullptr, nullptr, false, cam, 150, rng);
  }
};

SE3d perturbed(const SE3d& pose) {
  SE3d p = pose;
  p.translation() += Vec3d(0.02, -0.015, 0.01);
  p.linear() = so3_exp(Vec3d(0.0, 0.02, 0.01)) * pose.linear();
  return p;
}

TEST(Mapper, BundleAdjustmentMovesAPerturbedKeyframeAndNeverTheFirst) {
  MappedRoom s;
  const SE3d start = perturbed(s.truth[2]);
  s.kfs[2].world_from_cam = start;
  const SE3d first = s.kfs[0].world_from_cam;
  MapperConfig mc;
  mc.rays = 1024;
  mc.lr_pose = 1e-3;
  Mapper ba(mc);
  const MapResult r = ba.run(&s.field, &s.opt, s.renderer, &s.kfs, {0, 1, 2}, nullptr, nullptr, false,
                             s.cam, 60, s.rng);
  EXPECT_EQ(r.poses_optimized, 2);  // keyframes 1 and 2; keyframe 0 fixes the gauge
  EXPECT_TRUE(s.kfs[0].world_from_cam.isApprox(first, 0.0)) << "the first keyframe moved";
  const double t_before = translation_between(s.truth[2], start);
  const double t_after = translation_between(s.truth[2], s.kfs[2].world_from_cam);
  const double r_before = rotation_angle_between(s.truth[2], start);
  const double r_after = rotation_angle_between(s.truth[2], s.kfs[2].world_from_cam);
  std::fprintf(stderr, "perturbed keyframe: %.2f -> %.2f mm, %.3f -> %.3f deg\n", t_before * 1e3,
               t_after * 1e3, r_before * 180 / M_PI, r_after * 180 / M_PI);
  EXPECT_LT(t_after, 0.6 * t_before);
  EXPECT_LT(r_after, r_before);
}

TEST(Mapper, WithoutPoseOptimisationNoPoseChanges) {
  MappedRoom s;
  s.kfs[2].world_from_cam = perturbed(s.truth[2]);
  std::vector<SE3d> before;
  for (size_t k = 0; k < s.kfs.size(); ++k) before.push_back(s.kfs[k].world_from_cam);
  MapperConfig mc;
  mc.rays = 1024;
  mc.optimize_poses = false;
  Mapper m(mc);
  const MapResult r = m.run(&s.field, &s.opt, s.renderer, &s.kfs, {0, 1, 2}, nullptr, nullptr, false, s.cam, 20, s.rng);
  EXPECT_EQ(r.poses_optimized, 0);
  for (size_t k = 0; k < s.kfs.size(); ++k)
    EXPECT_TRUE(s.kfs[k].world_from_cam.isApprox(before[k], 0.0)) << "keyframe " << k;
}

}  // namespace
}  // namespace unislam
