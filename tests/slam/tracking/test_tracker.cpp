// The tracker on a small analytic scene (tests/support/analytic_room.h: a box room traced exactly,
// a field fitted to three views at their true poses): from a pose 2 cm and 1 degree off it comes
// back to the truth and lowers the loss, started at the truth it stays there; with zero
// iterations or no valid depth it returns the start pose untouched; its ray pool and rays
// against a brute-force recomputation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "core/rng.h"
#include "core/se3.h"
#include "slam/tracking/tracker.h"
#include "tests/support/analytic_room.h"

namespace unislam {
namespace {

using field::FieldOptimizer;
using field::FieldOptimizerConfig;
using field::SceneField;

// The pose `truth` moved by `cm` centimetres along a fixed direction and rotated by `deg`
// degrees about a fixed axis (both oblique, so every axis of the pose is off).
SE3d offset_pose(const SE3d& truth, double cm, double deg) {
  SE3d p = truth;
  p.translation() += 0.01 * cm * Vec3d(0.6, -0.48, 0.64);  // unit length
  p.linear() = so3_exp(deg * M_PI / 180 * Vec3d(0.36, 0.8, -0.48)) * truth.linear();
  return p;
}

// The tracking loss at `pose` on a fixed set of pixels of `frame` (the same pixels for every
// pose: the rays are drawn from a generator seeded with `seed`).
double fixed_ray_loss(const SceneField<float>& field, const RgbdFrame& frame, const PinholeCamera& cam,
                      const SE3d& pose, uint64_t seed) {
  render::Renderer<float> renderer;
  render::RayBatch<float> rays;
  rays.resize(2048);
  Rng rng(seed);
  test::room_rays(frame, cam, pose, 2048, rng, &rays);
  return renderer.evaluate_loss(field, rays, render::LossConfig::tracking(), 1, true).loss;
}

// Fits the field once for the suite: 100 steps of 256 rays per view (about 4.5 s of CPU time).
class TrackerOnRoom : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    for (int k = 0; k < 3; ++k) frames_.push_back(test::trace_room_frame(cam_, test::room_view(k), k));
    field_ = std::make_unique<SceneField<float>>(test::room_field_config(), 1);
    FieldOptimizer<float> opt(*field_, FieldOptimizerConfig());
    Rng rng(2);
    test::fit_room_field(field_.get(), &opt, frames_, cam_, 100, 256, rng);
  }
  static void TearDownTestSuite() {
    field_.reset();
    frames_.clear();
  }
  static TrackingOptions config() {
    TrackingOptions c;
    // Adam at the default learning rates moves at most ~2 mm and ~0.1 degrees a step, and without
    // a decaying rate it settles to within a few steps' noise: 100 steps leave room for both.
    c.iterations = 100;
    c.rays = 512;
    return c;
  }
  static inline const PinholeCamera cam_ = test::room_camera();
  static inline std::vector<RgbdFrame> frames_;
  static inline std::unique_ptr<SceneField<float>> field_;
};

TEST_F(TrackerOnRoom, RecoversASmallPoseOffsetAndLowersTheLoss) {
  const SE3d truth = frames_[1].world_from_cam_gt;
  const SE3d start = offset_pose(truth, 2.0, 1.0);
  ASSERT_NEAR(translation_between(truth, start), 0.02, 1e-12);
  ASSERT_NEAR(rotation_angle_between(truth, start) * 180 / M_PI, 1.0, 1e-9);
  Tracker tracker(config());
  render::Renderer<float> renderer;
  Rng rng(7);
  const TrackResult r = tracker.track(*field_, renderer, frames_[1], cam_, start, rng);
  ASSERT_TRUE(r.tracked);
  EXPECT_EQ(r.iterations, 100);
  EXPECT_EQ(r.rays_used, 512);  // every pixel of the traced frame has valid depth
  const double t_err = translation_between(truth, r.world_from_cam);
  const double r_err = rotation_angle_between(truth, r.world_from_cam) * 180 / M_PI;
  const double loss_start = fixed_ray_loss(*field_, frames_[1], cam_, start, 11);
  const double loss_end = fixed_ray_loss(*field_, frames_[1], cam_, r.world_from_cam, 11);
  const double loss_truth = fixed_ray_loss(*field_, frames_[1], cam_, truth, 11);
  std::fprintf(stderr,
               "tracked from 20 mm, 1 deg to %.2f mm, %.3f deg; tracker loss %.5f -> %.5f; fixed-ray loss "
               "%.5f -> %.5f (truth %.5f)\n",
               t_err * 1e3, r_err, r.first_loss, r.best_loss, loss_start, loss_end, loss_truth);
  // Tolerances: a quarter of the offset. Measured over the three views and six seeds each: at
  // most 2.3 mm and 0.11 degrees (the fitted field's own error and Adam's step noise), so the
  // bounds leave a factor of two; a tracker that moved the wrong way or stopped early stays
  // near 20 mm / 1 degree.
  EXPECT_LT(t_err, 0.005);  // 5 mm, from 20 mm
  EXPECT_LT(r_err, 0.25);   // 0.25 degrees, from 1 degree
  // The loss decreases: the tracker's own (best against first iteration, different rays each
  // iteration) and, independently, on one fixed set of rays evaluated at both poses, by at
  // least 10x (measured ~40x: the loss at the start is that of a 2 cm depth error, at the end
  // close to the loss at the truth).
  EXPECT_LT(r.best_loss, r.first_loss);
  EXPECT_LT(loss_end, 0.1 * loss_start);
}

TEST_F(TrackerOnRoom, StartedAtTheTruthStaysThere) {
  const SE3d truth = frames_[2].world_from_cam_gt;
  Tracker tracker(config());
  render::Renderer<float> renderer;
  Rng rng(8);
  const TrackResult r = tracker.track(*field_, renderer, frames_[2], cam_, truth, rng);
  ASSERT_TRUE(r.tracked);
  const double t_err = translation_between(truth, r.world_from_cam);
  const double r_err = rotation_angle_between(truth, r.world_from_cam) * 180 / M_PI;
  std::fprintf(stderr, "tracked from the truth to %.2f mm, %.3f deg\n", t_err * 1e3, r_err);
  // Only the field's own error and Adam's step noise can move it (measured at most 2.3 mm and
  // 0.11 degrees over three views and six seeds): the same bounds as above.
  EXPECT_LT(t_err, 0.005);
  EXPECT_LT(r_err, 0.25);
}

// The early returns need no fitted field: any field, the start pose must come back bit for bit.
TEST(Tracker, ZeroIterationsReturnsTheStartPose) {
  const PinholeCamera cam = test::room_camera();
  const RgbdFrame frame = test::trace_room_frame(cam, test::room_view(0), 0);
  const SceneField<float> field(test::room_field_config(), 1);
  const SE3d start = offset_pose(frame.world_from_cam_gt, 2.0, 1.0);
  TrackingOptions c;
  c.iterations = 0;
  Tracker tracker(c);
  render::Renderer<float> renderer;
  Rng rng(3);
  const Rng before = rng;
  const TrackResult r = tracker.track(field, renderer, frame, cam, start, rng);
  EXPECT_EQ(r.world_from_cam.matrix(), start.matrix());
  EXPECT_FALSE(r.tracked);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.first_loss, 0.0);
  EXPECT_EQ(r.best_loss, 0.0);
  EXPECT_EQ(rng.next_u64(), Rng(before).next_u64());  // no ray was drawn
}

TEST(Tracker, FrameWithoutValidDepthReturnsTheStartPose) {
  const PinholeCamera cam = test::room_camera();
  RgbdFrame frame = test::trace_room_frame(cam, test::room_view(0), 0);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) frame.depth_m.at(x, y) = (x + y) % 2 ? 0.0f : NAN;  // 0 and NaN: invalid
  const SceneField<float> field(test::room_field_config(), 1);
  const SE3d start = offset_pose(frame.world_from_cam_gt, 2.0, 1.0);
  Tracker tracker(TrackingOptions{});
  render::Renderer<float> renderer;
  Rng rng(3);
  const TrackResult r = tracker.track(field, renderer, frame, cam, start, rng);
  EXPECT_EQ(r.world_from_cam.matrix(), start.matrix());
  EXPECT_FALSE(r.tracked);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_TRUE(tracking_pixel_pool(frame, 0).empty());
}

// The ray pool is every valid-depth pixel inside the margin (brute force over the image), and
// each drawn ray starts at the camera centre along the pose's rotation of its pixel's ray, with
// that pixel's colour and depth as targets.
TEST(Tracker, PixelPoolAndRaysMatchTheirDefinitions) {
  const PinholeCamera cam = test::room_camera();
  RgbdFrame frame = test::trace_room_frame(cam, test::room_view(1), 1);
  frame.depth_m.at(10, 7) = 0.0f;
  frame.depth_m.at(3, 3) = NAN;
  frame.depth_m.at(40, 20) = -1.0f;
  const int margin = 4;
  std::vector<uint32_t> want;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const float d = frame.depth_m.at(x, y);
      const bool inside = x >= margin && y >= margin && x < cam.width - margin && y < cam.height - margin;
      if (inside && std::isfinite(d) && d > 0) want.push_back(static_cast<uint32_t>(y * cam.width + x));
    }
  const std::vector<uint32_t> pool = tracking_pixel_pool(frame, margin);
  EXPECT_EQ(pool, want);
  EXPECT_EQ(pool.size(), size_t((64 - 8) * (48 - 8) - 2));  // (10, 7) and (40, 20) lie inside

  const SE3d pose = frame.world_from_cam_gt;
  Rng rng(5);
  render::RayBatch<float> rays;
  std::vector<float> dcx, dcy, dcz;
  draw_frame_rays(frame, cam, pool, 200, PoseParams::from_se3(pose), rng, &rays, &dcx, &dcy, &dcz);
  ASSERT_EQ(rays.size(), 200);
  for (int k = 0; k < 200; ++k) {
    // The pixel from its camera ray (z = 1): x = fx dcx + cx.
    const int x = static_cast<int>(std::lround(dcx[k] * cam.fx + cam.cx));
    const int y = static_cast<int>(std::lround(dcy[k] * cam.fy + cam.cy));
    ASSERT_GE(x, margin);
    ASSERT_GE(y, margin);
    ASSERT_LT(x, cam.width - margin);
    ASSERT_LT(y, cam.height - margin);
    EXPECT_EQ(dcz[k], 1.0f);
    const Vec3d dw = pose.linear() * cam.pixel_center_ray(x, y);
    EXPECT_NEAR(rays.dx[k], dw.x(), 1e-6);
    EXPECT_NEAR(rays.dy[k], dw.y(), 1e-6);
    EXPECT_NEAR(rays.dz[k], dw.z(), 1e-6);
    EXPECT_NEAR(rays.ox[k], pose.translation().x(), 1e-6);
    EXPECT_NEAR(rays.oy[k], pose.translation().y(), 1e-6);
    EXPECT_NEAR(rays.oz[k], pose.translation().z(), 1e-6);
    EXPECT_EQ(rays.depth[k], frame.depth_m.at(x, y));
    EXPECT_EQ(rays.r[k], frame.color.at(x, y, 0));
    EXPECT_EQ(rays.g[k], frame.color.at(x, y, 1));
    EXPECT_EQ(rays.b[k], frame.color.at(x, y, 2));
  }
}

}  // namespace
}  // namespace unislam
