// End-to-end runs of the SLAM system on a tiny synthetic sequence: the run directory holds its
// outputs, and a run interrupted after its first checkpoint and resumed ends with exactly the
// trajectory of an uninterrupted run (deterministic mode). Accuracy is checked by the
// regression tests in tests/integration.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/trajectory.h"
#include "datasets/dataset.h"
#include "datasets/synth/sequence.h"
#include "slam/system/slam_system.h"

namespace unislam {
namespace {
namespace fs = std::filesystem;

class SlamRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = (fs::temp_directory_path() / ("unislam_run_" + std::to_string(::getpid()))).string();
    synth::SequenceOptions so;
    so.scene = "room";
    so.frames = 14;
    so.width = 96;
    so.height = 72;
    ASSERT_TRUE(synth::write_sequence(so, root_ + "/data").ok());
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  static SlamOptions small_options() {
    SlamOptions o = preset_options("fast", "synthetic").value();
    o.field.log2_table_geometry = 14;
    o.field.log2_table_appearance = 14;
    o.tracking.rays = 256;
    o.tracking.iterations = 4;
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
  static std::string root_;
};
std::string SlamRun::root_;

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

// The two-thread loop is not deterministic, so it is checked for completeness and sanity: every
// frame gets a finite pose near the ground truth of this easy sequence, and an interrupted
// threaded run resumes from its checkpoint to the end.
TEST_F(SlamRun, ThreadedRunTracksEveryFrameAndResumes) {
  auto src = open_dataset(root_ + "/data", "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  SlamOptions o = small_options();
  o.system.mode = "threaded";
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
  auto stats = read_file(dir + "/stats.json");
  ASSERT_TRUE(stats.ok());
  EXPECT_NE(stats->find("\"mode\": \"threaded\""), std::string::npos);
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
  auto stats_text = read_file(dir + "/stats.json");
  ASSERT_TRUE(stats_text.ok());
  const std::string& st = *stats_text;
  EXPECT_NE(st.find("skipped with the constant-velocity pose"), std::string::npos);
  EXPECT_NE(st.find("depth000004.png"), std::string::npos);  // the error names the file
  EXPECT_NE(st.find("no valid depth: constant-velocity pose"), std::string::npos);
  EXPECT_NE(st.find("\"failed_frames\": 1"), std::string::npos);
  EXPECT_NE(st.find("\"no_depth_frames\": 1"), std::string::npos);
  auto cfg = read_file(dir + "/config.resolved.yaml");
  ASSERT_TRUE(cfg.ok());
  EXPECT_EQ(cfg->find("bounds: []"), std::string::npos);  // estimated bounds were written back
}

}  // namespace
}  // namespace unislam
