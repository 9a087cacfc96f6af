// The evaluation modes of a run, through the built tool: tracking.use_ground_truth (every frame
// takes its ground-truth pose; an upper bound with perfect poses), system.render_final (renders
// from the final map at the final trajectory rather than from the map of each frame's moment) and
// system.render_depth_guide (samples around the frame's measured depth).
// Each run is a few frames of 48x36 with a few iterations.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/run_tool.h"

#ifndef UNISLAM_BIN
#error "UNISLAM_BIN must name the unislam executable"
#endif

namespace unislam {
namespace {
namespace fs = std::filesystem;
using test::Contains;
using test::read_text_file;
using test::run_unislam;
using test::TempDir;
using test::ToolRun;

const std::string kCheap =
    " --preset fast --set system.threads=2 --set tracking.iterations=2 --set tracking.rays=64 --set mapping.iterations=2 "
    "--set mapping.rays=128 --set mapping.first_frame_iterations=5 --set field.log2_table_geometry=10 "
    "--set field.log2_table_appearance=10 --set mesh.write=false ";

class EvalModes : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = std::make_unique<TempDir>();
    const ToolRun r =
        run_unislam("--log-level warning synth --scene room --frames 5 --size 48x36 --out " + data());
    ASSERT_EQ(r.rc, 0) << r.err;
  }
  static void TearDownTestSuite() { tmp_.reset(); }
  static std::string data() { return tmp_->path() + "/data"; }
  static ToolRun run(const std::string& out, const std::string& extra) {
    return run_unislam("run --data " + data() + " --out " + out + kCheap + extra);
  }
  static inline std::unique_ptr<TempDir> tmp_;
};

// The numbers of each non-empty line of a Replica trajectory (16 numbers a line, row-major 4x4).
std::vector<std::vector<double>> pose_rows(const std::string& text) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<double> row;
    double v;
    while (ls >> v) row.push_back(v);
    if (!row.empty()) rows.push_back(row);
  }
  return rows;
}

TEST_F(EvalModes, GroundTruthPosesAreTheTrajectory) {
  TempDir dir;
  const std::string out = dir.file("gt");
  // Tracking disturbed on purpose (a learning rate that would throw the poses off): the
  // ground-truth mode must not track at all.
  const ToolRun r = run(out, "--set tracking.use_ground_truth=true --set mapping.optimize_keyframe_poses=false "
                             "--set tracking.lr_translation=0.5");
  ASSERT_EQ(r.rc, 0) << r.err;
  // Both Replica trajectories: 16 numbers a line; the top 3x4 of each matrix must agree.
  const auto est = pose_rows(read_text_file(out + "/traj.txt"));
  const auto gt = pose_rows(read_text_file(data() + "/traj.txt"));
  ASSERT_EQ(est.size(), 5u);
  ASSERT_EQ(gt.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    ASSERT_EQ(est[i].size(), 16u);
    ASSERT_EQ(gt[i].size(), 16u);
    for (size_t k = 0; k < 12; ++k) EXPECT_NEAR(est[i][k], gt[i][k], 1e-6) << "frame " << i << " entry " << k;
  }
  EXPECT_TRUE(Contains(read_text_file(out + "/stats.json"), "ground-truth pose (tracking.use_ground_truth)"));
  // The same run tracked: the poses differ (the test above can fail).
  const ToolRun tracked = run(dir.file("tracked"), "--set mapping.optimize_keyframe_poses=false "
                                                   "--set tracking.lr_translation=0.5");
  ASSERT_EQ(tracked.rc, 0) << tracked.err;
  EXPECT_NE(read_text_file(dir.file("tracked/traj.txt")), read_text_file(out + "/traj.txt"));
}

TEST_F(EvalModes, GroundTruthPosesWithBaMovingThemAreRefused) {
  TempDir dir;
  const ToolRun r = run(dir.file("gt"), "--set tracking.use_ground_truth=true");
  EXPECT_NE(r.rc, 0);
  EXPECT_TRUE(Contains(r.err, "tracking.use_ground_truth")) << r.err;
  EXPECT_TRUE(Contains(r.err, "mapping.optimize_keyframe_poses=false")) << r.err;
}

TEST_F(EvalModes, FinalRendersComeFromTheFinalMap) {
  TempDir dir;
  // Mapping on every frame and no BA: the last frame's in-loop render and its final render see
  // the same map at the same pose, while frame 0's in-loop render saw only the first mapping.
  const std::string opts = "--set system.render_every=2 --set mapping.every=1 --set mapping.ba=none ";
  const std::string loop = dir.file("loop"), final_dir = dir.file("final");
  ASSERT_EQ(run(loop, opts).rc, 0);
  const ToolRun r = run(final_dir, opts + "--set system.render_final=true");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "renders: 3 views from the final map")) << r.err;
  for (const char* f : {"frame000000", "frame000002", "frame000004"}) {
    EXPECT_TRUE(fs::exists(final_dir + "/renders/color/" + f + ".png")) << f;
    EXPECT_TRUE(fs::exists(final_dir + "/renders/depth/" + f + ".png")) << f;
  }
  EXPECT_FALSE(fs::exists(final_dir + "/renders/color/frame000001.png"));
  const auto bytes = [](const std::string& run_dir, const char* f) {
    return read_text_file(run_dir + "/renders/color/" + std::string(f) + ".png");
  };
  EXPECT_EQ(bytes(final_dir, "frame000004"), bytes(loop, "frame000004"));
  EXPECT_NE(bytes(final_dir, "frame000000"), bytes(loop, "frame000000"));
  // Rendering never changes the poses.
  EXPECT_EQ(read_text_file(final_dir + "/traj.txt"), read_text_file(loop + "/traj.txt"));
}

TEST_F(EvalModes, ADepthGuidedRenderUsesTheFramesDepth) {
  TempDir dir;
  const std::string opts = "--set system.render_every=2 --set system.render_final=true ";
  ASSERT_EQ(run(dir.file("model"), opts).rc, 0);
  const ToolRun r = run(dir.file("guided"), opts + "--set system.render_depth_guide=true");
  ASSERT_EQ(r.rc, 0) << r.err;
  // Same map and poses; only where the samples of each ray lie differs.
  EXPECT_EQ(read_text_file(dir.file("guided/traj.txt")), read_text_file(dir.file("model/traj.txt")));
  for (const char* f : {"frame000000", "frame000002", "frame000004"}) {
    const std::string path = std::string("/renders/depth/") + f + ".png";
    EXPECT_NE(read_text_file(dir.file("guided") + path), read_text_file(dir.file("model") + path)) << f;
  }
}

}  // namespace
}  // namespace unislam
