// Co-visibility scores against geometric expectations, and the BA window rules.
#include <gtest/gtest.h>

#include "slam/mapping/covisibility.h"

namespace unislam {
namespace {

PinholeCamera cam() {
  PinholeCamera c;
  c.width = 160;
  c.height = 120;
  c.fx = c.fy = 100;
  c.cx = 79.5;
  c.cy = 59.5;
  return c;
}

// Valid depth only in a central window [x0, x1) x [y0, y1).
RgbdFrame frame_with_depth_window(int x0, int x1, int y0, int y1, float depth) {
  RgbdFrame f;
  f.color = ImageF(160, 120, 3, 0.5f);
  f.depth_m = DepthImage(160, 120, 1, 0.0f);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) f.depth_m.at(x, y) = depth;
  return f;
}

TEST(Covisibility, SamePoseSeesEveryPointOfInteriorPixels) {
  const RgbdFrame f = frame_with_depth_window(40, 120, 30, 90, 2.0f);
  Rng rng(3);
  CovisibilityOptions opt;
  const SE3d pose = se3_from_quat_trans(Quatd(Eigen::AngleAxisd(0.3, Vec3d(0, 1, 0))), Vec3d(1, 2, 3));
  const auto pts = covisibility_points(f, cam(), pose, opt, rng);
  ASSERT_EQ(pts.size(), 50u * 8u);
  EXPECT_DOUBLE_EQ(covisibility_score(pts, cam(), pose, opt), 1.0);
  // Points lie on the rays in [0.8 d, d + 0.5]: their depth in the camera spans that range.
  const SE3d cam_from_world = inverse(pose);
  double zmin = 1e9, zmax = -1e9;
  for (const auto& p : pts) {
    const double z = (cam_from_world * p).z();
    zmin = std::min(zmin, z);
    zmax = std::max(zmax, z);
  }
  EXPECT_NEAR(zmin, 1.6, 1e-9);
  EXPECT_NEAR(zmax, 2.5, 1e-9);
}

TEST(Covisibility, OppositeViewSeesNothing) {
  const RgbdFrame f = frame_with_depth_window(40, 120, 30, 90, 2.0f);
  Rng rng(3);
  CovisibilityOptions opt;
  const auto pts = covisibility_points(f, cam(), SE3d::Identity(), opt, rng);
  SE3d back = SE3d::Identity();
  back.linear() = Eigen::AngleAxisd(M_PI, Vec3d::UnitY()).toRotationMatrix();
  EXPECT_DOUBLE_EQ(covisibility_score(pts, cam(), back, opt), 0.0);
}

TEST(Covisibility, SidewaysShiftMatchesTheAnalyticFraction) {
  // All valid pixels in one column x = 100 at depth 2; points at depths z in [1.6, 2.5].
  // A keyframe moved by +b along x sees a point at u = fx (X - b)/z + cx; it is inside the border
  // when u >= 20. With X = (100 - 79.5) z / fx: u = 100 - fx b / z. For b = 0.5: u >= 20 iff
  // z >= 0.625, true for all points; for b = 1.5: u >= 20 iff z >= 1.875.
  const RgbdFrame f = frame_with_depth_window(100, 101, 30, 90, 2.0f);
  Rng rng(4);
  CovisibilityOptions opt;
  opt.points_per_ray = 10;
  const auto pts = covisibility_points(f, cam(), SE3d::Identity(), opt, rng);
  SE3d kf = SE3d::Identity();
  kf.translation() = Vec3d(0.5, 0, 0);
  EXPECT_DOUBLE_EQ(covisibility_score(pts, cam(), kf, opt), 1.0);
  kf.translation() = Vec3d(1.5, 0, 0);
  // Depths 1.6 + 0.1 k, k = 0..9: k >= 3 (z >= 1.9) pass, 7 of 10.
  EXPECT_NEAR(covisibility_score(pts, cam(), kf, opt), 0.7, 1e-12);
}

TEST(Covisibility, FrameWithoutDepthScoresZero) {
  const RgbdFrame f = frame_with_depth_window(0, 0, 0, 0, 1.0f);
  Rng rng(1);
  CovisibilityOptions opt;
  const auto pts = covisibility_points(f, cam(), SE3d::Identity(), opt, rng);
  EXPECT_TRUE(pts.empty());
  EXPECT_EQ(covisibility_score(pts, cam(), SE3d::Identity(), opt), 0.0);
}

TEST(BaWindows, LocalWindowTakesTheMostCovisibleInKeyframeOrder) {
  const std::vector<double> scores = {0.1, 0.9, 0.5, 0.9, 0.0, 0.7};
  EXPECT_EQ(select_local_window(scores, 4), (std::vector<int>{1, 3, 5}));
  EXPECT_TRUE(select_local_window(scores, 1).empty());
  // Ties go to the more recent keyframe: both 0.9s (0 and 3), then of the two 0.5s keyframe 6.
  EXPECT_EQ(select_local_window({0.9, 0.5, 0.2, 0.9, 0.1, 0.2, 0.5}, 4), (std::vector<int>{0, 3, 6}));
}

// Only keyframes that overlap the current frame enter the window (paper 3.4): a window larger
// than the overlap list is not padded with keyframes of score 0, which would make local BA
// global.
TEST(BaWindows, LocalWindowDropsKeyframesThatDoNotOverlap) {
  const std::vector<double> scores = {0.1, 0.9, 0.5, 0.9, 0.0, 0.7, 0.0};
  EXPECT_EQ(select_local_window(scores, 20), (std::vector<int>{0, 1, 2, 3, 5}));
  EXPECT_EQ(select_local_window(scores, 6), (std::vector<int>{0, 1, 2, 3, 5}));
  EXPECT_EQ(select_local_window(scores, 5), (std::vector<int>{1, 2, 3, 5}));
  EXPECT_TRUE(select_local_window({0.0, 0.0, 0.0}, 20).empty());
  EXPECT_TRUE(select_local_window({}, 20).empty());
}

// mapping.local_window_overlap_only = false (the project's earlier rule): the highest scores fill
// the window even at 0, the more recent keyframe first among the zeros.
TEST(BaWindows, WithoutTheOverlapRuleZeroScoresFillTheWindow) {
  const std::vector<double> scores = {0.1, 0.9, 0.5, 0.9, 0.0, 0.7, 0.0};
  EXPECT_EQ(select_local_window(scores, 20, false), (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(select_local_window(scores, 7, false), (std::vector<int>{0, 1, 2, 3, 5, 6}));
  EXPECT_EQ(select_local_window({0.0, 0.0, 0.0}, 3, false), (std::vector<int>{1, 2}));
  EXPECT_EQ(select_local_window(scores, 5, false), select_local_window(scores, 5, true));
}

TEST(BaWindows, LoopNeedsAnOldEnoughKeyframeAboveTheThreshold) {
  KeyframeDatabase db;
  Rng rng(1);
  RgbdFrame f = frame_with_depth_window(0, 4, 0, 4, 1.0f);
  for (int idx : {0, 4, 8, 150, 200}) {
    f.index = idx;
    db.add(f, SE3d::Identity(), rng);
  }
  // Keyframe 4 (frame 200) is too recent at frame 250; keyframe 1 (frame 4) is old and above 0.95.
  const std::vector<double> scores = {0.94, 0.97, 0.96, 0.5, 0.99};
  const LoopCandidate loop = detect_loop(scores, db, 250, 0.95, 100);
  ASSERT_TRUE(loop.found);
  EXPECT_EQ(loop.keyframe, 1);
  EXPECT_EQ(loop_window(loop, db), (std::vector<int>{1, 2, 3, 4}));
  EXPECT_FALSE(detect_loop({0.5, 0.6, 0.7, 0.8, 0.99}, db, 250, 0.95, 100).found);
}

}  // namespace
}  // namespace unislam
