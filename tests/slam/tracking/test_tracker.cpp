// The tracker on a small analytic scene (tests/support/analytic_room.h: a box room traced exactly,
// a field fitted to three views at their true poses): from a pose 2 cm and 1 degree off it comes
// back to the truth and lowers the loss, started at the truth it stays there; with zero
// iterations or no valid depth it returns the start pose untouched; its ray pool and rays
// against a brute-force recomputation; its iterates against the loop written out from its
// definition (the Adam betas it is given, the extra iterations of an uncertain frame).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>
#include <memory>
#include <vector>

#include "core/rng.h"
#include "core/se3.h"
#include "slam/field/adam.h"
#include "slam/tracking/depth_icp.h"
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

// The tracker's loop written out from docs/method.md ("Tracking"), as the oracle of its wiring:
// each iteration draws rays at the current pose, takes one renderer step, back-propagates to the
// pose and steps one Adam per group (quaternion, translation) with the options' learning rates
// and betas. Records, per iteration, the pose the rays were built from, its loss and the image
// uncertainty; `total` iterations whatever the options say.
struct Iterates {
  std::vector<SE3d> poses;
  std::vector<double> losses, uncertainty;
  std::vector<bool> has_loss;  // the step's loss had a term (some ray or sample took a loss)
  // The iteration of the lowest loss among the first n that have a loss term (the tracker's
  // selection); n when there is none.
  size_t best_index(size_t n) const {
    size_t b = n;
    for (size_t k = 0; k < n; ++k)
      if (has_loss[k] && (b == n || losses[k] < losses[b])) b = k;
    return b;
  }
  SE3d best(size_t n) const { return poses[best_index(n)]; }
};
Iterates reference_iterates(const SceneField<float>& field, const RgbdFrame& frame, const PinholeCamera& cam,
                            const SE3d& start, const TrackingOptions& c, int total, uint64_t seed) {
  render::Renderer<float> renderer;
  Rng rng(seed);
  const std::vector<uint32_t> pool = tracking_pixel_pool(frame, c.edge_margin_px);
  const render::LossConfig loss = c.loss(renderer.config());
  PoseParams pose = PoseParams::from_se3(start);
  field::DenseAdam<double> adam_q(0, 4, {c.lr_rotation, c.adam_beta1, c.adam_beta2, 1e-8});
  field::DenseAdam<double> adam_t(4, 7, {c.lr_translation, c.adam_beta1, c.adam_beta2, 1e-8});
  render::RayBatch<float> rays;
  render::RayGrads<float> grads;
  std::vector<float> dcx, dcy, dcz;
  Iterates out;
  for (int it = 0; it < total; ++it) {
    draw_frame_rays(frame, cam, pool, c.rays, pose, rng, &rays, &dcx, &dcy, &dcz);
    grads.resize(c.rays);
    const render::StepStats st = renderer.tracking_step(field, rays, loss, rng.next_u64(), &grads);
    out.poses.push_back(pose.to_se3());
    out.losses.push_back(st.loss);
    out.uncertainty.push_back(st.mean_pixel_uncertainty);
    out.has_loss.push_back(st.rgb_rays + st.depth_rays + st.center_samples + st.tail_samples + st.fs_samples > 0);
    std::array<double, 4> d_q{};
    std::array<double, 3> d_t{};
    pose_backward(pose, dcx.data(), dcy.data(), dcz.data(), grads, 0, c.rays, &d_q, &d_t);
    double params[7], g[7];
    for (int k = 0; k < 4; ++k) params[k] = pose.q[k], g[k] = d_q[k];
    for (int k = 0; k < 3; ++k) params[4 + k] = pose.t[k], g[4 + k] = d_t[k];
    adam_q.step(params, g);
    adam_t.step(params, g);
    for (int k = 0; k < 4; ++k) pose.q[k] = params[k];
    for (int k = 0; k < 3; ++k) pose.t[k] = params[4 + k];
  }
  return out;
}

double pose_difference(const SE3d& a, const SE3d& b) { return (a.matrix() - b.matrix()).norm(); }

// Fits the field once for the suite: 100 steps of 256 rays per view (about 4.5 s of CPU time).
class TrackerOnRoom : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    test::fit_room_views(cam_, &frames_, &field_);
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
  // Tolerances: half the offset in translation, 0.4 of it in rotation. Measured with the default
  // pose Adam (beta1 = 0.5, whose steps average less gradient noise than 0.9's) over the three
  // views and seeds 1 to 10: at most 3.5 mm and 0.18 degrees from the offset, 5.5 mm and 0.20
  // degrees from the truth (the fitted field's own error and Adam's step noise at a constant
  // learning rate), so the bounds leave about a factor of two; a tracker that moved the wrong
  // way or stopped early stays near 20 mm / 1 degree.
  EXPECT_LT(t_err, 0.010);  // 10 mm, from 20 mm
  EXPECT_LT(r_err, 0.4);    // 0.4 degrees, from 1 degree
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
  // Only the field's own error and Adam's step noise can move it (measured above): the same
  // bounds as above.
  EXPECT_LT(t_err, 0.010);
  EXPECT_LT(r_err, 0.4);
}

// The betas reach the pose Adam: the tracker's result is the oracle's with the configured betas
// (to rounding; the arithmetic is the same library code), and not the oracle's with another beta1.
// Adam's first step does not depend on beta1 (bias correction makes m_hat = g), so the two
// trajectories part from the third iterate on; from 2 cm off the best pose is a late one.
TEST_F(TrackerOnRoom, UsesTheConfiguredAdamBetas) {
  const SE3d start = offset_pose(frames_[1].world_from_cam_gt, 2.0, 1.0);
  TrackingOptions c;
  c.iterations = 8;
  c.rays = 256;
  EXPECT_EQ(c.adam_beta1, 0.5);  // the default: the ESLAM code's pose beta1
  EXPECT_EQ(c.adam_beta2, 0.999);
  for (const double beta1 : {0.5, 0.9}) {
    TrackingOptions mine = c;
    mine.adam_beta1 = beta1;
    TrackingOptions other = c;
    other.adam_beta1 = beta1 == 0.5 ? 0.9 : 0.5;
    const Iterates want = reference_iterates(*field_, frames_[1], cam_, start, mine, 8, 5);
    const Iterates other_want = reference_iterates(*field_, frames_[1], cam_, start, other, 8, 5);
    ASSERT_GE(want.best_index(8), 2u) << "the best pose must be one where the betas matter";
    EXPECT_EQ(pose_difference(want.poses[1], other_want.poses[1]), 0.0);  // step 1: beta1-free
    Tracker tracker(mine);
    render::Renderer<float> renderer;
    Rng rng(5);
    const TrackResult r = tracker.track(*field_, renderer, frames_[1], cam_, start, rng);
    EXPECT_EQ(r.iterations, 8);
    EXPECT_LT(pose_difference(r.world_from_cam, want.best(8)), 1e-12) << "beta1 " << beta1;
    EXPECT_GT(pose_difference(r.world_from_cam, other_want.best(8)), 1e-6) << "beta1 " << beta1;
  }
  // beta2 too: with beta2 = 0.5 the second moment forgets, and the iterates change.
  TrackingOptions b2 = c;
  b2.adam_beta2 = 0.5;
  const Iterates want = reference_iterates(*field_, frames_[1], cam_, start, b2, 8, 5);
  Tracker tracker(b2);
  render::Renderer<float> renderer;
  Rng rng(5);
  const TrackResult r = tracker.track(*field_, renderer, frames_[1], cam_, start, rng);
  EXPECT_LT(pose_difference(r.world_from_cam, want.best(8)), 1e-12);
  EXPECT_GT(pose_difference(r.world_from_cam, reference_iterates(*field_, frames_[1], cam_, start, c, 8, 5).best(8)),
            1e-6);
}

// An uncertain frame gets (factor - 1) x iterations more, continuing the same Adam state, exactly
// when the image uncertainty of its last regular iteration exceeds the threshold (strictly, as
// the schedule's test): threshold just below it extends, the value itself and above do not.
TEST_F(TrackerOnRoom, AnUncertainFrameGetsExtraIterationsExactlyAboveTheThreshold) {
  // On the fitted room every ray ends on a wall (p = 1 in float, no uncertainty): a depth of
  // 5 cm on every third pixel puts that pixel's samples in the empty space in front of the camera
  // (p ~ 0, beta_m ~ 1), so the frame's uncertainty is about a third and varies with the draw.
  RgbdFrame frame = frames_[2];
  for (int y = 0; y < cam_.height; ++y)
    for (int x = 0; x < cam_.width; ++x)
      if ((x + 2 * y) % 3 == 0) frame.depth_m.at(x, y) = 0.05f;
  const SE3d start = offset_pose(frame.world_from_cam_gt, 2.0, 1.0);
  TrackingOptions c;
  c.iterations = 4;
  c.rays = 256;
  const Iterates want = reference_iterates(*field_, frame, cam_, start, c, 12, 9);
  const double u = want.uncertainty[3];  // the last regular iteration's
  ASSERT_GT(u, 0.0);
  struct Case {
    int factor;
    double threshold;
    int iterations;
  };
  const double below = std::nextafter(u, 0.0);
  for (const Case& k : {Case{2, below, 8}, Case{3, below, 12}, Case{2, u, 4}, Case{2, 2 * u, 4}, Case{1, below, 4},
                        Case{2, std::numeric_limits<double>::infinity(), 4}}) {
    TrackingOptions o = c;
    o.uncertain_iteration_factor = k.factor;
    Tracker tracker(o, k.threshold);
    render::Renderer<float> renderer;
    Rng rng(9);
    const TrackResult r = tracker.track(*field_, renderer, frame, cam_, start, rng);
    const std::string what = "factor " + std::to_string(k.factor) + ", threshold " + std::to_string(k.threshold / u) + " u";
    EXPECT_EQ(r.iterations, k.iterations) << what;
    EXPECT_EQ(r.extra_iterations, k.iterations - 4) << what;
    // The same Adam state goes on: the result is the oracle's best over all the iterations, and
    // the reported uncertainty is the last iteration's.
    EXPECT_LT(pose_difference(r.world_from_cam, want.best(k.iterations)), 1e-12) << what;
    EXPECT_EQ(r.image_uncertainty, want.uncertainty[k.iterations - 1]) << what;
  }
  // The default never extends.
  Tracker plain(c);
  EXPECT_EQ(plain.uncertainty_threshold(), std::numeric_limits<double>::infinity());
}

// The adaptive budget (tracking.converge_*, tracking.escalate_*): a frame escalated for a high
// residual goes on for escalate_iterations more iterations with escalate_ray_factor x the rays,
// the same Adam state (its first iterations are the plain tracker's); without the key it stops
// at the regular count; a convergence bound no step can miss stops it after one iteration.
TEST_F(TrackerOnRoom, AHardFrameIsEscalatedAndAConvergedOneStops) {
  const RgbdFrame& frame = frames_[1];
  const SE3d start = offset_pose(frame.world_from_cam_gt, 2.0, 1.0);
  TrackingOptions c;
  c.iterations = 4;
  c.rays = 256;
  c.escalate_iterations = 6;
  c.escalate_ray_factor = 3;
  c.escalate_unmapped_fraction = 1.0;  // never the reason here
  c.escalate_residual_m = 1e-9;        // every frame has a residual above it
  auto track = [&](const TrackingOptions& o) {
    Tracker tracker(o);
    render::Renderer<float> renderer;
    Rng rng(5);
    return tracker.track(*field_, renderer, frame, cam_, start, rng);
  };
  {
    const TrackResult r = track(c);
    EXPECT_EQ(r.escalation, "residual");
    EXPECT_EQ(r.iterations, 10);
    EXPECT_EQ(r.rays_per_iteration, 768);
    EXPECT_FALSE(r.converged);
  }
  {
    TrackingOptions o = c;
    o.escalate_residual_m = 1.0;  // no frame's median residual is a metre
    const TrackResult r = track(o);
    EXPECT_EQ(r.escalation, "");
    EXPECT_EQ(r.iterations, 4);
    EXPECT_EQ(r.rays_per_iteration, 256);
    // The plain loop: the oracle's best of 4.
    const Iterates want = reference_iterates(*field_, frame, cam_, start, o, 4, 5);
    EXPECT_LT(pose_difference(r.world_from_cam, want.best(4)), 1e-12);
    EXPECT_GT(r.median_depth_residual_m, 0.0);
    EXPECT_LT(r.median_depth_residual_m, 0.1);
    EXPECT_EQ(r.unmapped_fraction, 0.0);  // every ray ends on a fitted wall
  }
  {
    TrackingOptions o = c;
    o.converge_translation_m = 1.0;  // a metre and a radian: the first update is below both
    o.converge_rotation_rad = 1.0;
    const TrackResult r = track(o);
    EXPECT_TRUE(r.converged);
    EXPECT_EQ(r.iterations, 1);
    EXPECT_EQ(r.escalation, "");
    EXPECT_GT(r.last_step_m, 0.0);
  }
  {
    TrackingOptions o = c;
    o.converge_translation_m = 1e-12;  // never met: the frame is escalated for it
    o.converge_rotation_rad = 1e-12;
    o.escalate_residual_m = 1.0;
    const TrackResult r = track(o);
    EXPECT_EQ(r.escalation, "not converged");
    EXPECT_EQ(r.iterations, 10);
  }
}

// Tracker::start_losses scores starts on the same rays: two equal starts score equally, the
// truth lower than a start 2 cm and 1 degree off.
TEST_F(TrackerOnRoom, StartLossesRankTheTruthFirstOnTheSameRays) {
  const RgbdFrame& frame = frames_[1];
  const SE3d truth = frame.world_from_cam_gt;
  Tracker tracker(config());
  render::Renderer<float> renderer;
  Rng rng(3);
  const std::vector<double> l =
      tracker.start_losses(*field_, renderer, frame, cam_, {offset_pose(truth, 2.0, 1.0), truth, truth}, rng);
  ASSERT_EQ(l.size(), 3u);
  EXPECT_EQ(l[1], l[2]);
  EXPECT_LT(l[1], 0.5 * l[0]);
}

// A jump far larger than what the constant-velocity start and the regular budget absorb (8 cm and
// 4 degrees, where 6 Adam steps move the pose by about 1 cm): the neural tracker alone ends far
// from the truth; started from the ICP of the frame's depth against the previous view's, it
// ends at the truth.
// The room's views of the fixture see one wall each, which leaves ICP a direction it cannot
// observe (it refuses them: test_depth_icp.cpp); this test fits its own field to two views into a
// corner, where three walls meet.
TEST(Tracker, AJumpIsRecoveredFromTheGeometricStartOnly) {
  const PinholeCamera cam_ = test::room_camera();
  const SE3d previous = test::look_at(Vec3d(0.0, -0.1, 0.05), Vec3d(1, 1, 1));
  SE3d truth = previous;
  truth.translation() += Vec3d(0.048, -0.038, 0.051);  // 8 cm
  truth.linear() = so3_exp(4 * M_PI / 180 * Vec3d(0.36, 0.8, -0.48)) * previous.linear();
  const RgbdFrame frame = test::trace_room_frame(cam_, truth, 5);
  const RgbdFrame ref = test::trace_room_frame(cam_, previous, 4);
  auto field = std::make_unique<SceneField<float>>(test::room_field_config(), 1);
  {
    FieldOptimizer<float> opt(*field, FieldOptimizerConfig());
    Rng fit_rng(2);
    test::fit_room_field(field.get(), &opt, {ref, frame}, cam_, 100, 256, fit_rng);
  }
  const SceneField<float>* field_ = field.get();
  TrackingOptions c;
  c.iterations = 6;
  c.rays = 512;
  Tracker tracker(c);
  render::Renderer<float> renderer;
  Rng rng(4);
  const TrackResult plain = tracker.track(*field_, renderer, frame, cam_, previous, rng);
  const DepthIcpResult icp = align_depth_icp(frame.depth_m, ref.depth_m, cam_, previous, previous, c.icp);
  ASSERT_TRUE(icp.valid) << icp.why_invalid;
  const TrackResult geometric = tracker.track(*field_, renderer, frame, cam_, icp.world_from_cam, rng);
  const double e_plain = translation_between(truth, plain.world_from_cam);
  const double e_icp = translation_between(truth, icp.world_from_cam);
  const double e_geometric = translation_between(truth, geometric.world_from_cam);
  std::fprintf(stderr, "jump of 80 mm: plain start ends %.1f mm off, ICP %.1f mm, ICP + tracking %.1f mm\n",
               e_plain * 1e3, e_icp * 1e3, e_geometric * 1e3);
  EXPECT_GT(e_plain, 0.05);      // most of the jump is left
  EXPECT_LT(e_geometric, 0.01);  // within the fitted field's own error (the tests above)
}

// Frame 1 starts without a velocity prediction and is tracked for
// tracking.iterations_without_velocity iterations, the same loop run longer (the oracle's first
// 10 iterations); every other frame, or that key at 0, gets tracking.iterations. Started 2 cm
// and 1 degree off, the longer run ends nearer the truth.
TEST_F(TrackerOnRoom, AFrameWithoutVelocityGetsItsOwnIterationCount) {
  const RgbdFrame& frame = frames_[2];
  const SE3d start = offset_pose(frame.world_from_cam_gt, 2.0, 1.0);
  TrackingOptions c;
  c.iterations = 4;
  c.iterations_without_velocity = 10;
  c.rays = 256;
  const Iterates want = reference_iterates(*field_, frame, cam_, start, c, 10, 9);
  struct Case {
    int without_velocity_iterations;
    bool without_velocity;
    int iterations;
  };
  for (const Case& k : {Case{10, true, 10}, Case{10, false, 4}, Case{0, true, 4}, Case{2, true, 2}}) {
    TrackingOptions o = c;
    o.iterations_without_velocity = k.without_velocity_iterations;
    Tracker tracker(o);
    render::Renderer<float> renderer;
    Rng rng(9);
    const TrackResult r = tracker.track(*field_, renderer, frame, cam_, start, rng, k.without_velocity);
    const std::string what = "iterations_without_velocity " + std::to_string(k.without_velocity_iterations) +
                             (k.without_velocity ? ", frame without velocity" : ", frame with velocity");
    EXPECT_EQ(r.iterations, k.iterations) << what;
    EXPECT_EQ(r.extra_iterations, 0) << what;
    EXPECT_LT(pose_difference(r.world_from_cam, want.best(k.iterations)), 1e-12) << what;
  }
  const double err4 = (want.best(4).translation() - frame.world_from_cam_gt.translation()).norm();
  const double err10 = (want.best(10).translation() - frame.world_from_cam_gt.translation()).norm();
  EXPECT_LT(err10, err4);
}

// A depth of 5 cm puts a pixel's samples in the empty space in front of the camera: no confident
// ray there, so with the tracking masks such a ray takes no loss at all.
RgbdFrame with_short_depth(const RgbdFrame& frame, bool (*where)(int x, int y)) {
  RgbdFrame f = frame;
  for (int y = 0; y < f.depth_m.height; ++y)
    for (int x = 0; x < f.depth_m.width; ++x)
      if (where(x, y)) f.depth_m.at(x, y) = 0.05f;
  return f;
}

// The masked count is the number of drawn rays the uncertainty mask takes out of the tracking
// loss: on a frame where every third pixel is unexplainable (its depth puts the samples in free
// space, p ~ 0) about a third of the rays are masked; on the clean frame none is, and with the
// reweighting off none is either, whatever the frame.
TEST_F(TrackerOnRoom, CountsTheRaysTheUncertaintyMaskExcludes) {
  const RgbdFrame third = with_short_depth(frames_[2], [](int x, int y) { return (x + 2 * y) % 3 == 0; });
  const SE3d start = third.world_from_cam_gt;
  TrackingOptions c;
  c.iterations = 4;
  c.rays = 512;
  auto track = [&](const RgbdFrame& f, const TrackingOptions& o) {
    Tracker tracker(o);
    render::Renderer<float> renderer;
    Rng rng(5);
    return tracker.track(*field_, renderer, f, cam_, start, rng);
  };
  const TrackResult masked = track(third, c);
  EXPECT_EQ(masked.rays_drawn, 4 * 512);
  const double fraction = static_cast<double>(masked.masked_rays) / static_cast<double>(masked.rays_drawn);
  EXPECT_GT(fraction, 0.25);
  EXPECT_LT(fraction, 0.42);
  EXPECT_EQ(track(frames_[2], c).masked_rays, 0);
  TrackingOptions off = c;
  off.reweight = {false, false, false};
  const TrackResult unmasked = track(third, off);
  EXPECT_EQ(unmasked.rays_drawn, 4 * 512);
  EXPECT_EQ(unmasked.masked_rays, 0);
}

// An iteration without a confident ray has loss 0 by construction; it must not win the best-loss
// selection. Every pixel unconfident: no iteration counts, the frame is not tracked (before, the
// first iteration's 0 won and the frame counted as tracked).
TEST_F(TrackerOnRoom, AnIterationWithoutConfidentRaysIsNeverTheBest) {
  const RgbdFrame blind = with_short_depth(frames_[0], [](int, int) { return true; });
  const SE3d start = offset_pose(blind.world_from_cam_gt, 2.0, 1.0);
  TrackingOptions c;
  c.iterations = 4;
  c.rays = 256;
  const Iterates all_blind = reference_iterates(*field_, blind, cam_, start, c, 4, 3);
  for (size_t k = 0; k < 4; ++k) {
    ASSERT_FALSE(all_blind.has_loss[k]) << k;
    ASSERT_EQ(all_blind.losses[k], 0.0) << k;
  }
  {
    Tracker tracker(c);
    render::Renderer<float> renderer;
    Rng rng(3);
    const TrackResult r = tracker.track(*field_, renderer, blind, cam_, start, rng);
    EXPECT_EQ(r.iterations, 4);
    EXPECT_FALSE(r.tracked);
    EXPECT_EQ(r.world_from_cam.matrix(), start.matrix());
    EXPECT_EQ(r.best_loss, 0.0);
  }
  // Half the image unconfident and one ray per iteration: find a draw whose first iteration is
  // blind (loss 0, the old winner) and whose best seeing iteration is at a pose that has moved
  // (an earlier iteration saw the wall too). The tracker returns that pose and its loss, not the
  // start pose and 0.
  const RgbdFrame half = with_short_depth(frames_[0], [](int x, int) { return x < 32; });
  c.rays = 1;
  c.iterations = 6;
  bool found = false;
  for (uint64_t seed = 1; seed <= 64 && !found; ++seed) {
    const Iterates want = reference_iterates(*field_, half, cam_, start, c, 6, seed);
    if (want.has_loss[0] || want.best_index(6) == 6 || pose_difference(want.best(6), start) == 0) continue;
    found = true;
    ASSERT_GT(want.losses[want.best_index(6)], 0.0);
    Tracker tracker(c);
    render::Renderer<float> renderer;
    Rng rng(seed);
    const TrackResult r = tracker.track(*field_, renderer, half, cam_, start, rng);
    EXPECT_TRUE(r.tracked) << "seed " << seed;
    EXPECT_LT(pose_difference(r.world_from_cam, want.best(6)), 1e-12) << "seed " << seed;
    EXPECT_EQ(r.best_loss, want.losses[want.best_index(6)]) << "seed " << seed;
    EXPECT_GT(r.best_loss, 0.0);
    EXPECT_GT(pose_difference(r.world_from_cam, start), 0.0);
  }
  EXPECT_TRUE(found) << "no draw with a blind first iteration and a seeing later one";
}

// A non-finite loss (every colour NaN) never reaches the pose Adam: each iteration is counted
// and skipped, the pose does not move, and with no finite loss the frame is not tracked.
TEST(Tracker, ANonFiniteLossTakesNoPoseStep) {
  const PinholeCamera cam = test::room_camera();
  RgbdFrame frame = test::trace_room_frame(cam, test::room_view(0), 0);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x)
      for (int c = 0; c < 3; ++c) frame.color.at(x, y, c) = NAN;
  const SceneField<float> field(test::room_field_config(), 1);
  const SE3d start = offset_pose(frame.world_from_cam_gt, 2.0, 1.0);
  TrackingOptions c;
  c.iterations = 5;
  c.rays = 128;
  Tracker tracker(c);
  render::Renderer<float> renderer;
  Rng rng(4);
  const TrackResult r = tracker.track(field, renderer, frame, cam, start, rng);
  EXPECT_EQ(r.iterations, 5);
  EXPECT_EQ(r.skipped_nonfinite_steps, 5);
  EXPECT_FALSE(r.tracked);
  EXPECT_EQ(r.world_from_cam.matrix(), start.matrix());
  EXPECT_TRUE(std::isnan(r.first_loss));
}

TEST(Tracker, OptionsAreValidatedNamingTheKey) {
  for (const auto& [key, set] : std::vector<std::pair<std::string, void (*)(TrackingOptions*)>>{
           {"tracking.adam_beta1", [](TrackingOptions* o) { o->adam_beta1 = 1.0; }},
           {"tracking.adam_beta1", [](TrackingOptions* o) { o->adam_beta1 = -0.1; }},
           {"tracking.adam_beta2", [](TrackingOptions* o) { o->adam_beta2 = 1.0; }},
           {"tracking.adam_beta2", [](TrackingOptions* o) { o->adam_beta2 = NAN; }},
           {"tracking.uncertain_iteration_factor", [](TrackingOptions* o) { o->uncertain_iteration_factor = 0; }},
           {"tracking.iterations_without_velocity", [](TrackingOptions* o) { o->iterations_without_velocity = -1; }}}) {
    TrackingOptions o;
    set(&o);
    const Status s = o.Check();
    ASSERT_FALSE(s.ok()) << key;
    EXPECT_NE(s.message().find(key), std::string::npos) << s.message();
  }
  TrackingOptions ok;
  ok.adam_beta1 = 0.0;
  ok.uncertain_iteration_factor = 2;
  EXPECT_TRUE(ok.Check().ok());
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
  // tracking.rays_without_depth: every pixel inside the margin, row-major.
  std::vector<uint32_t> every;
  for (int y = margin; y < cam.height - margin; ++y)
    for (int x = margin; x < cam.width - margin; ++x) every.push_back(static_cast<uint32_t>(y * cam.width + x));
  EXPECT_EQ(tracking_pixel_pool(frame, margin, true), every);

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
