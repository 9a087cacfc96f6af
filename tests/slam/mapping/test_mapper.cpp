// The mapper on a small analytic scene (tests/support/analytic_room.h: a box room, frames traced
// exactly): it lowers the rendering loss on its frames; in bundle adjustment a keyframe or
// current frame whose pose is off moves towards its true pose while the window's oldest pose
// (the first keyframe in global BA, the gauge) and a first current frame never move; with pose
// optimisation off, or zero iterations, no pose changes; every frame of the window gets an
// equal share of the rays.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "core/se3.h"
#include "slam/mapping/mapper.h"
#include "tests/support/analytic_room.h"

namespace unislam {
namespace {

using field::FieldOptimizer;
using field::FieldOptimizerConfig;
using field::SceneField;

// A mapping call over `window` without a current frame.
MapRequest window_request(std::vector<int> window, int iterations) {
  MapRequest req;
  req.window = std::move(window);
  req.iterations = iterations;
  return req;
}

// A mapping call over `window` and the current frame `frame` at world_from_current.
MapRequest current_request(std::vector<int> window, const RgbdFrame& frame, const SE3d& world_from_current,
                           int iterations, bool fix_current_pose = false) {
  MapRequest req = window_request(std::move(window), iterations);
  req.current = &frame;
  req.world_from_current = world_from_current;
  req.fix_current_pose = fix_current_pose;
  return req;
}

// Three keyframes of the room at their true poses.
struct MappedRoom {
  PinholeCamera cam = test::room_camera();
  std::vector<SE3d> truth;
  std::vector<RgbdFrame> frames;
  SceneField<float> field{test::room_field_config(), 1};
  FieldOptimizer<float> opt{field, FieldOptimizerConfig()};
  KeyframeDatabase kfs{0.3};
  Rng rng{4};

  MappedRoom() {
    for (int k = 0; k < 3; ++k) {
      truth.push_back(test::room_view(k));
      frames.push_back(test::trace_room_frame(cam, truth.back(), k));
      kfs.add(frames.back(), truth.back(), rng);
    }
  }
  // Fits the field with every pose fixed at the truth.
  void fit(int iterations) {
    MappingOptions mc;
    mc.rays = 1024;
    Mapper m(mc, /*optimize_poses=*/false);
    render::Renderer<float> renderer;
    m.run({field, opt, renderer, kfs, cam, rng}, window_request({0, 1, 2}, iterations));
  }
};

SE3d perturbed(const SE3d& pose) {  // 2.7 cm and 1.3 degrees off
  SE3d p = pose;
  p.translation() += Vec3d(0.02, -0.015, 0.01);
  p.linear() = so3_exp(Vec3d(0.0, 0.02, 0.01)) * pose.linear();
  return p;
}

// The mapping loss and the mean absolute depth error on a fixed set of rays of every frame at its
// true pose (drawn from a generator seeded with `seed`: the same rays before and after).
struct HeldOut {
  double loss = 0, depth_err = 0;
};
HeldOut held_out(const MappedRoom& s, uint64_t seed) {
  const int per_frame = 512;
  render::RayBatch<float> rays;
  rays.resize(per_frame * static_cast<int64_t>(s.frames.size()));
  Rng rng(seed);
  for (size_t k = 0; k < s.frames.size(); ++k)
    test::room_rays(s.frames[k], s.cam, s.truth[k], per_frame, rng, &rays, static_cast<int64_t>(k) * per_frame);
  render::Renderer<float> renderer;
  HeldOut h;
  h.loss = renderer.evaluate_loss(s.field, rays, render::LossConfig::mapping(), 1, false).loss;
  render::RayRenders<float> out;
  const uint64_t jitter = 1;
  renderer.render_rays(s.field, rays, &out, &jitter);
  for (int64_t i = 0; i < rays.size(); ++i) h.depth_err += std::abs(out.depth[i] - rays.depth[i]);
  h.depth_err /= static_cast<double>(rays.size());
  return h;
}

// The room fitted once for the suite (150 mapping iterations of 1024 rays, poses at the truth);
// each test works on its own copy.
class MapperOnRoom : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fitted_ = std::make_unique<MappedRoom>();
    fitted_->fit(150);
  }
  static void TearDownTestSuite() { fitted_.reset(); }
  static inline std::unique_ptr<MappedRoom> fitted_;
};

TEST_F(MapperOnRoom, BundleAdjustmentMovesAPerturbedKeyframeAndNeverTheFirst) {
  MappedRoom s = *fitted_;
  const SE3d start = perturbed(s.truth[2]);
  s.kfs[2].world_from_cam = start;
  const SE3d first = s.kfs[0].world_from_cam;
  MappingOptions mc;
  mc.rays = 1024;
  mc.lr_pose = 1e-3;
  Mapper ba(mc, /*optimize_poses=*/true);
  render::Renderer<float> renderer;
  const MapResult r = ba.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, window_request({0, 1, 2}, 60));
  EXPECT_EQ(r.iterations, 60);
  EXPECT_EQ(r.poses_optimized, 2);  // keyframes 1 and 2; keyframe 0 fixes the gauge
  EXPECT_EQ(s.kfs[0].world_from_cam.matrix(), first.matrix()) << "the first keyframe moved";
  const double t_before = translation_between(s.truth[2], start);
  const double t_after = translation_between(s.truth[2], s.kfs[2].world_from_cam);
  const double r_before = rotation_angle_between(s.truth[2], start);
  const double r_after = rotation_angle_between(s.truth[2], s.kfs[2].world_from_cam);
  const double t_kf1 = translation_between(s.truth[1], s.kfs[1].world_from_cam);
  const double r_kf1 = rotation_angle_between(s.truth[1], s.kfs[1].world_from_cam);
  std::fprintf(stderr, "perturbed keyframe: %.2f -> %.2f mm, %.3f -> %.3f deg; keyframe 1 (at the truth): %.2f mm, %.3f deg\n",
               t_before * 1e3, t_after * 1e3, r_before * 180 / M_PI, r_after * 180 / M_PI, t_kf1 * 1e3,
               r_kf1 * 180 / M_PI);
  // The map is refitted at the same time and the perturbed keyframe pulls it too, so the pose
  // does not come all the way back in 60 steps: measured 26.9 -> 11.9 mm, 1.28 -> 0.36 degrees
  // (the bound leaves 30 %). Keyframe 1, which started at its truth, is pulled along by about
  // 7 mm; that is printed, not asserted (no analytic bound).
  EXPECT_LT(t_after, 0.6 * t_before);
  EXPECT_LT(r_after, r_before);
}

// A local window is anchored by its oldest pose (docs/method.md, "One mapping call"): here the
// window is keyframes 2 and 1 (in that order) and the current frame, all three perturbed;
// keyframe 1, the oldest, comes back bit for bit while keyframe 2 and the current frame move
// towards their true poses. Keyframe 0 is not in the window and is not touched either.
TEST_F(MapperOnRoom, TheOldestPoseOfALocalWindowIsHeld) {
  MappedRoom s = *fitted_;
  const SE3d kf1 = perturbed(s.truth[1]), kf2 = perturbed(s.truth[2]), current_start = perturbed(s.truth[0]);
  s.kfs[1].world_from_cam = kf1;
  s.kfs[2].world_from_cam = kf2;
  const SE3d kf0 = s.kfs[0].world_from_cam;
  const SE3d current = current_start;
  MappingOptions mc;
  mc.rays = 1024;
  Mapper ba(mc, /*optimize_poses=*/true);
  render::Renderer<float> renderer;
  const MapResult r = ba.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({2, 1}, s.frames[0], current, 30));
  EXPECT_EQ(r.poses_optimized, 2);  // keyframe 2 and the current frame
  EXPECT_EQ(s.kfs[1].world_from_cam.matrix(), kf1.matrix()) << "the window's oldest keyframe moved";
  EXPECT_EQ(s.kfs[0].world_from_cam.matrix(), kf0.matrix()) << "a keyframe outside the window moved";
  EXPECT_NE(s.kfs[2].world_from_cam.matrix(), kf2.matrix());
  EXPECT_NE(r.world_from_current.matrix(), current_start.matrix());
  EXPECT_LT(translation_between(s.truth[2], s.kfs[2].world_from_cam), translation_between(s.truth[2], kf2));
  EXPECT_LT(translation_between(s.truth[0], r.world_from_current), translation_between(s.truth[0], current_start));
}

// mapping.fix_window_oldest = false (the project's earlier rule): only keyframe 0 is held, so
// the same local window as above floats: keyframe 1 moves too, towards its true pose.
TEST_F(MapperOnRoom, WithoutTheAnchorRuleOnlyKeyframeZeroIsHeld) {
  MappedRoom s = *fitted_;
  const SE3d kf1 = perturbed(s.truth[1]), kf2 = perturbed(s.truth[2]), current_start = perturbed(s.truth[0]);
  s.kfs[1].world_from_cam = kf1;
  s.kfs[2].world_from_cam = kf2;
  SE3d current = current_start;
  MappingOptions mc;
  mc.rays = 1024;
  mc.fix_window_oldest = false;
  Mapper ba(mc, /*optimize_poses=*/true);
  render::Renderer<float> renderer;
  MapResult r = ba.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({2, 1}, s.frames[0], current, 30));
  current = r.world_from_current;
  EXPECT_EQ(r.poses_optimized, 3);
  EXPECT_LT(translation_between(s.truth[1], s.kfs[1].world_from_cam), translation_between(s.truth[1], kf1));
  // Keyframe 0 stays held in a global window, and a window of the current frame alone moves it.
  const SE3d kf0 = s.kfs[0].world_from_cam;
  r = ba.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({0, 1, 2}, s.frames[0], current, 3));
  current = r.world_from_current;
  EXPECT_EQ(r.poses_optimized, 3);
  EXPECT_EQ(s.kfs[0].world_from_cam.matrix(), kf0.matrix());
  const SE3d before = current;
  r = ba.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({}, s.frames[0], current, 3));
  EXPECT_EQ(r.poses_optimized, 1);
  EXPECT_NE(r.world_from_current.matrix(), before.matrix());
}

// With no keyframe in the window the current frame is the window's oldest pose and is held: the
// call maps the field around it and moves no pose.
TEST_F(MapperOnRoom, AWindowOfTheCurrentFrameAloneHoldsItsPose) {
  MappedRoom s = *fitted_;
  const SE3d start = perturbed(s.truth[1]);
  const SE3d current = start;
  MappingOptions mc;
  mc.rays = 256;
  Mapper ba(mc, /*optimize_poses=*/true);
  render::Renderer<float> renderer;
  const std::vector<float> params = s.field.params();
  const MapResult r = ba.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({}, s.frames[1], current, 3));
  EXPECT_EQ(r.iterations, 3);
  EXPECT_EQ(r.poses_optimized, 0);
  EXPECT_EQ(r.world_from_current.matrix(), start.matrix());
  EXPECT_NE(s.field.params(), params);  // the field was mapped
}

// MapRequest::current_pixels: the current frame's rays come only from the listed pixels. A frame
// whose left half has a non-finite colour, mapped alone at its true pose: listing the right half
// only, no iteration meets a non-finite loss; without the list every iteration draws left-half
// pixels and is skipped. An empty list gives the current frame no rays at all.
TEST_F(MapperOnRoom, TheCurrentFrameDrawsOnlyFromItsListedPixels) {
  const PinholeCamera& cam = fitted_->cam;
  RgbdFrame frame = fitted_->frames[0];
  std::vector<uint32_t> right_half;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      if (x < cam.width / 2) {
        frame.color.at(x, y, 0) = std::numeric_limits<float>::quiet_NaN();
      } else {
        right_half.push_back(static_cast<uint32_t>(y * cam.width + x));
      }
    }
  MappingOptions mc;
  mc.rays = 256;
  Mapper m(mc, /*optimize_poses=*/false);
  render::Renderer<float> renderer;
  auto map = [&](const std::vector<uint32_t>* pixels) {
    MappedRoom s = *fitted_;
    MapRequest req = current_request({}, frame, s.truth[0], 10, /*fix_current_pose=*/true);
    req.current_pixels = pixels;
    const std::vector<float> params = s.field.params();
    const MapResult r = m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, req);
    return std::pair{r, s.field.params() != params};
  };
  const auto [listed, listed_moved] = map(&right_half);
  EXPECT_EQ(listed.current_rays, 10 * 256);
  EXPECT_EQ(listed.skipped_nonfinite_steps, 0);
  EXPECT_TRUE(listed_moved);
  const auto [all, all_moved] = map(nullptr);
  EXPECT_EQ(all.skipped_nonfinite_steps, 10);
  EXPECT_FALSE(all_moved);
  const std::vector<uint32_t> none;
  const auto [empty, empty_moved] = map(&none);
  EXPECT_EQ(empty.current_rays, 0);
  EXPECT_FALSE(empty_moved);  // no frame to draw from: nothing mapped
}

// MapRequest::fix_current_pose holds the current pose even where it would move (a window with
// keyframes, pose optimisation on): it comes back bit for bit while the window's newer keyframe
// moves; the same call without the flag moves it. A call without a current frame reports the
// request's pose (identity) back.
TEST_F(MapperOnRoom, AFixedCurrentPoseIsHeldWhileTheWindowMoves) {
  MappingOptions mc;
  mc.rays = 512;
  Mapper ba(mc, /*optimize_poses=*/true);
  render::Renderer<float> renderer;
  for (const bool fix : {true, false}) {
    MappedRoom s = *fitted_;
    const SE3d kf2 = perturbed(s.truth[2]);
    s.kfs[2].world_from_cam = kf2;
    const SE3d start = perturbed(s.truth[0]);
    const MapResult r = ba.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng},
                               current_request({1, 2}, s.frames[0], start, 5, /*fix_current_pose=*/fix));
    EXPECT_EQ(r.iterations, 5);
    EXPECT_EQ(r.poses_optimized, fix ? 1 : 2) << "fix " << fix;  // keyframe 2 (and the current frame)
    EXPECT_NE(s.kfs[2].world_from_cam.matrix(), kf2.matrix());
    EXPECT_EQ(r.world_from_current.matrix() == start.matrix(), fix) << "fix " << fix;
    EXPECT_GT(r.elapsed_s, 0.0);
  }
  MappedRoom s = *fitted_;
  const MapResult r = ba.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, window_request({0, 1, 2}, 2));
  EXPECT_EQ(r.current_rays, 0);
  EXPECT_EQ(r.world_from_current.matrix(), SE3d::Identity().matrix());
}

TEST_F(MapperOnRoom, BundleAdjustmentMovesAPerturbedCurrentFrame) {
  // The current frame's path: every pixel, its pose optimised with the keyframes'.
  MappedRoom s = *fitted_;
  const SE3d start = perturbed(s.truth[2]);
  const SE3d current = start;
  MappingOptions mc;
  mc.rays = 1024;
  Mapper ba(mc, /*optimize_poses=*/true);
  render::Renderer<float> renderer;
  const MapResult r = ba.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({0, 1}, s.frames[2], current, 60));
  EXPECT_EQ(r.poses_optimized, 2);  // keyframe 1 and the current frame
  const double t_before = translation_between(s.truth[2], start);
  const double t_after = translation_between(s.truth[2], r.world_from_current);
  const double r_after = rotation_angle_between(s.truth[2], r.world_from_current);
  std::fprintf(stderr, "perturbed current frame: %.2f -> %.2f mm, %.3f -> %.3f deg\n", t_before * 1e3,
               t_after * 1e3, rotation_angle_between(s.truth[2], start) * 180 / M_PI, r_after * 180 / M_PI);
  // Measured 26.9 -> 13.0 mm, 1.28 -> 0.33 degrees: at least a quarter of the way back, and the
  // rotation at least halved.
  EXPECT_LT(t_after, 0.75 * t_before);
  EXPECT_LT(r_after, 0.5 * rotation_angle_between(s.truth[2], start));
}

TEST_F(MapperOnRoom, WithoutPoseOptimisationNoPoseChanges) {
  MappedRoom s = *fitted_;
  s.kfs[2].world_from_cam = perturbed(s.truth[2]);
  std::vector<SE3d> before;
  for (size_t k = 0; k < s.kfs.size(); ++k) before.push_back(s.kfs[k].world_from_cam);
  const SE3d current_before = perturbed(s.truth[1]);
  const SE3d current = current_before;
  MappingOptions mc;
  mc.rays = 1024;
  Mapper m(mc, /*optimize_poses=*/false);
  render::Renderer<float> renderer;
  const MapResult r =
      m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({0, 1, 2}, s.frames[1], current, 20));
  EXPECT_EQ(r.iterations, 20);
  EXPECT_EQ(r.poses_optimized, 0);
  for (size_t k = 0; k < s.kfs.size(); ++k)
    EXPECT_EQ(s.kfs[k].world_from_cam.matrix(), before[k].matrix()) << "keyframe " << k;
  EXPECT_EQ(r.world_from_current.matrix(), current_before.matrix()) << "the current frame moved";
}

// From a fresh field: mapping lowers the loss and the depth error on held-out rays of its frames.
TEST(Mapper, ReducesTheRenderingLossOnItsFrames) {
  MappedRoom s;
  const HeldOut before = held_out(s, 21);
  MappingOptions mc;
  mc.rays = 1024;
  Mapper m(mc, /*optimize_poses=*/false);
  render::Renderer<float> renderer;
  const MapResult r = m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, window_request({0, 1, 2}, 60));
  const HeldOut after = held_out(s, 21);
  std::fprintf(stderr, "held-out loss %.5f -> %.5f, mean |depth error| %.1f -> %.1f mm; mapper loss %.5f -> %.5f\n",
               before.loss, after.loss, before.depth_err * 1e3, after.depth_err * 1e3, r.first_loss, r.last_loss);
  EXPECT_EQ(r.iterations, 60);
  EXPECT_EQ(r.rays_per_iteration, 1024);
  // A fresh field renders no surface (mean depth error ~1 m); 60 iterations place the walls:
  // measured loss 4.13 -> 0.0046 (1/900) and depth error 997 -> 15 mm. The bounds: a hundredth of
  // the loss, and the walls within 5 cm on average (the 4 cm voxels of the finest level).
  EXPECT_LT(after.loss, 0.01 * before.loss);
  EXPECT_LT(after.depth_err, 0.05);
  EXPECT_LT(r.last_loss, r.first_loss);
}

// The very first frame as the current frame fixes the gauge: with pose optimisation on, its pose
// is not optimised and comes back bit for bit.
TEST(Mapper, TheFirstFrameIsNeverMoved) {
  MappedRoom s;
  KeyframeDatabase none;
  const SE3d current = s.truth[0];
  MappingOptions mc;
  mc.rays = 256;
  Mapper m(mc, /*optimize_poses=*/true);
  render::Renderer<float> renderer;
  const MapResult r = m.run({s.field, s.opt, renderer, none, s.cam, s.rng}, current_request({}, s.frames[0], current, 5, /*fix_current_pose=*/true));
  EXPECT_EQ(r.iterations, 5);
  EXPECT_EQ(r.poses_optimized, 0);
  EXPECT_EQ(r.world_from_current.matrix(), s.truth[0].matrix());
}

// Every frame of the window gets an equal share of the rays (docs/method.md, "One mapping call"),
// however many pixels it offers: here the current frame offers all 3072 of its pixels and each
// keyframe its stored 30 % (922), so a draw from the pooled pixels would give the current frame
// about 53 % of the rays, not a quarter. With n = 1022 rays over F = 4 frames each gets 255 and
// the 2 left over rotate: iteration `it` gives them to frames 2 it mod 4 and 2 it + 1 mod 4.
TEST(Mapper, EveryFrameOfTheWindowGetsAnEqualShareOfTheRays) {
  MappedRoom s;
  MappingOptions mc;
  mc.rays = 1022;
  Mapper m(mc, /*optimize_poses=*/false);
  render::Renderer<float> renderer;
  const SE3d current = s.truth[2];
  MapResult r = m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({0, 1, 2}, s.frames[2], current, 1));
  EXPECT_EQ(r.rays_per_iteration, 1022);
  EXPECT_EQ(r.keyframe_rays, (std::vector<int64_t>{256, 256, 255}));
  EXPECT_EQ(r.current_rays, 255);
  r = m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({0, 1, 2}, s.frames[2], current, 2));
  EXPECT_EQ(r.keyframe_rays, (std::vector<int64_t>{511, 511, 511}));  // frames 2, 3 got iteration 1's
  EXPECT_EQ(r.current_rays, 511);
  // Over F iterations every frame gets exactly n rays.
  r = m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({0, 1, 2}, s.frames[2], current, 4));
  EXPECT_EQ(r.keyframe_rays, (std::vector<int64_t>{1022, 1022, 1022}));
  EXPECT_EQ(r.current_rays, 1022);

  // A keyframe without stored pixels (no valid depth) takes no rays and no share: the other
  // three frames split the rays, 1022 = 3 x 340 + 2.
  RgbdFrame no_depth = s.frames[1];
  no_depth.index = 7;
  no_depth.depth_m = DepthImage(s.cam.width, s.cam.height, 1, 0.0f);
  const int empty = s.kfs.add(no_depth, s.truth[1], s.rng);
  ASSERT_TRUE(s.kfs[empty].pixels.empty());
  r = m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({0, empty, 1}, s.frames[2], current, 3));
  EXPECT_EQ(r.keyframe_rays, (std::vector<int64_t>{1022, 0, 1022}));
  EXPECT_EQ(r.current_rays, 1022);
}

// mapping.equal_ray_shares = false (the project's earlier draw): every ray picks from the pooled
// pixels, so a frame's expected share is its pixel count over the pool's: 3072 / (3072 + 3 x 922)
// = 52.6 % for the current frame, 15.8 % for each keyframe. Over 20 iterations of 1022 rays the
// binomial standard deviation of a share is 0.35 % (current) and 0.26 % (keyframe); the test
// allows 2 %.
TEST(Mapper, APooledDrawGivesEachFrameItsPixelShare) {
  MappedRoom s;
  MappingOptions mc;
  mc.rays = 1022;
  mc.equal_ray_shares = false;
  Mapper m(mc, /*optimize_poses=*/false);
  render::Renderer<float> renderer;
  const SE3d current = s.truth[2];
  const MapResult r = m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({0, 1, 2}, s.frames[2], current, 20));
  const double total = 1022.0 * 20;
  int64_t sum = r.current_rays;
  const double pool = 3072.0 + static_cast<double>(s.kfs[0].pixels.size() + s.kfs[1].pixels.size() + s.kfs[2].pixels.size());
  EXPECT_NEAR(r.current_rays / total, 3072.0 / pool, 0.02);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(r.keyframe_rays[k] / total, s.kfs[k].pixels.size() / pool, 0.02) << "keyframe " << k;
    sum += r.keyframe_rays[k];
  }
  EXPECT_EQ(sum, 1022 * 20);
}

// With fewer rays than frames (n < F) the rotation still reaches every frame: 3 rays over 4
// frames go to frames {0, 1, 2}, then {3, 0, 1}, then {2, 3, 0}, ...: all within ceil(4 / 3) = 2
// iterations, and 3 each after 4.
TEST(Mapper, FewerRaysThanFramesStillReachEveryFrame) {
  MappedRoom s;
  MappingOptions mc;
  mc.rays = 3;
  Mapper m(mc, /*optimize_poses=*/false);
  render::Renderer<float> renderer;
  const SE3d current = s.truth[2];
  MapResult r = m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({0, 1, 2}, s.frames[2], current, 2));
  EXPECT_EQ(r.keyframe_rays, (std::vector<int64_t>{2, 2, 1}));
  EXPECT_EQ(r.current_rays, 1);
  r = m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({0, 1, 2}, s.frames[2], current, 4));
  EXPECT_EQ(r.keyframe_rays, (std::vector<int64_t>{3, 3, 3}));
  EXPECT_EQ(r.current_rays, 3);
}

// A non-finite loss (here every colour of the current frame is NaN, so every batch's colour loss
// is) takes no step: field parameters, optimiser state and every pose stay as they were, each
// iteration is counted, and the gradients are dropped, so that the next mapping call is exactly
// the one a run that never saw the bad frame would make.
TEST(Mapper, ANonFiniteLossStepsNothing) {
  MappedRoom s;
  MappedRoom clean;  // the same room, field and optimiser, never shown the bad frame
  auto state = [](const FieldOptimizer<float>& o) {
    std::ostringstream os;
    o.write(os);
    return os.str();
  };
  RgbdFrame bad = s.frames[1];
  for (int y = 0; y < s.cam.height; ++y)
    for (int x = 0; x < s.cam.width; ++x)
      for (int c = 0; c < 3; ++c) bad.color.at(x, y, c) = NAN;
  s.kfs[2].world_from_cam = perturbed(s.truth[2]);
  clean.kfs[2].world_from_cam = s.kfs[2].world_from_cam;
  const std::vector<float> params = s.field.params();
  const std::string opt_state = state(s.opt);
  std::vector<SE3d> kf_before;
  for (size_t k = 0; k < s.kfs.size(); ++k) kf_before.push_back(s.kfs[k].world_from_cam);
  const SE3d current = perturbed(s.truth[1]);
  const SE3d current_before = current;
  MappingOptions mc;
  mc.rays = 512;
  Mapper m(mc, /*optimize_poses=*/true);
  render::Renderer<float> renderer;
  Rng rng(8);
  const MapResult r = m.run({s.field, s.opt, renderer, s.kfs, s.cam, rng}, current_request({0, 1, 2}, bad, current, 5));
  EXPECT_EQ(r.iterations, 5);
  EXPECT_EQ(r.skipped_nonfinite_steps, 5);
  EXPECT_TRUE(std::isnan(r.first_loss));
  EXPECT_EQ(s.field.params(), params);
  EXPECT_EQ(state(s.opt), opt_state);
  // The optimised poses come back through their quaternion (to_se3 of from_se3), which rounds at
  // 1e-16: unmoved means equal to that.
  for (size_t k = 0; k < s.kfs.size(); ++k)
    EXPECT_LT((s.kfs[k].world_from_cam.matrix() - kf_before[k].matrix()).norm(), 1e-12) << "keyframe " << k;
  EXPECT_LT((r.world_from_current.matrix() - current_before.matrix()).norm(), 1e-12);
  for (float g : s.field.grads()) ASSERT_EQ(g, 0.f);
  EXPECT_EQ(s.field.geometry_touched().count(), 0);
  EXPECT_EQ(s.field.appearance_touched().count(), 0);
  // No trace: the next call equals the clean room's, bit for bit.
  Rng r1(9), r2(9);
  const MapResult a = m.run({s.field, s.opt, renderer, s.kfs, s.cam, r1}, window_request({0, 1, 2}, 3));
  render::Renderer<float> renderer2;
  const MapResult b =
      m.run({clean.field, clean.opt, renderer2, clean.kfs, s.cam, r2}, window_request({0, 1, 2}, 3));
  EXPECT_EQ(a.skipped_nonfinite_steps, 0);
  EXPECT_EQ(a.last_loss, b.last_loss);
  EXPECT_EQ(s.field.params(), clean.field.params());
  EXPECT_EQ(s.kfs[2].world_from_cam.matrix(), clean.kfs[2].world_from_cam.matrix());
}

// mapping.field_optimizer = per_call: each mapping call starts the field optimiser afresh
// (FieldOptimizer::begin_call at the start of Mapper::run), so a second call is exactly a call
// with a new optimiser on the same field; with the persistent optimiser it is not.
TEST(Mapper, APerCallFieldOptimizerStartsFreshInEveryCall) {
  for (const bool per_call : {true, false}) {
    FieldOptimizerConfig cfg;
    if (per_call) cfg.use_per_call_adam();
    MappedRoom s;
    s.opt = FieldOptimizer<float>(s.field, cfg);
    MappingOptions mc;
    mc.rays = 256;
    Mapper m(mc, /*optimize_poses=*/false);
    render::Renderer<float> renderer;
    m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, window_request({0, 1, 2}, 3));
    SceneField<float> fresh_field = s.field;
    FieldOptimizer<float> fresh(fresh_field, cfg);
    Rng r1(31), r2(31);
    m.run({s.field, s.opt, renderer, s.kfs, s.cam, r1}, window_request({0, 1, 2}, 2));
    m.run({fresh_field, fresh, renderer, s.kfs, s.cam, r2}, window_request({0, 1, 2}, 2));
    if (per_call) {
      EXPECT_EQ(s.field.params(), fresh_field.params());
    } else {
      EXPECT_NE(s.field.params(), fresh_field.params());
    }
  }
}

TEST(Mapper, ZeroIterationsChangeNothing) {
  MappedRoom s;
  const std::vector<float> params = s.field.params();
  const SE3d current = perturbed(s.truth[1]);
  const SE3d current_before = current;
  s.kfs[2].world_from_cam = perturbed(s.truth[2]);
  const SE3d kf2 = s.kfs[2].world_from_cam;
  Mapper m(MappingOptions{}, /*optimize_poses=*/true);
  render::Renderer<float> renderer;
  const MapResult r = m.run({s.field, s.opt, renderer, s.kfs, s.cam, s.rng}, current_request({0, 1, 2}, s.frames[1], current, 0));
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(s.field.params(), params);
  EXPECT_EQ(r.world_from_current.matrix(), current_before.matrix());
  EXPECT_EQ(s.kfs[2].world_from_cam.matrix(), kf2.matrix());
}

}  // namespace
}  // namespace unislam
