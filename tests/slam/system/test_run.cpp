// End-to-end runs of the SLAM system on a tiny synthetic sequence: the run directory holds its
// outputs, and a run interrupted after its first checkpoint and resumed ends with exactly the
// trajectory of an uninterrupted run (deterministic mode). Accuracy is checked by the
// regression tests in tests/integration.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/trajectory.h"
#include "datasets/dataset.h"
#include "datasets/synth/sequence.h"
#include "slam/system/slam_system.h"
#include "tests/support/json_assert.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {
namespace fs = std::filesystem;

class SlamRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = std::make_unique<test::TempDir>();
    root_ = tmp_->path();
    synth::SequenceOptions so;
    so.scene = "room";
    so.frames = 14;
    so.width = 96;
    so.height = 72;
    ASSERT_TRUE(synth::write_sequence(so, root_ + "/data").ok());
  }
  static void TearDownTestSuite() { tmp_.reset(); }

  static SlamOptions small_options() {
    SlamOptions o = preset_options("fast", "synthetic").value();
    o.field.log2_table_geometry = 14;
    o.field.log2_table_appearance = 14;
    o.tracking.rays = 256;
    o.tracking.iterations = 4;
    o.tracking.iterations_without_velocity = 9;
    o.mapping.rays = 512;
    o.mapping.iterations = 4;
    o.mapping.first_frame_iterations = 30;
    o.mapping.every = 3;
    o.mesh.voxel_m = 0.08;
    o.system.checkpoint_every = 5;
    o.system.threads = 2;
    return o;
  }
  // Runs until just after frame 7 (past the checkpoint at frame 5) as if killed there, checks
  // that the last checkpoint survives and no final output was written, then resumes to the end.
  static void interrupt_and_resume(const SlamOptions& o, const FrameSource& src, const std::string& dir) {
    RunControl stop;
    stop.stop_after_frames = 7;
    EXPECT_FALSE(run_slam(o, src, dir, stop).ok());
    EXPECT_TRUE(fs::exists(dir + "/checkpoint/state.json"));
    EXPECT_FALSE(fs::exists(dir + "/traj.txt"));  // no half-written final output
    RunControl resume;
    resume.resume = true;
    ASSERT_TRUE(run_slam(o, src, dir, resume).ok());
  }
  static inline std::unique_ptr<test::TempDir> tmp_;
  static inline std::string root_;
};

TEST_F(SlamRun, ResumedRunEndsWithTheUninterruptedTrajectory) {
  auto src = open_dataset(root_ + "/data", "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  const SlamOptions o = small_options();

  const std::string full = root_ + "/full";
  ASSERT_TRUE(run_slam(o, **src, full, RunControl{}).ok());
  for (const char* f : {"config.resolved.yaml", "traj.txt", "traj_tum.txt", "stats.json", "checkpoint/state.json"})
    EXPECT_TRUE(fs::exists(full + "/" + f)) << f;

  const std::string part = root_ + "/part";
  interrupt_and_resume(o, **src, part);

  auto a = read_trajectory(full + "/traj.txt", TrajectoryFormat::kReplica);
  auto b = read_trajectory(part + "/traj.txt", TrajectoryFormat::kReplica);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), 14u);
  ASSERT_EQ(b->size(), 14u);
  for (size_t i = 0; i < a->size(); ++i)
    EXPECT_EQ(a->world_from_cam[i].matrix(), b->world_from_cam[i].matrix()) << "frame " << i;
}

// The mapping schedule's state crosses a checkpoint: with (almost) every frame activating local
// BA and a cooldown of 4 frames, local BA runs on frames 1, 6 and 11. The checkpoint falls after
// frame 4, so a resumed run that forgot the last local BA would run one on frame 5 and end
// elsewhere. The expected decisions are recomputed from the frames' recorded uncertainty.
TEST_F(SlamRun, ResumedRunKeepsTheMappingSchedule) {
  auto src = open_dataset(root_ + "/data", "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  SlamOptions o = small_options();
  const double threshold = 1e-12;  // nearly every tracked frame is "uncertain"
  const int cooldown = 4, every = 3;
  o.mapping.uncertainty_threshold = threshold;
  o.mapping.local_ba_cooldown_frames = cooldown;
  o.mapping.replace_periodic = true;
  o.mapping.every = every;
  const std::string full = root_ + "/sched-full", part = root_ + "/sched-part";
  ASSERT_TRUE(run_slam(o, **src, full, RunControl{}).ok());
  interrupt_and_resume(o, **src, part);
  const std::vector<std::string> dirs = {full, part};
  for (const std::string& dir : dirs) {
    auto text = read_file(dir + "/stats.json");
    ASSERT_TRUE(text.ok());
    const auto st = nlohmann::json::parse(*text);
    const auto& frames = st.at("frames");
    ASSERT_EQ(frames.size(), 14u);
    // Oracle: replay the rule on the recorded uncertainties.
    int triggers = 0, local = 0, replaced = 0, periodic = 0, last = -1;
    std::vector<int> local_frames;
    for (int i = 1; i < 14; ++i) {
      const bool uncertain = frames.at(i).value("uncertainty", 0.0) > threshold;
      triggers += uncertain;
      const bool runs = uncertain && (last < 0 || i - last > cooldown);
      if (runs) {
        last = i;
        ++local;
        local_frames.push_back(i);
      }
      replaced += runs && i % every == 0;
      periodic += !runs && i % every == 0;
    }
    EXPECT_GE(triggers, 10) << dir;  // the threshold makes local BA fire nearly everywhere
    EXPECT_EQ(local_frames, (std::vector<int>{1, 6, 11})) << dir;
    const auto& t = st.at("totals");
    EXPECT_EQ(t.at("local_ba_triggers").get<int>(), triggers) << dir;
    EXPECT_EQ(t.at("local_ba").get<int>(), local) << dir;
    EXPECT_EQ(t.at("cooled_down").get<int>(), triggers - local) << dir;
    EXPECT_EQ(t.at("periodic_replaced").get<int>(), replaced) << dir;
    // The strategy includes global BA, so every periodic mapping that ran was global BA.
    ASSERT_EQ(o.mapping.ba, BaStrategy::kGlobalLocalLlco);
    EXPECT_EQ(t.at("periodic_mappings").get<int>(), periodic) << dir;
    EXPECT_EQ(t.at("global_ba").get<int>(), periodic) << dir;
    for (int i = 1; i < 14; ++i) {
      bool has_local = false, has_periodic = false;
      for (const auto& e : frames.at(i).at("events")) {
        has_local |= e.at("type") == "local_ba";
        has_periodic |= e.at("type") == "global_ba";
      }
      const bool want_local = std::find(local_frames.begin(), local_frames.end(), i) != local_frames.end();
      EXPECT_EQ(has_local, want_local) << dir << " frame " << i;
      EXPECT_EQ(has_periodic, i % every == 0 && !want_local) << dir << " frame " << i;
    }
  }
  auto a = read_trajectory(full + "/traj.txt", TrajectoryFormat::kReplica);
  auto b = read_trajectory(part + "/traj.txt", TrajectoryFormat::kReplica);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), b->size());
  for (size_t i = 0; i < a->size(); ++i)
    EXPECT_EQ(a->world_from_cam[i].matrix(), b->world_from_cam[i].matrix()) << "frame " << i;
}

// The periodic mapping every mapping.every frames is what the BA strategy says: global BA over
// every keyframe when the strategy includes "global", BA over the local window for "local", and
// mapping with the poses fixed for "none" (docs/slam.md, "Ablation switches"). totals counts
// them all as periodic_mappings and only the global ones as global_ba.
TEST_F(SlamRun, GlobalBaCountsOnlyThePeriodicMappingsThatWereGlobalBa) {
  auto src = open_dataset(root_ + "/data", "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  for (const std::string ba : {"none", "local", "global"}) {
    SlamOptions o = small_options();
    o.mapping.ba = parse_ba_strategy(ba).value();
    o.mesh.write = false;
    ASSERT_FALSE(o.mapping.replace_periodic);  // so every periodic frame runs its mapping
    const std::string dir = root_ + "/ba-" + ba;
    ASSERT_TRUE(run_slam(o, **src, dir, RunControl{}).ok()) << ba;
    const auto st = nlohmann::json::parse(read_file(dir + "/stats.json").value());
    int periodic = 0;  // frames 1..13 due for periodic mapping
    for (int i = 1; i < 14; ++i) periodic += i % o.mapping.every == 0;
    ASSERT_EQ(periodic, 4);
    const bool global = ba.find("global") != std::string::npos;
    const std::string periodic_type = global ? "global_ba" : ba == "local" ? "local_mapping" : "mapping";
    std::map<std::string, int> events;
    for (const auto& f : st.at("frames"))
      for (const auto& e : f.at("events")) events[e.at("type").get<std::string>()]++;
    EXPECT_EQ(events[periodic_type], periodic) << ba;
    EXPECT_EQ(events["global_ba"] + events["local_mapping"] + events["mapping"], periodic) << ba;
    const auto& t = st.at("totals");
    EXPECT_EQ(t.at("periodic_mappings").get<int>(), periodic) << ba;
    EXPECT_EQ(t.at("global_ba").get<int>(), global ? periodic : 0) << ba;
    EXPECT_EQ(t.at("global_ba").get<int>(), events["global_ba"]) << ba;
  }
}

// totals.checkpoint_s is the time of the intermediate checkpoints in the loop (the copy into
// memory): part of the frame loop and of no frame, so at most the loop's time outside the frames'
// own times; 0 when none is written (checkpoint_every 0: only the final one, after the loop).
// totals.checkpoint_write_s is their writing on the second thread: positive when there were any.
TEST_F(SlamRun, CheckpointTimeIsTheLoopsTimeOutsideTheFrames) {
  auto src = open_dataset(root_ + "/data", "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  for (const int every : {5, 0}) {
    SlamOptions o = small_options();
    o.system.checkpoint_every = every;
    o.mesh.write = false;
    const std::string dir = root_ + "/ckpt-time-" + std::to_string(every);
    ASSERT_TRUE(run_slam(o, **src, dir, RunControl{}).ok()) << every;
    const auto st = nlohmann::json::parse(read_file(dir + "/stats.json").value());
    double frames_s = 0;
    for (const auto& f : st.at("frames")) frames_s += f.at("ms").get<double>() / 1e3;
    const auto& t = st.at("totals");
    const double checkpoint_s = t.at("checkpoint_s").get<double>();
    const double outside_frames_s = t.at("loop_s").get<double>() - frames_s;
    const double write_s = t.at("checkpoint_write_s").get<double>();
    if (every == 0) {
      EXPECT_EQ(checkpoint_s, 0.0);
      EXPECT_EQ(write_s, 0.0);
    } else {  // checkpoints after frames 4 and 9, each writing a field of 2^14-row tables
      EXPECT_GT(checkpoint_s, 0.0);
      EXPECT_LE(checkpoint_s, outside_frames_s + 1e-6);
      EXPECT_GT(write_s, 0.0);
    }
  }
}

// The two-thread loop is not deterministic, so it is checked for completeness and sanity: every
// frame gets a finite pose near the ground truth of this easy sequence, and an interrupted
// threaded run resumes from its checkpoint to the end.
TEST_F(SlamRun, ThreadedRunTracksEveryFrameAndResumes) {
  auto src = open_dataset(root_ + "/data", "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  SlamOptions o = small_options();
  o.system.mode = RunMode::kThreaded;
  o.system.max_lead = 3;
  o.tracking.iterations = 12;
  o.tracking.rays = 512;
  const std::string dir = root_ + "/threaded";
  interrupt_and_resume(o, **src, dir);
  auto est = read_trajectory(dir + "/traj.txt", TrajectoryFormat::kReplica);
  auto gt = read_trajectory(root_ + "/data/traj.txt", TrajectoryFormat::kReplica);
  ASSERT_TRUE(est.ok() && gt.ok());
  ASSERT_EQ(est->size(), 14u);
  double worst = 0;
  for (size_t i = 0; i < est->size(); ++i) {
    worst = std::max(worst, (est->world_from_cam[i].translation() - gt->world_from_cam[i].translation()).norm());
    EXPECT_TRUE(est->world_from_cam[i].matrix().allFinite()) << "frame " << i;
    // 14 frames of 1.5 cm steps: a tracked pose stays within 10 cm of the truth, where a broken
    // loop (no tracking, wrong map) drifts by the path length.
    EXPECT_LT((est->world_from_cam[i].translation() - gt->world_from_cam[i].translation()).norm(), 0.10)
        << "frame " << i;
  }
  std::printf("threaded: worst position error %.4f m\n", worst);
  nlohmann::json stats;
  ASSERT_TRUE(test::ReadJsonFile(dir + "/stats.json", &stats));
  EXPECT_TRUE(test::JsonEq(stats, "/mode", "threaded"));
}

// Bad frames do not end a run: an unreadable depth file is skipped with the constant-velocity
// pose and a frame without valid depth is not tracked; stats.json says which and how. Without
// bounds.json the bounds are estimated from the first frame.
TEST_F(SlamRun, BadFramesAreRecordedAndHandled) {
  const std::string data = root_ + "/bad-data";
  fs::copy(root_ + "/data", data, fs::copy_options::recursive);
  ASSERT_TRUE(write_file_atomic(data + "/results/depth000004.png", "not a PNG").ok());
  // Frame 8: every depth pixel 0 (no valid depth), a valid 16-bit PNG.
  ASSERT_TRUE(write_depth_png(data + "/results/depth000008.png", DepthImage(96, 72, 1), 6553.5).ok());
  fs::remove(data + "/bounds.json");
  auto src = open_dataset(data, "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  const std::string dir = root_ + "/bad-run";
  ASSERT_TRUE(run_slam(small_options(), **src, dir, RunControl{}).ok());

  auto traj = read_trajectory(dir + "/traj.txt", TrajectoryFormat::kReplica);
  ASSERT_TRUE(traj.ok());
  ASSERT_EQ(traj->size(), 14u);
  for (size_t i = 0; i < traj->size(); ++i) EXPECT_TRUE(traj->world_from_cam[i].matrix().allFinite()) << i;
  nlohmann::json st;
  ASSERT_TRUE(test::ReadJsonFile(dir + "/stats.json", &st));
  EXPECT_TRUE(test::JsonEq(st, "/totals/failed_frames", 1));
  EXPECT_TRUE(test::JsonEq(st, "/totals/no_depth_frames", 1));
  // Frame 4 (unreadable depth) is skipped, its error names the file; no other frame has one.
  EXPECT_TRUE(test::JsonEq(st, "/frames/4/handling", "skipped with the constant-velocity pose"));
  EXPECT_TRUE(test::JsonStringContains(st, "/frames/4/error", "depth000004.png"));
  for (int i = 0; i < 14; ++i)
    EXPECT_EQ(st.at("frames").at(i).contains("error"), i == 4) << "frame " << i;
  // Frame 8 (no valid depth) is read but not tracked.
  EXPECT_TRUE(test::JsonEq(st, "/frames/8/tracking/handling", "no valid depth: constant-velocity pose"));
  EXPECT_TRUE(test::JsonEq(st, "/frames/8/tracking/iterations", 0));
  // Frame 1 has no constant-velocity prediction and gets tracking.iterations_without_velocity.
  for (int i : {1, 2, 3, 5, 6, 7, 9, 13})
    EXPECT_TRUE(test::JsonEq(st, "/frames/" + std::to_string(i) + "/tracking/iterations", i == 1 ? 9 : 4)) << i;
  auto cfg = read_file(dir + "/config.resolved.yaml");
  ASSERT_TRUE(cfg.ok());
  EXPECT_EQ(cfg->find("bounds: []"), std::string::npos);  // estimated bounds were written back
}

}  // namespace
}  // namespace unislam
