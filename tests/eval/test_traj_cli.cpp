// `unislam eval traj` through the built tool with the inputs evo reads: EuRoC CSV ground truth
// against a TUM estimate, --t-offset, RPE deltas in metres and degrees, and bad input (a
// malformed CSV line, a delta that does not fit its unit, an offset index association cannot
// use) as exit 1 with the message naming the file and line or the flag. Small files, seconds.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "core/trajectory.h"
#include "tests/support/run_tool.h"

#ifndef UNISLAM_BIN
#error "UNISLAM_BIN must name the unislam executable"
#endif

namespace unislam {
namespace {
using test::Contains;
using test::run_unislam;
using test::TempDir;
using test::ToolRun;

// 60 poses on a circle of radius 1.5 m, 6 degrees a frame, 20 Hz, from an EuRoC-like start.
Trajectory circle_gt() {
  Trajectory t;
  t.has_timestamps = true;
  for (int i = 0; i < 60; ++i) {
    const double phi = i * 6.0 * M_PI / 180.0;
    SE3d p = SE3d::Identity();
    p.linear() = so3_exp(Vec3d(0, 0, phi));
    p.translation() = Vec3d(1.5 * std::cos(phi), 1.5 * std::sin(phi), 0.2 * std::sin(3 * phi));
    const int64_t ns = 1403636579763555584 + int64_t(i) * 50000000;
    t.push_back(ns_to_seconds(ns), p);
    t.timestamps_ns.push_back(ns);
  }
  return t;
}

class TrajCli : public ::testing::Test {
 protected:
  void SetUp() override {
    gt_ = circle_gt();
    ASSERT_TRUE(write_trajectory(file("data.csv"), gt_, TrajectoryFormat::kEuroc).ok());
    // The estimate: the same poses on a clock 10 s behind, past the 3 s the trajectory lasts
    // (plain seconds, TUM).
    Trajectory est;
    est.has_timestamps = true;
    for (size_t i = 0; i < gt_.size(); ++i) est.push_back(gt_.timestamps[i] - 10.0, gt_.world_from_cam[i]);
    ASSERT_TRUE(write_trajectory(file("est_tum.txt"), est, TrajectoryFormat::kTum).ok());
  }
  std::string file(const std::string& name) const { return dir_.file(name); }
  std::string traj(const std::string& extra) const {
    return "eval traj --gt " + file("data.csv") + " --est " + file("est_tum.txt") + " " + extra;
  }
  nlohmann::json json_of(const std::string& extra) const {
    const ToolRun r = run_unislam(traj("--json " + extra));
    EXPECT_EQ(r.rc, 0) << r.err;
    return nlohmann::json::parse(r.out, nullptr, false);
  }
  TempDir dir_;
  Trajectory gt_;
};

TEST_F(TrajCli, EurocGroundTruthWithTimeOffset) {
  // Without the offset no stamp is within 0.02 s: an error naming both files.
  const ToolRun none = run_unislam(traj(""));
  EXPECT_EQ(none.rc, 1);
  EXPECT_TRUE(Contains(none.err, file("est_tum.txt") + " vs " + file("data.csv") + ": no associated pose pairs"));
  const auto j = json_of("--t-offset 10");
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["options"]["association"], "tum");
  EXPECT_EQ(j["options"]["est_time_offset_s"], 10.0);
  EXPECT_EQ(j["result"]["association"]["pairs"], 60);
  EXPECT_LT(j["result"]["ate_m"]["max"].get<double>(), 1e-6);
  const ToolRun text = run_unislam(traj("--t-offset 10"));
  EXPECT_EQ(text.rc, 0);
  EXPECT_TRUE(Contains(text.out, "estimate timestamps shifted by +10 s before association"));
}

TEST_F(TrajCli, RpeDeltaInMetresAndDegrees) {
  // A step is a 6 degree turn and a chord of about 2 * 1.5 sin(3 deg) = 0.157 m (plus the
  // height wave): 0.5 m take 4 steps or so, 20 degrees exactly 4 (6 * 4 = 24 >= 20 > 18).
  // Brute force: the starts k whose summed step lengths reach 0.5 m before the end.
  size_t metres_pairs = 0;
  for (size_t k = 0; k < gt_.size(); ++k) {
    double sum = 0;
    for (size_t j = k + 1; j < gt_.size() && sum < 0.5; ++j)
      sum += (gt_.world_from_cam[j].translation() - gt_.world_from_cam[j - 1].translation()).norm();
    metres_pairs += sum >= 0.5 ? 1 : 0;
  }
  ASSERT_GT(metres_pairs, 40u);
  const auto m = json_of("--t-offset 10 --rpe-delta 0.5 --rpe-delta-unit m");
  ASSERT_FALSE(m.is_discarded());
  EXPECT_EQ(m["options"]["rpe_delta_unit"], "metres");
  EXPECT_EQ(m["result"]["rpe_pairs"], metres_pairs);
  const auto d = json_of("--t-offset 10 --rpe-delta 20 --rpe-delta-unit d");
  ASSERT_FALSE(d.is_discarded());
  EXPECT_EQ(d["options"]["rpe_delta_unit"], "degrees");
  EXPECT_EQ(d["result"]["rpe_pairs"], 56);  // k = 0 .. 55 with k + 4
  EXPECT_EQ(d["result"]["rpe_translation_m"]["count"], 56);
  const auto f = json_of("--t-offset 10 --rpe-delta 7");
  EXPECT_EQ(f["options"]["rpe_delta_unit"], "frames");
  EXPECT_EQ(f["result"]["rpe_pairs"], 53);
}

TEST_F(TrajCli, BadInputIsExitOneNamingFileAndLine) {
  // A malformed CSV line in the ground truth.
  std::string text = read_file(file("data.csv")).value();
  const size_t third = text.find('\n', text.find('\n', text.find('\n') + 1) + 1);  // end of line 3
  text.insert(third, ",7");
  ASSERT_TRUE(write_file_atomic(file("data.csv"), text).ok());
  const ToolRun bad = run_unislam(traj("--t-offset 10"));
  EXPECT_EQ(bad.rc, 1);
  EXPECT_EQ(bad.err, "unislam: error: " + file("data.csv") + ":3: expected 8 values as on line 2 (euroc format), got 9\n");
  // Deltas that do not fit their unit, an unknown unit, an offset without timestamps.
  const ToolRun half = run_unislam(traj("--rpe-delta 1.5"));
  EXPECT_EQ(half.rc, 2);  // a usage error: a bad option value
  EXPECT_EQ(half.err, "unislam: error: --rpe-delta: rpe delta in frames must be a whole number >= 1, got 1.5\n");
  const ToolRun neg = run_unislam(traj("--rpe-delta -2 --rpe-delta-unit m"));
  EXPECT_EQ(neg.rc, 2);  // a usage error: a bad option value
  EXPECT_EQ(neg.err, "unislam: error: --rpe-delta: rpe delta in metres must be finite and > 0, got -2\n");
  const ToolRun unit = run_unislam(traj("--rpe-delta-unit r"));
  EXPECT_EQ(unit.rc, 2);  // a usage error: a bad option value
  EXPECT_EQ(unit.err, "unislam: error: --rpe-delta-unit: expected f|m|d (frames, metres, degrees), got r\n");
  Trajectory k = gt_;
  ASSERT_TRUE(write_trajectory(file("a_kitti.txt"), k, TrajectoryFormat::kKitti).ok());
  const ToolRun index =
      run_unislam("eval traj --gt " + file("a_kitti.txt") + " --est " + file("a_kitti.txt") + " --t-offset 1");
  EXPECT_EQ(index.rc, 1);
  EXPECT_EQ(index.err, "unislam: error: " + file("a_kitti.txt") + " vs " + file("a_kitti.txt") +
                           ": a time offset needs timestamp association (tum or nearest), the association is index\n");
}

}  // namespace
}  // namespace unislam
