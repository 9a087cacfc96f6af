// The strategy logic of the SLAM run, end to end on the analytic room
// (tests/support/room_sequence.h: a box room traced exactly at scripted camera paths, 80x60
// pixels, 160x120 for the loop, small tables and few rays): what the mapping decides and what it
// writes back, checked against expectations the test derives itself (the recorded uncertainties
// and events, the geometry of the scripted views, the keyframe database and trajectory of the
// run's checkpoints), so that breaking a decision fails a test: the write-back of BA-refined
// poses (a), activated local BA firing where the uncertainty exceeds its threshold (b), LLCO on
// a revisit (c), the local window's co-visibility rule (d), and frames that are not keyframes
// moving with their keyframe.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/fileutil.h"
#include "core/trajectory.h"
#include "core/se3.h"
#include "slam/mapping/keyframe_database.h"
#include "slam/system/checkpoint.h"
#include "slam/system/slam_system.h"
#include "tests/support/json_assert.h"
#include "tests/support/room_sequence.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {

constexpr int kWidth = 80, kHeight = 60;

// The fast preset scaled to the room: 4 cm voxels and 2^14 tables over the room's box, 256
// tracking rays, 512 mapping rays, no cooldown (the paper's schedule), no mesh.
SlamOptions room_options() {
  SlamOptions o = preset_options("fast", "synthetic").value();
  o.system.bounds = {-1.1, 1.1, -1.1, 1.1, -1.1, 1.1};
  o.field.voxel_m = 0.04;
  o.field.log2_table_geometry = 14;
  o.field.log2_table_appearance = 14;
  o.tracking.rays = 256;
  o.tracking.iterations = 8;
  o.mapping.rays = 512;
  o.mapping.iterations = 5;
  o.mapping.first_frame_iterations = 60;
  o.mapping.every = 4;
  o.mapping.local_ba_cooldown_frames = 0;
  o.mesh.write = false;
  o.system.checkpoint_every = 0;
  o.system.threads = 2;
  return o;
}

// What a run left in its checkpoint folder: the poses of frames [0, next_frame) and the keyframe
// database, both as the run held them (exact doubles).
struct RunCheckpoint {
  std::vector<SE3d> poses;
  KeyframeDatabase keyframes;
};
RunCheckpoint read_run_checkpoint(const std::string& run_dir) {
  RunCheckpoint out;
  const std::string dir = run_dir + "/checkpoint";
  auto c = detail::read_checkpoint(dir, /*strategy_has_global_ba=*/true);
  EXPECT_TRUE(c.ok()) << c.status().message();
  if (!c.ok()) return out;
  out.poses = c->poses;
  auto bytes = read_file(dir + "/" + c->keyframes_file);
  EXPECT_TRUE(bytes.ok());
  if (bytes.ok()) {
    EXPECT_TRUE(out.keyframes.deserialize(*bytes, c->keyframes_file).ok());
  }
  return out;
}

nlohmann::json read_stats(const std::string& run_dir) {
  nlohmann::json st;
  EXPECT_TRUE(test::ReadJsonFile(run_dir + "/stats.json", &st));
  return st;
}

double max_abs_difference(const SE3d& a, const SE3d& b) { return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff(); }

// A slow walk through the room: 1 cm and 1.1 degrees of yaw per frame, looking at the wall
// x = +1 and turning towards z = +1.
std::vector<SE3d> slow_walk(int frames) {
  std::vector<SE3d> poses;
  for (int i = 0; i < frames; ++i)
    poses.push_back(test::room_yaw_view(Vec3d(-0.2 + 0.01 * i, 0.0, -0.1 + 0.005 * i), 0.02 * i));
  return poses;
}

// A slow walk of 24 frames (frame 9 unreadable) run twice with options `o`: stopped after frame
// 11 (its checkpoint holds every pose as it was then) and carried on to frame 23. The two are the
// same run up to frame 11 (the synchronous mode is deterministic); between them, BA moved the
// keyframes of frames 0-11.
struct StoppedAndFull {
  RunCheckpoint early, full;
  std::set<int> keyframe_frames;  // of the full run
  nlohmann::json full_stats;
};
StoppedAndFull run_stopped_and_full(SlamOptions o, const test::TempDir& tmp) {
  StoppedAndFull r;
  const test::RoomSequence seq(test::room_camera(kWidth, kHeight), slow_walk(24), /*unreadable=*/{9});
  o.system.checkpoint_every = 12;
  RunControl stop;
  stop.stop_after_frames = 12;
  EXPECT_FALSE(run_slam(o, seq, tmp.file("early"), stop).ok());  // stopped on request
  EXPECT_TRUE(run_slam(o, seq, tmp.file("full"), RunControl{}).ok());
  r.early = read_run_checkpoint(tmp.file("early"));
  r.full = read_run_checkpoint(tmp.file("full"));
  r.full_stats = read_stats(tmp.file("full"));
  for (const Keyframe& kf : r.full.keyframes.all()) r.keyframe_frames.insert(kf.frame_index);
  EXPECT_EQ(r.early.poses.size(), 12u);
  EXPECT_EQ(r.full.poses.size(), 24u);
  return r;
}

// Frames that are not keyframes move with the keyframe before them (docs/method.md, "One
// mapping call"): every frame of 0-11 that is not a keyframe must have kept its pose relative to
// the keyframe before it between the stopped and the full run, the frame that could not be read
// (9, constant-velocity pose) included.
TEST(Strategy, FramesThatAreNotKeyframesMoveWithTheirKeyframe) {
  const test::TempDir tmp;
  const StoppedAndFull r = run_stopped_and_full(room_options(), tmp);
  ASSERT_EQ(r.full.poses.size(), 24u);
  EXPECT_TRUE(test::JsonEq(r.full_stats, "/frames/9/handling", "skipped with the constant-velocity pose"));
  ASSERT_EQ(r.keyframe_frames.count(9), 0u);
  int checked = 0, moved = 0;
  for (int j = 1; j < 12; ++j) {
    if (r.keyframe_frames.count(j)) continue;
    const int k = *std::prev(r.keyframe_frames.lower_bound(j));  // the keyframe before frame j
    const SE3d rel_early = inverse(r.early.poses[k]) * r.early.poses[j];
    const SE3d rel_full = inverse(r.full.poses[k]) * r.full.poses[j];
    EXPECT_LT(max_abs_difference(rel_early, rel_full), 1e-9) << "frame " << j << ", keyframe frame " << k;
    ++checked;
    // ... while the keyframe itself moved (else this test would check nothing).
    moved += max_abs_difference(r.early.poses[k], r.full.poses[k]) > 1e-6;
  }
  std::printf("%d frames that are not keyframes checked, %d of them after a keyframe that moved\n", checked, moved);
  EXPECT_GE(checked, 4);
  EXPECT_GE(moved, checked / 2);
}

// mapping.non_keyframes_follow = false (the project's earlier rule): the same pair of runs, and
// every frame that is not a keyframe keeps exactly the pose tracking gave it, while keyframes
// still move.
TEST(Strategy, WithoutFollowingFramesThatAreNotKeyframesKeepTheirTrackedPose) {
  const test::TempDir tmp;
  SlamOptions o = room_options();
  o.mapping.non_keyframes_follow = false;
  const StoppedAndFull r = run_stopped_and_full(o, tmp);
  ASSERT_EQ(r.full.poses.size(), 24u);
  int checked = 0, keyframes_moved = 0;
  for (int j = 1; j < 12; ++j) {
    if (r.keyframe_frames.count(j)) {
      keyframes_moved += max_abs_difference(r.early.poses[j], r.full.poses[j]) > 1e-6;
      continue;
    }
    EXPECT_EQ(r.early.poses[j].matrix(), r.full.poses[j].matrix()) << "frame " << j;
    ++checked;
  }
  EXPECT_GE(checked, 4);
  EXPECT_GE(keyframes_moved, 1);
}

// A camera near the room's centre looking at yaw `yaw_rad` and 20 degrees down (world y is down
// in the room's views), so that it sees two walls and the floor: a view that constrains all six
// degrees of freedom. The eye moves with the yaw on a 15 cm circle, so one yaw is one pose.
SE3d corner_view(double yaw_rad) {
  const Vec3d eye(0.15 * std::cos(yaw_rad) - 0.1, 0.0, 0.15 * std::sin(yaw_rad) - 0.1);
  return test::look_at(eye, eye + Vec3d(std::cos(yaw_rad), 0.36, std::sin(yaw_rad)));
}

// Yaw per frame from rates per frame (the first frame at 45 degrees, looking into a corner).
std::vector<double> yaws_from_rates(const std::vector<double>& rates) {
  std::vector<double> yaws{M_PI / 4};
  for (size_t i = 1; i < rates.size(); ++i) yaws.push_back(yaws.back() + rates[i]);
  return yaws;
}

std::vector<SE3d> corner_views(const std::vector<double>& yaws) {
  std::vector<SE3d> poses;
  for (double yaw : yaws) poses.push_back(corner_view(yaw));
  return poses;
}

// Whether frame record `f` of stats.json has a mapping event of `type`; its keyframe list in
// *keyframes when given.
bool has_event(const nlohmann::json& f, const std::string& type, std::vector<int>* keyframes = nullptr) {
  for (const auto& e : f.at("events")) {
    if (e.at("type") != type) continue;
    if (keyframes) keyframes->clear();
    if (keyframes && e.contains("keyframes"))
      for (const auto& k : e.at("keyframes")) keyframes->push_back(k.get<int>());
    return true;
  }
  return false;
}

// (a) BA-refined keyframe poses are written back to the trajectory. Tracking is off, so every
// pose starts as the constant-velocity prediction and only the mappings (global BA every 4
// frames) correct them. A run stopped after frame 11 holds the keyframe poses as they were then;
// the full run (the same run up to there) moves them on in its later BAs. The trajectory the
// full run reports must be, for every keyframe, exactly the keyframe database's final pose, not
// the pose the keyframe had when it was made.
TEST(Strategy, BaRefinedKeyframePosesReachTheTrajectory) {
  const test::TempDir tmp;
  const std::vector<SE3d> truth = slow_walk(20);
  const test::RoomSequence seq(test::room_camera(kWidth, kHeight), truth);
  SlamOptions o = room_options();
  o.tracking.enabled = false;
  o.system.checkpoint_every = 12;
  RunControl stop;
  stop.stop_after_frames = 12;
  ASSERT_FALSE(run_slam(o, seq, tmp.file("early"), stop).ok());
  ASSERT_TRUE(run_slam(o, seq, tmp.file("full"), RunControl{}).ok());
  const RunCheckpoint early = read_run_checkpoint(tmp.file("early"));
  const RunCheckpoint full = read_run_checkpoint(tmp.file("full"));
  auto traj = read_trajectory(tmp.file("full") + "/traj.txt", TrajectoryFormat::kReplica);
  ASSERT_TRUE(traj.ok());
  ASSERT_EQ(traj->size(), truth.size());
  ASSERT_GE(full.keyframes.size(), 5u);  // frames 0, 4, 8, 12, 16
  for (const Keyframe& kf : full.keyframes.all())
    EXPECT_LT(max_abs_difference(traj->world_from_cam[kf.frame_index], kf.world_from_cam), 1e-12)
        << "keyframe of frame " << kf.frame_index;
  // The later BAs did move the early keyframes (else the check above could not tell).
  int moved = 0;
  for (const Keyframe& kf : early.keyframes.all()) {
    const int k = full.keyframes.find_frame(kf.frame_index);
    ASSERT_GE(k, 0);
    const double d = max_abs_difference(kf.world_from_cam, full.keyframes[k].world_from_cam);
    std::printf("keyframe of frame %2d: moved %.2e after frame 11; error to the truth %.1f -> %.1f mm\n",
                kf.frame_index, d, translation_between(truth[kf.frame_index], kf.world_from_cam) * 1e3,
                translation_between(truth[kf.frame_index], full.keyframes[k].world_from_cam) * 1e3);
    moved += d > 1e-6;
  }
  EXPECT_GE(moved, 2);  // all but keyframe 0, the gauge
  EXPECT_EQ(max_abs_difference(full.keyframes[0].world_from_cam, truth[0]), 0.0);
}

// A calm start looking into one corner, then a burst of fast turning (up to 8.6 degrees a frame)
// through about 150 degrees into parts of the room no frame has seen, then calm again. Run once
// for the tests of activated local BA and its window.
class StrategyBurst : public ::testing::Test {
 protected:
  static constexpr double kThreshold = 1e-3;  // mapping.uncertainty_threshold (the paper's)
  static constexpr int kCalmFrames = 14;      // frames 0-13 turn by 0.6 degrees a frame

  static void SetUpTestSuite() {
    tmp_ = std::make_unique<test::TempDir>();
    std::vector<double> rates(kCalmFrames, 0.01);
    for (double r = 0.025; r < 0.15; r += 0.02) rates.push_back(r);
    for (int k = 0; k < 9; ++k) rates.push_back(0.15);
    for (double r = 0.135; r > 0.01; r -= 0.02) rates.push_back(r);
    for (int k = 0; k < 6; ++k) rates.push_back(0.01);
    yaws_ = yaws_from_rates(rates);
    const test::RoomSequence seq(test::room_camera(kWidth, kHeight), corner_views(yaws_));
    SlamOptions o = room_options();
    o.mapping.uncertainty_threshold = kThreshold;
    ASSERT_TRUE(run_slam(o, seq, tmp_->path(), RunControl{}).ok());
    stats_ = read_stats(tmp_->path());
  }
  static void TearDownTestSuite() { tmp_.reset(); }
  static double yaw_deg(int frame) { return yaws_[frame] * 180 / M_PI; }

  static inline std::unique_ptr<test::TempDir> tmp_;
  static inline std::vector<double> yaws_;
  static inline nlohmann::json stats_;
};

// (b) Activated local BA runs exactly on the frames whose image uncertainty exceeds beta_unc
// (the schedule with no cooldown), and the path has both kinds: it does not fire on the calm
// start, over a map that has seen it, and fires during the burst into unseen parts.
TEST_F(StrategyBurst, LocalBaFiresWhereTheUncertaintyExceedsTheThreshold) {
  const auto& frames = stats_.at("frames");
  ASSERT_EQ(frames.size(), yaws_.size());
  int fired = 0, calm_quiet = 0, burst_fired = 0, burst = 0;
  for (size_t i = 1; i < frames.size(); ++i) {
    const double u = frames.at(i).at("uncertainty").get<double>();
    const bool local = has_event(frames.at(i), "local_ba");
    EXPECT_EQ(local, u > kThreshold) << "frame " << i << ", uncertainty " << u;
    fired += local;
    if (static_cast<int>(i) < kCalmFrames) calm_quiet += !local;
    if (yaws_[i] - yaws_[i - 1] > 0.1) {  // turning faster than 5.7 degrees a frame
      ++burst;
      burst_fired += local;
    }
  }
  std::printf("local BA on %d of %zu frames: quiet on %d of %d calm frames, fired on %d of %d burst frames\n", fired,
              frames.size() - 1, calm_quiet, kCalmFrames - 1, burst_fired, burst);
  EXPECT_TRUE(test::JsonEq(stats_, "/totals/local_ba", fired));
  EXPECT_TRUE(test::JsonEq(stats_, "/totals/local_ba_triggers", fired));
  EXPECT_GE(calm_quiet, kCalmFrames - 3);  // measured: quiet on all 13
  EXPECT_GE(burst_fired, burst / 2);       // measured: fired on all
  EXPECT_GT(burst, 5);
}

// (d) The local BA window holds only keyframes that overlap the current frame. Here the yaw only
// grows, and a keyframe whose view is 110 degrees of yaw or more behind the current frame's
// cannot overlap it: a keyframe counts a point only within 22 degrees of its axis (its image
// less the 20 px border), the current frame's points lie within 42 degrees of its own axis, and
// the two cameras stand within 30 cm, which turns the direction of a point 0.6 m or more away by
// at most 27 degrees; so axes more than 91 degrees apart (plus a few degrees of tracking error)
// share nothing, and 110 degrees of yaw at 20 degrees of pitch is 101 degrees between the axes.
// Such keyframes exist when the late frames of the burst run local BA; a window that ignored the
// scores would take them (fewer than 19 keyframes exist).
TEST_F(StrategyBurst, LocalBaWindowsHoldOnlyOverlappingKeyframes) {
  constexpr double kApartDeg = 110;
  const auto& frames = stats_.at("frames");
  std::vector<int> keyframes;  // frames mapped so far
  int events_with_far_keyframes = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    std::vector<int> window;
    if (has_event(frames.at(i), "local_ba", &window)) {
      EXPECT_FALSE(window.empty()) << "frame " << i;
      for (int k : window) {
        EXPECT_NE(std::find(keyframes.begin(), keyframes.end(), k), keyframes.end()) << "frame " << i;
        EXPECT_LT(yaw_deg(static_cast<int>(i)) - yaw_deg(k), kApartDeg)
            << "frame " << i << " (yaw " << yaw_deg(static_cast<int>(i)) << ") holds keyframe " << k << " (yaw "
            << yaw_deg(k) << ") in its local window";
      }
      events_with_far_keyframes +=
          std::any_of(keyframes.begin(), keyframes.end(),
                      [&](int k) { return yaw_deg(static_cast<int>(i)) - yaw_deg(k) >= kApartDeg; });
    }
    if (!frames.at(i).at("events").empty()) keyframes.push_back(static_cast<int>(i));
  }
  std::printf("%d local BA windows had keyframes %.0f degrees or more away to leave out\n", events_with_far_keyframes,
              kApartDeg);
  EXPECT_GE(events_with_far_keyframes, 2);  // measured: 3
}

// (c) LLCO fires on a path that comes back to its first view: the camera turns away by 30
// degrees and back, then stands at frame 0's pose again. With mapping.loop_min_gap_frames = 12
// the first keyframe is old enough from frame 13 on. Local BA is switched off (a threshold the
// uncertainty cannot exceed), so the co-visibility check runs on every frame. 160x120 pixels:
// a co-visibility point must project 20 px inside the image (supp. A.3, docs/method.md), which
// at this size caps the score of even an identical view at about 0.5 (the inner 120 x 80 of
// 160 x 120), so loop_threshold is lowered to 0.4 from the paper's 0.95.
TEST(Strategy, LlcoFiresWhenThePathComesBack) {
  const test::TempDir tmp;
  std::vector<double> rates(4, 0.01);
  for (int k = 0; k < 10; ++k) rates.push_back(0.05);
  for (int k = 0; k < 10; ++k) rates.push_back(-0.05);
  for (int k = 0; k < 3; ++k) rates.push_back(-0.01);
  std::vector<double> yaws = yaws_from_rates(rates);
  for (int k = 0; k < 3; ++k) yaws.push_back(M_PI / 4);  // frame 0's view again, exactly
  const test::RoomSequence seq(test::room_camera(160, 120), corner_views(yaws));
  ASSERT_EQ(seq.poses().back().matrix(), seq.poses().front().matrix());
  SlamOptions o = room_options();
  o.mapping.uncertainty_threshold = 1.0;  // pixel uncertainty (1 - p)^2 is at most 1
  o.mapping.loop_min_gap_frames = 12;
  o.mapping.loop_threshold = 0.4;
  ASSERT_TRUE(run_slam(o, seq, tmp.path(), RunControl{}).ok());
  const auto st = read_stats(tmp.path());
  const auto& frames = st.at("frames");
  std::vector<int> keyframes;  // frames mapped so far: the keyframe database, in order
  int llco = 0, llco_at_start_view = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    std::vector<int> window;
    if (has_event(frames.at(i), "llco", &window)) {
      ++llco;
      llco_at_start_view += i + 3 >= frames.size();
      ASSERT_FALSE(window.empty()) << "frame " << i;
      // The loop keyframe is more than the gap older; the window is it and every later keyframe.
      EXPECT_GT(static_cast<int>(i) - window.front(), o.mapping.loop_min_gap_frames) << "frame " << i;
      const auto from = std::find(keyframes.begin(), keyframes.end(), window.front());
      EXPECT_EQ(window, std::vector<int>(from, keyframes.end())) << "frame " << i;
    }
    if (!frames.at(i).at("events").empty()) keyframes.push_back(static_cast<int>(i));
  }
  std::printf("LLCO on %d of %zu frames, %d of the last 3 (frame 0's view)\n", llco, frames.size(), llco_at_start_view);
  EXPECT_TRUE(test::JsonEq(st, "/totals/llco", llco));
  EXPECT_GE(llco_at_start_view, 1);
  EXPECT_TRUE(test::JsonEq(st, "/totals/local_ba", 0));
}

}  // namespace
}  // namespace unislam

namespace unislam {
namespace {

// Hard frames (beyond the paper; docs/slam.md, "Hard frames"), end to end on the analytic room.

// The largest position error of frames [from, poses.size()) against `truth`.
double max_position_error(const std::vector<SE3d>& poses, const std::vector<SE3d>& truth, size_t from) {
  double e = 0;
  for (size_t i = from; i < poses.size(); ++i) e = std::max(e, translation_between(poses[i], truth[i]));
  return e;
}

// A slow turn with a burst: frames 8, 9 and 10 each step 5 cm and 2.5 degrees further than the
// turn (a fast-motion burst of three steps), then the turn goes on slowly. The constant-velocity
// start misses the burst's first and last step by 5 cm and the regular budget cannot cover that
// (8 Adam steps of about 2 mm); ICP of the frame's depth against the previous frame's finds it
// (tracking.init = icp).
TEST(Strategy, ABurstIsTrackedFromTheGeometricStartAndLostWithoutIt) {
  // Into a corner (three walls in view: a single wall leaves ICP a direction it cannot observe),
  // turning slowly.
  std::vector<SE3d> truth = corner_views(yaws_from_rates(std::vector<double>(16, 0.01)));
  SE3d step = SE3d::Identity();
  step.translation() = Vec3d(0.03, -0.024, 0.032);  // 5 cm
  step.linear() = so3_exp(2.5 * M_PI / 180 * Vec3d(0.36, 0.8, -0.48));
  SE3d offset = SE3d::Identity();
  for (size_t i = 8; i < truth.size(); ++i) {
    if (i <= 10) offset = offset * step;
    truth[i] = truth[i] * offset;
  }
  const test::RoomSequence seq(test::room_camera(kWidth, kHeight), truth);
  const test::TempDir tmp;
  double err[2];
  for (int k = 0; k < 2; ++k) {
    SlamOptions o = room_options();
    o.tracking.init = k == 0 ? "velocity" : "icp";
    o.system.checkpoint_every = 100;  // the final checkpoint holds every pose
    const std::string dir = tmp.file(o.tracking.init);
    ASSERT_TRUE(run_slam(o, seq, dir, RunControl{}).ok());
    err[k] = max_position_error(read_run_checkpoint(dir).poses, truth, 8);
    const nlohmann::json st = read_stats(dir);
    if (k == 1) {
      for (int f : {8, 11}) {  // the burst's first step and the step after it
        const nlohmann::json& t = st.at("frames").at(f).at("tracking");
        EXPECT_EQ(t.at("start").get<std::string>(), "icp") << f;
        EXPECT_GT(t.at("icp").at("shift_m").get<double>(), 0.04) << f;  // the 5 cm ICP found
      }
      EXPECT_GE(st.at("totals").at("icp_starts").get<int>(), 2);
    } else {
      EXPECT_EQ(st.at("frames").at(8).at("tracking").count("icp"), 0u);
    }
  }
  std::printf("largest position error from the burst on: velocity start %.1f mm, ICP start %.1f mm\n",
              err[0] * 1e3, err[1] * 1e3);
  // Measured: 58 mm with the plain start (29-58 mm on frames 8-14), 15 mm with ICP (3-15 mm on
  // the same frames; 7 mm already before the burst: 256 rays on 80x60 frames).
  EXPECT_GT(err[0], 0.04);
  EXPECT_LT(err[1], 0.025);
  EXPECT_LT(err[1], 0.5 * err[0]);
}

// tracking.recover_residual_m below any residual a frame can reach: every tracked frame is
// tracked again from each start (the previous pose, and the constant-velocity prediction from
// frame 2 on), recorded as failed, and neither mapped nor made a keyframe, so the run's only
// keyframe is frame 0. With the bound at a metre nothing is re-tracked and frames are mapped.
TEST(Strategy, AFrameThatFailsTrackingIsTrackedAgainAndNotMadeAKeyframe) {
  const test::RoomSequence seq(test::room_camera(kWidth, kHeight), slow_walk(9));
  const test::TempDir tmp;
  SlamOptions o = room_options();
  o.system.checkpoint_every = 100;
  o.tracking.iterations_without_velocity = 0;
  o.tracking.recover_residual_m = 1e-9;
  ASSERT_TRUE(run_slam(o, seq, tmp.file("failing"), RunControl{}).ok());
  const nlohmann::json st = read_stats(tmp.file("failing"));
  const RunCheckpoint ck = read_run_checkpoint(tmp.file("failing"));
  ASSERT_EQ(ck.keyframes.size(), 1u);
  EXPECT_EQ(ck.keyframes[0].frame_index, 0);
  for (size_t i = 1; i < 9; ++i) {
    const nlohmann::json& f = st.at("frames").at(i);
    EXPECT_EQ(f.at("tracking").at("recovery").get<std::string>(), "failed") << i;
    EXPECT_TRUE(f.at("events").empty()) << i;
    // The first tracking and one re-tracking per start, each of tracking.iterations.
    EXPECT_EQ(f.at("tracking").at("iterations").get<int>(), 8 * (i == 1 ? 2 : 3)) << i;
  }
  EXPECT_TRUE(test::JsonEq(st, "/totals/unrecovered_frames", 8));
  EXPECT_TRUE(test::JsonEq(st, "/totals/recovered_frames", 0));

  o.tracking.recover_residual_m = 1.0;
  ASSERT_TRUE(run_slam(o, seq, tmp.file("holding"), RunControl{}).ok());
  const nlohmann::json st2 = read_stats(tmp.file("holding"));
  EXPECT_GT(read_run_checkpoint(tmp.file("holding")).keyframes.size(), 1u);
  EXPECT_EQ(st2.at("frames").at(3).at("tracking").at("recovery").get<std::string>(), "");
  EXPECT_TRUE(test::JsonEq(st2, "/totals/unrecovered_frames", 0));
}

// mapping.unmapped_fraction: with the periodic mapping pushed past the end of the run, a frame is
// mapped exactly when its tracking found more of its rays than the bound in unmapped space; the
// turn into the unseen part of the room makes such frames, the calm start none. Off (0), no
// frame past the first is mapped.
TEST(Strategy, FramesLookingIntoUnmappedSpaceAreMappedAtOnce) {
  std::vector<double> rates(6, 0.01);
  for (int k = 0; k < 10; ++k) rates.push_back(0.12);
  const std::vector<double> yaws = yaws_from_rates(rates);
  const test::RoomSequence seq(test::room_camera(kWidth, kHeight), corner_views(yaws));
  const test::TempDir tmp;
  SlamOptions o = room_options();
  o.mapping.every = 1000;
  o.mapping.ba = BaStrategy::kNone;  // no activated local BA either: only the new rule maps
  o.mapping.unmapped_fraction = 0.1;
  ASSERT_TRUE(run_slam(o, seq, tmp.file("on"), RunControl{}).ok());
  const nlohmann::json st = read_stats(tmp.file("on"));
  int mapped = 0;
  for (size_t i = 1; i < yaws.size(); ++i) {
    const nlohmann::json& f = st.at("frames").at(i);
    const double u = f.at("tracking").at("unmapped_fraction").get<double>();
    const bool m = !f.at("events").empty();
    EXPECT_EQ(m, u > 0.1) << "frame " << i << ", unmapped fraction " << u;
    EXPECT_EQ(f.value("mapped_for_unmapped_space", false), m) << i;
    mapped += m;
  }
  std::printf("%d of %zu frames mapped for unmapped space\n", mapped, yaws.size() - 1);
  EXPECT_GE(mapped, 2);
  EXPECT_TRUE(test::JsonEq(st, "/totals/unmapped_mappings", mapped));
  o.mapping.unmapped_fraction = 0;
  ASSERT_TRUE(run_slam(o, seq, tmp.file("off"), RunControl{}).ok());
  const nlohmann::json off = read_stats(tmp.file("off"));
  for (size_t i = 1; i < yaws.size(); ++i) EXPECT_TRUE(off.at("frames").at(i).at("events").empty()) << i;
}

}  // namespace
}  // namespace unislam

namespace unislam {
namespace {

// tracking.icp_min_shift_m / _deg: where ICP moves the prediction by no more than the gate, its
// pose is not offered (no loss is evaluated there, `icp.loss` stays 0) and the frame starts from
// the prediction; with the gate at 0 every valid ICP pose is offered and some win.
TEST(Strategy, TheIcpPoseIsOfferedOnlyPastTheShiftGate) {
  const test::RoomSequence seq(test::room_camera(kWidth, kHeight),
                               corner_views(yaws_from_rates(std::vector<double>(10, 0.01))));
  const test::TempDir tmp;
  SlamOptions o = room_options();
  ASSERT_EQ(o.tracking.init, "icp");  // the preset's
  o.tracking.icp_min_shift_m = 0.01;
  o.tracking.icp_min_shift_deg = 1.0;
  ASSERT_TRUE(run_slam(o, seq, tmp.file("gated"), RunControl{}).ok());
  const nlohmann::json gated = read_stats(tmp.file("gated"));
  int below = 0;
  for (size_t i = 2; i < 10; ++i) {
    const nlohmann::json& t = gated.at("frames").at(i).at("tracking");
    ASSERT_TRUE(t.contains("icp")) << i;
    const nlohmann::json& icp = t.at("icp");
    if (icp.at("shift_m").get<double>() > 0.01 || icp.at("shift_deg").get<double>() > 1.0) continue;
    ++below;
    EXPECT_EQ(icp.at("loss").get<double>(), 0.0) << i;
    EXPECT_NE(t.at("start").get<std::string>(), "icp") << i;
  }
  EXPECT_GE(below, 6);  // a slow turn: ICP agrees with the prediction on (nearly) every frame
  o.tracking.icp_min_shift_m = 0;
  o.tracking.icp_min_shift_deg = 0;
  ASSERT_TRUE(run_slam(o, seq, tmp.file("open"), RunControl{}).ok());
  const nlohmann::json open = read_stats(tmp.file("open"));
  EXPECT_GT(open.at("totals").at("icp_starts").get<int>(), 0);
  EXPECT_GT(open.at("frames").at(5).at("tracking").at("icp").at("loss").get<double>(), 0.0);
}

}  // namespace
}  // namespace unislam
