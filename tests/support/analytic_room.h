// A small analytic scene for tracking and mapping tests: the inside of the box [-1, 1]^3 whose
// walls carry a smooth colour pattern, traced exactly into RGB-D frames (no mesh, no noise), a
// few views looking at different walls from near the centre, and a field fitted to those frames
// at their true poses by plain mapping steps (no Mapper, no Tracker: the code under test does
// not build its own fixture).
#pragma once

#include <cmath>
#include <memory>
#include <vector>

#include "core/camera.h"
#include "core/frame.h"
#include "core/rng.h"
#include "core/se3.h"
#include "slam/field/scene_field.h"
#include "slam/render/renderer.h"
#include "slam/tracking/pose.h"

namespace unislam::test {

constexpr double kRoomHalf = 1.0;  // the room is [-1, 1]^3

// 64 x 48 pixels, 70 x 56 degrees field of view.
inline PinholeCamera room_camera() {
  PinholeCamera c;
  c.width = 64;
  c.height = 48;
  c.fx = c.fy = 45;
  c.cx = 31.5;
  c.cy = 23.5;
  return c;
}

// Camera-to-world pose at `eye` looking at `target` (y roughly down the world's y axis).
inline SE3d look_at(const Vec3d& eye, const Vec3d& target) {
  const Vec3d z = (target - eye).normalized();
  const Vec3d x = Vec3d(0, 1, 0).cross(z).normalized();
  SE3d pose = SE3d::Identity();
  pose.linear().col(0) = x;
  pose.linear().col(1) = z.cross(x);
  pose.linear().col(2) = z;
  pose.translation() = eye;
  return pose;
}

// The first wall hit from `o` (inside the room) along `d`: the ray parameter t and the colour.
struct RoomHit {
  double t = 0;
  Vec3d rgb = Vec3d::Zero();
};
inline RoomHit trace_room(const Vec3d& o, const Vec3d& d) {
  RoomHit h;
  h.t = 1e30;
  int axis = 0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) continue;
    const double ta = ((d[a] > 0 ? kRoomHalf : -kRoomHalf) - o[a]) / d[a];
    if (ta < h.t) h.t = ta, axis = a;
  }
  const Vec3d p = o + h.t * d;
  const double s = 0.5 + 0.3 * std::sin(5 * p[(axis + 1) % 3]) * std::cos(4 * p[(axis + 2) % 3]);
  h.rgb = Vec3d(s, 0.3 + 0.2 * axis, 1.0 - s);
  return h;
}

// The exact RGB-D frame of the room seen from `pose` (every pixel valid).
inline RgbdFrame trace_room_frame(const PinholeCamera& cam, const SE3d& pose, int index) {
  RgbdFrame f;
  f.index = index;
  f.color = ImageF(cam.width, cam.height, 3);
  f.depth_m = DepthImage(cam.width, cam.height, 1);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const Vec3d dc = cam.pixel_center_ray(x, y);
      const RoomHit h = trace_room(pose.translation(), pose.linear() * dc);
      for (int c = 0; c < 3; ++c) f.color.at(x, y, c) = static_cast<float>(h.rgb[c]);
      f.depth_m.at(x, y) = static_cast<float>(h.t * dc.z());
    }
  f.has_gt_pose = f.gt_pose_valid = true;
  f.world_from_cam_gt = pose;
  return f;
}

// View k of the room: near the centre, each looking at a different part of the walls, 0.5 rad
// apart (neighbouring views overlap).
inline SE3d room_view(int k) {
  const double a = 0.5 * k;
  return look_at(Vec3d(0.3 * std::cos(a), 0.1 * k, 0.3 * std::sin(a)),
                 Vec3d(std::cos(a + 1.2), -0.1, std::sin(a + 1.2)));
}

// A field over the room (4 cm finest voxels, small tables: fast, the same layout as a run's).
inline field::SceneFieldConfig room_field_config() {
  field::SceneFieldConfig c;
  c.bounds_min_m = {-1.1, -1.1, -1.1};
  c.bounds_max_m = {1.1, 1.1, 1.1};
  c.voxel_m = 0.04;
  c.log2_table_geometry = 14;
  c.log2_table_appearance = 14;
  return c;
}

// Fills `rays` with `n` rays through pixels drawn uniformly from `frame`, at `pose`, with the
// frame's colour and depth as targets.
inline void room_rays(const RgbdFrame& frame, const PinholeCamera& cam, const SE3d& pose, int n, Rng& rng,
                      render::RayBatch<float>* rays, int64_t offset = 0) {
  std::vector<float> dcx(n), dcy(n), dcz(n);
  for (int k = 0; k < n; ++k) {
    const int x = static_cast<int>(rng.uniform_int(cam.width)), y = static_cast<int>(rng.uniform_int(cam.height));
    const Vec3d d = cam.pixel_center_ray(x, y);
    dcx[k] = static_cast<float>(d.x());
    dcy[k] = static_cast<float>(d.y());
    dcz[k] = static_cast<float>(d.z());
    rays->r[offset + k] = frame.color.at(x, y, 0);
    rays->g[offset + k] = frame.color.at(x, y, 1);
    rays->b[offset + k] = frame.color.at(x, y, 2);
    rays->depth[offset + k] = frame.depth_m.at(x, y);
  }
  rays_from_pose(PoseParams::from_se3(pose), dcx.data(), dcy.data(), dcz.data(), n, rays, offset);
}

// `iterations` mapping steps (Adam, the default optimiser) of `rays_per_frame` rays from every
// frame at its true pose.
inline void fit_room_field(field::SceneField<float>* field, field::FieldOptimizer<float>* opt,
                           const std::vector<RgbdFrame>& frames, const PinholeCamera& cam, int iterations,
                           int rays_per_frame, Rng& rng) {
  render::Renderer<float> renderer;
  render::RayBatch<float> rays;
  rays.resize(rays_per_frame * static_cast<int64_t>(frames.size()));
  for (int it = 0; it < iterations; ++it) {
    for (size_t k = 0; k < frames.size(); ++k)
      room_rays(frames[k], cam, frames[k].world_from_cam_gt, rays_per_frame, rng, &rays,
                static_cast<int64_t>(k) * rays_per_frame);
    renderer.mapping_step(field, rays, render::LossConfig::mapping(), rng.next_u64());
    opt->step(field);
  }
}

// The three views room_view(0..2) traced at their true poses into *frames, and *field fitted to
// them: 100 steps of 256 rays per view (about 4.5 s of CPU time), the suites' shared fixture.
inline void fit_room_views(const PinholeCamera& cam, std::vector<RgbdFrame>* frames,
                           std::unique_ptr<field::SceneField<float>>* field) {
  for (int k = 0; k < 3; ++k) frames->push_back(trace_room_frame(cam, room_view(k), k));
  *field = std::make_unique<field::SceneField<float>>(room_field_config(), 1);
  field::FieldOptimizer<float> opt(**field, field::FieldOptimizerConfig());
  Rng rng(2);
  fit_room_field(field->get(), &opt, *frames, cam, 100, 256, rng);
}

}  // namespace unislam::test
