// The strategy logic of the SLAM run, end to end on the analytic room (tests/support/
// room_sequence.h: a box room traced exactly at scripted camera paths, 80x60 pixels, small
// tables and few rays): what the mapping decides and what it writes back, checked against
// expectations the test derives itself (recorded uncertainties, ground-truth geometry, the
// keyframe database of the run's checkpoints), so that breaking a decision fails a test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/fileutil.h"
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

// Frames that are not keyframes move with the keyframe before them (docs/method.md, "One
// mapping call"): a run stopped after frame 11 (its checkpoint holds every pose as it was then)
// and the same run carried on to frame 23 are the same run up to frame 11 (the synchronous mode
// is deterministic). Between the two, BA moved the keyframes of frames 0-11; every frame there
// that is not a keyframe must have kept its pose relative to the keyframe before it, the frame
// that could not be read (9, constant-velocity pose) included.
TEST(Strategy, FramesThatAreNotKeyframesMoveWithTheirKeyframe) {
  const test::TempDir tmp;
  const test::RoomSequence seq(test::room_camera(kWidth, kHeight), slow_walk(24), /*unreadable=*/{9});
  SlamOptions o = room_options();
  o.system.checkpoint_every = 12;
  RunControl stop;
  stop.stop_after_frames = 12;
  ASSERT_FALSE(run_slam(o, seq, tmp.file("early"), stop).ok());  // stopped on request
  ASSERT_TRUE(run_slam(o, seq, tmp.file("full"), RunControl{}).ok());
  const RunCheckpoint early = read_run_checkpoint(tmp.file("early"));
  const RunCheckpoint full = read_run_checkpoint(tmp.file("full"));
  ASSERT_EQ(early.poses.size(), 12u);
  ASSERT_EQ(full.poses.size(), 24u);
  EXPECT_TRUE(test::JsonEq(read_stats(tmp.file("full")), "/frames/9/handling", "skipped with the constant-velocity pose"));

  std::set<int> keyframe_frames;
  for (const Keyframe& kf : full.keyframes.all()) keyframe_frames.insert(kf.frame_index);
  ASSERT_EQ(keyframe_frames.count(9), 0u);
  int checked = 0, moved = 0;
  for (int j = 1; j < 12; ++j) {
    if (keyframe_frames.count(j)) continue;
    const int k = *std::prev(keyframe_frames.lower_bound(j));  // the keyframe before frame j
    const SE3d rel_early = inverse(early.poses[k]) * early.poses[j];
    const SE3d rel_full = inverse(full.poses[k]) * full.poses[j];
    EXPECT_LT(max_abs_difference(rel_early, rel_full), 1e-9) << "frame " << j << ", keyframe frame " << k;
    ++checked;
    // ... while the keyframe itself moved (else this test would check nothing).
    moved += max_abs_difference(early.poses[k], full.poses[k]) > 1e-6;
  }
  std::printf("%d frames that are not keyframes checked, %d of them after a keyframe that moved\n", checked, moved);
  EXPECT_GE(checked, 4);
  EXPECT_GE(moved, checked / 2);
}

}  // namespace
}  // namespace unislam
