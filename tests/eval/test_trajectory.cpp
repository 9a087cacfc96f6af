// Trajectory metrics against analytic expectations: known rigid / similarity offsets, known
// drift for RPE, RPE pairs by path length and rotation angle against a brute-force oracle (and
// a circle where they are known), association rules on hand-made timestamps, the estimate's
// time offset, non-finite ground truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/rng.h"
#include "eval/association.h"
#include "eval/stats.h"
#include "eval/trajectory_metrics.h"

namespace unislam::eval {
namespace {

Trajectory random_walk(size_t n, uint64_t seed, bool timestamps = false) {
  Rng rng(seed);
  Trajectory t;
  t.has_timestamps = timestamps;
  SE3d pose = SE3d::Identity();
  for (size_t i = 0; i < n; ++i) {
    Eigen::Matrix<double, 6, 1> tw;
    for (int k = 0; k < 6; ++k) tw[k] = 0.1 * rng.normal();
    pose = pose * se3_exp(tw);
    t.push_back(timestamps ? 100.0 + i / 30.0 : static_cast<double>(i), pose);
  }
  return t;
}

SE3d known_rigid() {
  Eigen::Matrix<double, 6, 1> tw;
  tw << 1.0, -2.0, 0.5, 0.3, -0.2, 0.9;
  return se3_exp(tw);
}

TEST(EvalStats, MatchesHandComputedValues) {
  const ErrorStats s = compute_stats({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(30.0 / 4));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(compute_stats({5.0, 1.0, 3.0}).median, 3.0);
  const ErrorStats e = compute_stats({});
  EXPECT_EQ(e.count, 0u);
  EXPECT_EQ(e.rmse, 0.0);
}

TEST(EvalAte, RigidlyMovedTrajectoryIsZeroAfterSe3Alignment) {
  const Trajectory gt = random_walk(50, 1);
  Trajectory est = gt;
  const SE3d move = known_rigid();
  for (auto& p : est.world_from_cam) p = move * p;
  TrajectoryEvalOptions opt;
  auto ev = evaluate_trajectory(gt, est, opt);
  ASSERT_TRUE(ev.ok()) << ev.status().message();
  EXPECT_LT(ev->ate_m.rmse, 1e-9);
  EXPECT_LT(ev->rpe_translation_m.max, 1e-9);
  EXPECT_LT(ev->rpe_rotation_deg.max, 1e-6);
  // The recovered alignment is the inverse of the applied motion.
  EXPECT_LT((ev->gt_from_est.rotation - move.linear().transpose()).norm(), 1e-9);
}

TEST(EvalAte, WithoutAlignmentEqualsTheKnownOffset) {
  const Trajectory gt = random_walk(40, 2);
  Trajectory est = gt;
  const Vec3d offset(0.3, -0.4, 1.2);  // |offset| = 1.3
  for (auto& p : est.world_from_cam) p.translation() += offset;
  TrajectoryEvalOptions opt;
  opt.alignment = Alignment::kNone;
  auto ev = evaluate_trajectory(gt, est, opt);
  ASSERT_TRUE(ev.ok());
  EXPECT_NEAR(ev->ate_m.rmse, 1.3, 1e-12);
  EXPECT_NEAR(ev->ate_m.min, 1.3, 1e-12);
  EXPECT_NEAR(ev->ate_m.std, 0.0, 1e-12);
  EXPECT_EQ(ev->ate_m.count, 40u);
  // Relative motion is unchanged by a pure translation.
  EXPECT_LT(ev->rpe_translation_m.max, 1e-9);
}

TEST(EvalAte, SimilarityNeedsSim3) {
  const Trajectory gt = random_walk(60, 3);
  Trajectory est = gt;
  const SE3d move = known_rigid();
  const double scale = 0.37;
  for (auto& p : est.world_from_cam) {
    p = move * p;
    p.translation() *= scale;
  }
  TrajectoryEvalOptions opt;
  opt.alignment = Alignment::kSim3;
  auto ev = evaluate_trajectory(gt, est, opt);
  ASSERT_TRUE(ev.ok());
  EXPECT_LT(ev->ate_m.rmse, 1e-9);
  EXPECT_NEAR(ev->gt_from_est.scale, 1.0 / scale, 1e-9);
  EXPECT_LT(ev->rpe_translation_m.max, 1e-9);
  opt.alignment = Alignment::kSE3;
  auto rigid = evaluate_trajectory(gt, est, opt);
  ASSERT_TRUE(rigid.ok());
  EXPECT_GT(rigid->ate_m.rmse, 0.05);  // SE(3) cannot undo the scale
}

TEST(EvalRpe, KnownDriftPerStep) {
  // Ground truth moves 1 m along x per frame; the estimate 1.1 m: every relative motion is off
  // by 0.1 m per step (0.1 * delta over delta steps), no rotation error.
  Trajectory gt, est;
  for (int i = 0; i < 20; ++i) {
    SE3d g = SE3d::Identity(), e = SE3d::Identity();
    g.translation() = Vec3d(i * 1.0, 0, 0);
    e.translation() = Vec3d(i * 1.1, 0, 0);
    gt.push_back(i, g);
    est.push_back(i, e);
  }
  TrajectoryEvalOptions opt;
  opt.alignment = Alignment::kNone;
  opt.rpe_delta = 3;
  auto ev = evaluate_trajectory(gt, est, opt);
  ASSERT_TRUE(ev.ok());
  EXPECT_EQ(ev->rpe_translation_m.count, 17u);
  EXPECT_NEAR(ev->rpe_translation_m.mean, 0.3, 1e-12);
  EXPECT_NEAR(ev->rpe_translation_m.std, 0.0, 1e-12);
  EXPECT_NEAR(ev->rpe_rotation_deg.max, 0.0, 1e-12);
}

TEST(EvalRpe, KnownRotationDrift) {
  // The estimate yaws an extra 2 degrees per frame about its own z axis.
  Trajectory gt, est;
  SE3d e = SE3d::Identity();
  for (int i = 0; i < 10; ++i) {
    gt.push_back(i, SE3d::Identity());
    est.push_back(i, e);
    e.linear() = e.linear() * so3_exp(Vec3d(0, 0, 2.0 * M_PI / 180.0));
  }
  TrajectoryEvalOptions opt;
  opt.alignment = Alignment::kNone;
  auto ev = evaluate_trajectory(gt, est, opt);
  ASSERT_TRUE(ev.ok());
  EXPECT_NEAR(ev->rpe_rotation_deg.mean, 2.0, 1e-9);
  EXPECT_NEAR(ev->rpe_rotation_deg.min, 2.0, 1e-9);
}

TEST(EvalAssociation, IndexUsesCommonPrefixAndSkipsNonFiniteGt) {
  Trajectory gt = random_walk(10, 4), est = random_walk(7, 5);
  gt.world_from_cam[2].matrix()(0, 3) = -std::numeric_limits<double>::infinity();
  const Association a = associate(gt, est, {});
  EXPECT_EQ(a.pairs.size(), 6u);
  EXPECT_EQ(a.skipped_non_finite_gt, 1u);
  for (auto [i, j] : a.pairs) EXPECT_EQ(i, j);
  for (auto [i, j] : a.pairs) EXPECT_NE(i, 2u);
}

TEST(EvalAssociation, TumGreedyIsOneToOneByTimeDifference) {
  Trajectory gt, est;
  for (double t : {0.0, 1.0, 2.0}) gt.push_back(t, SE3d::Identity());
  // 0.995 is nearer to 1.0 than 1.012, so it wins gt 1.0 and 1.012 stays unmatched (one-to-one);
  // 2.03 is outside the strict 0.02 tolerance.
  for (double t : {0.01, 0.995, 1.012, 2.03}) est.push_back(t, SE3d::Identity());
  AssociationOptions opt;
  opt.method = AssociationMethod::kTumGreedy;
  const Association a = associate(gt, est, opt);
  ASSERT_EQ(a.pairs.size(), 2u);
  EXPECT_EQ(a.pairs[0], (std::pair<size_t, size_t>(0, 0)));
  EXPECT_EQ(a.pairs[1], (std::pair<size_t, size_t>(1, 1)));
}

TEST(EvalAssociation, EvoNearestIsNotOneToOne) {
  Trajectory gt, est;
  for (double t : {0.0, 0.004, 1.0}) gt.push_back(t, SE3d::Identity());
  for (double t : {0.002, 0.5}) est.push_back(t, SE3d::Identity());  // shorter: queried
  AssociationOptions opt;
  opt.method = AssociationMethod::kNearest;
  const Association a = associate(gt, est, opt);
  // est 0.002 is equally near gt 0.0 and 0.004: numpy argmin takes the first (0.0);
  // est 0.5 has no gt within 0.01.
  ASSERT_EQ(a.pairs.size(), 1u);
  EXPECT_EQ(a.pairs[0], (std::pair<size_t, size_t>(0, 0)));
}

TEST(EvalTrajectory, ReportsErrorsInsteadOfNaN) {
  const Trajectory gt = random_walk(5, 6);
  Trajectory empty;
  EXPECT_FALSE(evaluate_trajectory(gt, empty, {}).ok());
  Trajectory still;
  for (int i = 0; i < 5; ++i) still.push_back(i, SE3d::Identity());
  auto r = evaluate_trajectory(gt, still, {});
  EXPECT_FALSE(r.ok());  // degenerate alignment: named, not NaN
  TrajectoryEvalOptions tum;
  tum.association.method = AssociationMethod::kTumGreedy;
  EXPECT_FALSE(evaluate_trajectory(gt, gt, tum).ok());  // no timestamps
}

TEST(EvalTrajectory, DifferentLengthsReportWhatWasAssociated) {
  const Trajectory gt = random_walk(30, 7);
  Trajectory est = gt;
  est.world_from_cam.resize(20);
  est.timestamps.resize(20);
  auto ev = evaluate_trajectory(gt, est, {});
  ASSERT_TRUE(ev.ok());
  EXPECT_EQ(ev->association.pairs.size(), 20u);
  EXPECT_EQ(ev->association.gt_count, 30u);
  EXPECT_LT(ev->ate_m.rmse, 1e-9);
}

// A circle of radius 2 m at constant speed, 5 degrees a frame, the camera yawing with it: every
// step is a chord of 2 r sin(2.5 deg) and a 5 degree rotation.
Trajectory circle(int n, double deg_per_frame) {
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    const double phi = i * deg_per_frame * M_PI / 180.0;
    SE3d p = SE3d::Identity();
    p.linear() = so3_exp(Vec3d(0, 0, phi));
    p.translation() = Vec3d(2.0 * std::cos(phi), 2.0 * std::sin(phi), 0);
    t.push_back(i, p);
  }
  return t;
}

// Brute force: for each start k, walk j = k + 1, ... summing the step lengths (or rotation
// angles, from the trace) until the sum reaches delta.
std::vector<std::pair<size_t, size_t>> oracle_pairs(const Trajectory& gt, double delta, bool metres) {
  std::vector<std::pair<size_t, size_t>> out;
  const auto& p = gt.world_from_cam;
  for (size_t k = 0; k < p.size(); ++k) {
    double sum = 0;
    for (size_t j = k + 1; j < p.size(); ++j) {
      if (metres) {
        sum += (p[j].translation() - p[j - 1].translation()).norm();
      } else {
        const Mat3d r = p[j - 1].linear().transpose() * p[j].linear();
        sum += std::acos(std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI;
      }
      if (sum >= delta) {
        out.emplace_back(k, j);
        break;
      }
    }
  }
  return out;
}

TEST(EvalRpe, DeltaInMetresAndDegreesOnACircle) {
  const Trajectory gt = circle(72, 5.0);
  // The estimate yaws 0.5 degrees a frame more than the ground truth: a pair n frames apart has
  // a rotation error of exactly 0.5 n degrees.
  Trajectory est;
  for (size_t i = 0; i < gt.size(); ++i) {
    SE3d p = gt.world_from_cam[i];
    p.linear() = p.linear() * so3_exp(Vec3d(0, 0, 0.5 * i * M_PI / 180.0));
    est.push_back(gt.timestamps[i], p);
  }
  const double chord = 2 * 2.0 * std::sin(2.5 * M_PI / 180.0);
  struct Case {
    double delta;
    RpeDeltaUnit unit;
    size_t frames;  // the analytic frame distance of every pair
  };
  for (const Case& c : {Case{2.5 * chord, RpeDeltaUnit::kMetres, 3}, Case{10.5 * chord, RpeDeltaUnit::kMetres, 11},
                        Case{12.0, RpeDeltaUnit::kDegrees, 3}, Case{41.0, RpeDeltaUnit::kDegrees, 9}}) {
    SCOPED_TRACE(to_string(c.unit) + " " + std::to_string(c.delta));
    TrajectoryEvalOptions opt;
    opt.alignment = Alignment::kNone;
    opt.rpe_delta = c.delta;
    opt.rpe_delta_unit = c.unit;
    auto ev = evaluate_trajectory(gt, est, opt);
    ASSERT_TRUE(ev.ok()) << ev.status().message();
    std::vector<std::pair<size_t, size_t>> analytic;
    for (size_t k = 0; k + c.frames < gt.size(); ++k) analytic.emplace_back(k, k + c.frames);
    EXPECT_EQ(ev->rpe_pairs, analytic);
    EXPECT_EQ(ev->rpe_pairs, oracle_pairs(gt, c.delta, c.unit == RpeDeltaUnit::kMetres));
    EXPECT_EQ(ev->rpe_rotation_deg.count, analytic.size());
    EXPECT_NEAR(ev->rpe_rotation_deg.mean, 0.5 * c.frames, 1e-9);
    EXPECT_NEAR(ev->rpe_rotation_deg.std, 0.0, 1e-9);
  }
}

TEST(EvalRpe, PathAndAnglePairsMatchTheBruteForceOnARandomWalk) {
  const Trajectory gt = random_walk(150, 11);
  for (bool metres : {true, false}) {
    for (double delta : {0.05, 0.3, 1.7}) {
      const double d = metres ? delta : delta * 40;  // degrees: 2, 12, 68
      const auto got = rpe_pairs(gt.world_from_cam, d, metres ? RpeDeltaUnit::kMetres : RpeDeltaUnit::kDegrees);
      EXPECT_EQ(got, oracle_pairs(gt, d, metres)) << (metres ? "m " : "deg ") << d;
      EXPECT_FALSE(got.empty());
    }
  }
  // Frames: every k with k + delta.
  const auto f = rpe_pairs(gt.world_from_cam, 4, RpeDeltaUnit::kFrames);
  ASSERT_EQ(f.size(), 146u);
  EXPECT_EQ(f.back(), (std::pair<size_t, size_t>(145, 149)));
}

TEST(EvalRpe, DeltaMustFitItsUnit) {
  EXPECT_TRUE(check_rpe_delta(3, RpeDeltaUnit::kFrames).ok());
  EXPECT_EQ(check_rpe_delta(1.5, RpeDeltaUnit::kFrames).message(),
            "rpe delta in frames must be a whole number >= 1, got 1.5");
  EXPECT_EQ(check_rpe_delta(0, RpeDeltaUnit::kFrames).message(), "rpe delta in frames must be a whole number >= 1, got 0");
  EXPECT_TRUE(check_rpe_delta(0.25, RpeDeltaUnit::kMetres).ok());
  EXPECT_EQ(check_rpe_delta(-1, RpeDeltaUnit::kMetres).message(), "rpe delta in metres must be finite and > 0, got -1");
  EXPECT_EQ(check_rpe_delta(INFINITY, RpeDeltaUnit::kDegrees).message(),
            "rpe delta in degrees must be finite and > 0, got inf");
  RpeDeltaUnit u;
  ASSERT_TRUE(parse_rpe_delta_unit("m", &u));
  EXPECT_EQ(u, RpeDeltaUnit::kMetres);
  ASSERT_TRUE(parse_rpe_delta_unit("d", &u));
  EXPECT_EQ(u, RpeDeltaUnit::kDegrees);
  ASSERT_TRUE(parse_rpe_delta_unit("f", &u));
  EXPECT_EQ(u, RpeDeltaUnit::kFrames);
  for (auto want : {RpeDeltaUnit::kFrames, RpeDeltaUnit::kMetres, RpeDeltaUnit::kDegrees}) {
    ASSERT_TRUE(parse_rpe_delta_unit(to_string(want), &u));
    EXPECT_EQ(u, want);
  }
  EXPECT_FALSE(parse_rpe_delta_unit("r", &u));
  TrajectoryEvalOptions opt;
  opt.rpe_delta = 2.5;
  auto ev = evaluate_trajectory(random_walk(10, 3), random_walk(10, 3), opt);
  ASSERT_FALSE(ev.ok());
  EXPECT_EQ(ev.status().message(), "rpe delta in frames must be a whole number >= 1, got 2.5");
}

// The estimate's clock runs 0.2 s (two frames) late: without an offset the TUM association
// pairs each estimate with the ground truth two frames on; --t-offset -0.2 pairs the right ones.
TEST(EvalAssociation, TimeOffsetShiftsTheEstimate) {
  const Trajectory gt = random_walk(40, 12, /*timestamps=*/true);
  Trajectory est;
  est.has_timestamps = true;
  for (size_t i = 0; i < gt.size(); ++i) est.push_back(gt.timestamps[i] + 0.2, gt.world_from_cam[i]);
  AssociationOptions a;
  a.method = AssociationMethod::kTumGreedy;
  a.max_difference_s = 0.02;
  const Association off = associate(gt, est, a);
  ASSERT_EQ(off.pairs.size(), 34u);
  for (auto [i, j] : off.pairs) EXPECT_EQ(i, j + 6) << "every 1/30 s: 0.2 s is 6 frames";
  a.est_time_offset_s = -0.2;
  const Association on = associate(gt, est, a);
  ASSERT_EQ(on.pairs.size(), 40u);
  for (auto [i, j] : on.pairs) EXPECT_EQ(i, j);
  TrajectoryEvalOptions opt;
  opt.association = a;
  auto ev = evaluate_trajectory(gt, est, opt);
  ASSERT_TRUE(ev.ok());
  EXPECT_LT(ev->ate_m.max, 1e-9);
  opt.association.est_time_offset_s = 0;
  auto wrong = evaluate_trajectory(gt, est, opt);
  ASSERT_TRUE(wrong.ok());
  EXPECT_GT(wrong->ate_m.rmse, 0.01);
  // The nearest (evo) association takes the offset as well.
  a.method = AssociationMethod::kNearest;
  a.max_difference_s = 0.01;
  const Association nearest = associate(gt, est, a);
  ASSERT_EQ(nearest.pairs.size(), 40u);
  for (auto [i, j] : nearest.pairs) EXPECT_EQ(i, j);
  // Index association has no clock to shift: refused, not ignored.
  TrajectoryEvalOptions index;
  index.association.est_time_offset_s = 0.5;
  auto refused = evaluate_trajectory(gt, est, index);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().message(),
            "a time offset needs timestamp association (tum or nearest), the association is index");
}

}  // namespace
}  // namespace unislam::eval
