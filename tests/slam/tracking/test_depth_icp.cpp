// The geometric start (slam/tracking/depth_icp.h) on the analytic box room
// (tests/support/analytic_room.h, depth traced exactly): a jump far larger than the
// constant-velocity prediction absorbs is recovered from the previous frame's depth; a view of
// a single plane (a translation along it is unobservable) and an empty reference are refused;
// the pyramid's depth and intrinsics against their definitions.
#include <gtest/gtest.h>

#include <cmath>

#include "core/se3.h"
#include "slam/tracking/depth_icp.h"
#include "tests/support/analytic_room.h"

namespace unislam {
namespace {

PinholeCamera icp_camera() {
  PinholeCamera c;
  c.width = 320;
  c.height = 240;
  c.fx = c.fy = 225;  // 70 x 56 degrees, as test::room_camera()
  c.cx = 159.5;
  c.cy = 119.5;
  return c;
}

SE3d moved(const SE3d& p, double cm, double deg) {
  SE3d q = p;
  q.translation() += 0.01 * cm * Vec3d(0.6, -0.48, 0.64);
  q.linear() = so3_exp(deg * M_PI / 180 * Vec3d(0.36, 0.8, -0.48)) * p.linear();
  return q;
}

TEST(DepthIcp, RecoversAJumpFromThePreviousFramesDepth) {
  const PinholeCamera cam = icp_camera();
  // Views into three corners of the box: three walls in each (a view of one or two walls leaves
  // a direction unconstrained, the next test).
  const Vec3d corners[3] = {{1, 1, 1}, {-1, 0.8, 1}, {1, -1, -1}};
  for (int view = 0; view < 3; ++view) {
    const SE3d ref_pose = test::look_at(Vec3d(0.1 * view, -0.1, 0.05), corners[view]);
    // The jump of a fast-motion burst: 8 cm and 5 degrees between two frames, where the
    // neural tracker's Adam steps (about 2 mm and 0.06 degrees each) cover 1-2 cm in 6 iterations.
    const SE3d truth = moved(ref_pose, 8.0, 5.0);
    const RgbdFrame ref = test::trace_room_frame(cam, ref_pose, 0);
    const RgbdFrame cur = test::trace_room_frame(cam, truth, 1);
    const DepthIcpResult r = align_depth_icp(cur.depth_m, ref.depth_m, cam, ref_pose, ref_pose, DepthIcpOptions{});
    ASSERT_TRUE(r.valid) << "view " << view << ": " << r.why_invalid;
    const double t_err = translation_between(truth, r.world_from_cam);
    const double r_err = rotation_angle_between(truth, r.world_from_cam) * 180 / M_PI;
    std::fprintf(stderr, "view %d: from 80 mm, 5 deg to %.3f mm, %.4f deg in %d steps, inliers %.3f, rmse %.2e m\n",
                 view, t_err * 1e3, r_err, r.iterations, r.inlier_fraction, r.rmse_m);
    // Exact depth, so the only error left is the association's pixel rounding at the finest
    // level (320x240 here): bounds of 2 mm and 0.1 degrees, 40x and 50x below the jump.
    EXPECT_LT(t_err, 0.002);
    EXPECT_LT(r_err, 0.1);
    EXPECT_GT(r.inlier_fraction, 0.8);  // most of the frame overlaps the previous one
  }
}

// DepthIcpOptions::agree_*: a frame where the start is right (no motion) stops before the finest
// level, not valid, with the coarse estimate at the start; the same frame with the keys at 0,
// and a jump larger than them, run every level and are valid.
TEST(DepthIcp, AStartTheCoarseLevelsConfirmSkipsTheFinestLevel) {
  const PinholeCamera cam = icp_camera();
  const SE3d pose = test::look_at(Vec3d(0.1, -0.1, 0.05), Vec3d(1, 1, 1));
  const RgbdFrame frame = test::trace_room_frame(cam, pose, 0);
  DepthIcpOptions agree;
  agree.agree_m = 0.005;
  agree.agree_deg = 0.5;
  const DepthIcpResult skipped = align_depth_icp(frame.depth_m, frame.depth_m, cam, pose, pose, agree);
  EXPECT_TRUE(skipped.agrees_with_start);
  EXPECT_FALSE(skipped.valid);
  EXPECT_LT(translation_between(skipped.world_from_cam, pose), 0.005);
  const DepthIcpResult full = align_depth_icp(frame.depth_m, frame.depth_m, cam, pose, pose, DepthIcpOptions{});
  EXPECT_FALSE(full.agrees_with_start);
  EXPECT_TRUE(full.valid);
  // Fewer steps when the finest level is skipped (every level takes at least one).
  EXPECT_LT(skipped.iterations, full.iterations);
  const SE3d truth = moved(pose, 8.0, 5.0);
  const RgbdFrame jumped = test::trace_room_frame(cam, truth, 1);
  const DepthIcpResult far = align_depth_icp(jumped.depth_m, frame.depth_m, cam, pose, pose, agree);
  EXPECT_FALSE(far.agrees_with_start);
  ASSERT_TRUE(far.valid) << far.why_invalid;
  EXPECT_LT(translation_between(truth, far.world_from_cam), 0.002);
}

TEST(DepthIcp, AViewOfOnePlaneIsDegenerate) {
  // Close to a wall, looking straight at it: only the wall is in view, so a translation in the
  // wall's plane and a rotation about its normal leave every residual unchanged.
  const PinholeCamera cam = icp_camera();
  const SE3d ref_pose = test::look_at(Vec3d(0, 0, 0.7), Vec3d(0, 0, 1));
  const RgbdFrame ref = test::trace_room_frame(cam, ref_pose, 0);
  SE3d cur_pose = ref_pose;
  cur_pose.translation() += Vec3d(0.02, 0, 0);
  const RgbdFrame cur = test::trace_room_frame(cam, cur_pose, 1);
  const DepthIcpResult r = align_depth_icp(cur.depth_m, ref.depth_m, cam, ref_pose, ref_pose, DepthIcpOptions{});
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.why_invalid, "degenerate geometry");
  EXPECT_TRUE(r.world_from_cam.isApprox(ref_pose));  // the start, untouched
}

TEST(DepthIcp, AnEmptyReferenceGivesNoCorrespondence) {
  const PinholeCamera cam = icp_camera();
  const SE3d pose = test::room_view(1);
  const RgbdFrame cur = test::trace_room_frame(cam, pose, 1);
  const DepthImage empty(cam.width, cam.height, 1, 0.0f);
  const DepthIcpResult r = align_depth_icp(cur.depth_m, empty, cam, pose, pose, DepthIcpOptions{});
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.why_invalid, "too few correspondences");
  const DepthImage other_size(cam.width / 2, cam.height / 2, 1, 1.0f);
  EXPECT_FALSE(align_depth_icp(cur.depth_m, other_size, cam, pose, pose, DepthIcpOptions{}).valid);
}

TEST(DepthIcp, PyramidDepthAndIntrinsicsFollowTheirDefinitions) {
  DepthImage d(4, 2, 1, 0.0f);
  // Block (0, 0): 1.00, 1.02, 1.01, invalid -> mean 1.01. Block (1, 0): 1.0 and 2.0 (a depth
  // edge, 100 % apart) -> the nearer, 1.0.
  d.at(0, 0) = 1.00f;
  d.at(1, 0) = 1.02f;
  d.at(0, 1) = 1.01f;
  d.at(2, 0) = 1.0f;
  d.at(3, 1) = 2.0f;
  const DepthImage h = downsample_depth(d, 0.05);
  ASSERT_EQ(h.width, 2);
  ASSERT_EQ(h.height, 1);
  EXPECT_NEAR(h.at(0, 0), 1.01f, 1e-6);
  EXPECT_FLOAT_EQ(h.at(1, 0), 1.0f);
  EXPECT_FLOAT_EQ(downsample_depth(DepthImage(2, 2, 1, 0.0f), 0.05).at(0, 0), 0.0f);
  // A point seen at the centre of a 2x2 block projects to the centre of the coarse pixel.
  const PinholeCamera cam = icp_camera();
  const PinholeCamera c2 = downsample_camera(cam);
  const Vec3d p = cam.unproject(10.5, 20.5, 2.0);  // between input pixels 10, 11 and 20, 21
  EXPECT_NEAR(c2.fx * p.x() / p.z() + c2.cx, 5.0, 1e-12);
  EXPECT_NEAR(c2.fy * p.y() / p.z() + c2.cy, 10.0, 1e-12);
}

TEST(DepthIcp, OptionsAreValidatedNamingTheKey) {
  DepthIcpOptions o;
  o.levels = 0;
  EXPECT_NE(o.Check().message().find("tracking.icp.levels"), std::string::npos);
  o = DepthIcpOptions{};
  o.min_distance_m = 1.0;  // above max_distance_m
  EXPECT_NE(o.Check().message().find("tracking.icp.min_distance_m"), std::string::npos);
  o = DepthIcpOptions{};
  o.agree_deg = -1;
  EXPECT_NE(o.Check().message().find("tracking.icp.agree_deg"), std::string::npos);
  EXPECT_TRUE(DepthIcpOptions{}.Check().ok());
}

}  // namespace
}  // namespace unislam
