// CI regression: the whole pipeline (unislam synth -> run -> eval) on tiny synthetic sequences,
// asserting ATE, accuracy and completion ratio against thresholds set from measured values with
// a documented margin (docs/regression.md); the synchronous ATE bound is tight enough that
// running without BA fails it. A further case breaks the pipeline on purpose
// (tracking disabled) and asserts that the same thresholds catch it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {
using json = nlohmann::json;

// Measured on the reference configuration below (docs/regression.md); thresholds add margin.
// The synchronous loop is deterministic, so its ATE bound is tight: measured 0.62 cm, bound
// 0.70 cm (1.13x); with mapping.ba=none 0.90 cm, outside it (docs/regression.md).
constexpr double kMaxAteRmseM = 0.0070;
// The two-thread loop depends on thread timing: measured 0.53 cm, 0.61 cm and 1.02 cm on other
// days; 1.5x the largest. (BA thrown away measured 0.66 cm there, before mapping.moving_margin_m:
// the synchronous case is the one that guards BA.)
constexpr double kMaxAteRmseThreadedM = 0.015;
constexpr double kMaxAccuracyM = 0.010;   // measured 0.53 cm: ~2x margin
constexpr double kMinCompletionRatio5cm = 0.97;  // measured 99.7 %

// The suite's folder (data and runs), created in SetUpTestSuite and removed in TearDownTestSuite.
std::unique_ptr<test::TempDir> g_root;
std::string root() { return g_root->path(); }

int sh(const std::string& args) {
  const std::string cmd = std::string(UNISLAM_BIN) + " --log-level warning " + args;
  return std::system(cmd.c_str());
}

json read_json(const std::string& path) { return json::parse(read_file(path).value()); }

struct Scores {
  double ate_m = 0, acc_m = 0, cr5 = 0;
};

// Runs the SLAM with extra --set options on the shared sequence and scores it. With
// `must_succeed` false (a deliberately broken pipeline) an evaluation that refuses the output
// (e.g. culling removes every face of a garbage mesh) scores as a failure instead of an error.
Scores run_and_score(const std::string& name, const std::string& sets, bool must_succeed = true) {
  const std::string data = root() + "/data", run = root() + "/" + name;
  EXPECT_EQ(sh("run --data " + data + " --preset fast --out " + run + " --seed 0 --threads 2 " +
               "--set mesh.voxel_m=0.02 " + sets),
            0);
  Scores s;
  s.ate_m = s.acc_m = std::numeric_limits<double>::infinity();
  const int rc_traj = sh("eval traj --gt " + data + "/traj.txt --est " + run + "/traj.txt --json > " + run + "/traj.json");
  const int rc_mesh = sh("eval mesh --gt " + data + "/mesh.ply --est " + run + "/mesh.ply --protocol co-slam --data " +
                         data + " --json > " + run + "/mesh.json");
  if (must_succeed) {
    EXPECT_EQ(rc_traj, 0);
    EXPECT_EQ(rc_mesh, 0);
  }
  if (rc_traj == 0) s.ate_m = read_json(run + "/traj.json")["result"]["ate_m"]["rmse"].get<double>();
  if (rc_mesh == 0) {
    const json m = read_json(run + "/mesh.json");
    s.acc_m = m["result"]["sample_to_sample"]["accuracy_m"].get<double>();
    for (const auto& c : m["result"]["sample_to_sample"]["completion_ratio"])
      if (std::abs(c["threshold_m"].get<double>() - 0.05) < 1e-9) s.cr5 = c["ratio"].get<double>();
  }
  std::printf("[regression] %s: ATE %.2f cm, accuracy %.2f cm, completion ratio < 5 cm %.1f %%\n", name.c_str(),
              100 * s.ate_m, 100 * s.acc_m, 100 * s.cr5);
  return s;
}

class Regression : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    g_root = std::make_unique<test::TempDir>();
    ASSERT_EQ(sh("synth --scene room --out " + root() + "/data --frames 80 --size 320x240 --seed 0"), 0);
  }
  static void TearDownTestSuite() { g_root.reset(); }
};

TEST_F(Regression, FastPresetOnTheCleanRoomMeetsItsThresholds) {
  const Scores s = run_and_score("fast", "");
  EXPECT_LT(s.ate_m, kMaxAteRmseM);
  EXPECT_LT(s.acc_m, kMaxAccuracyM);
  EXPECT_GT(s.cr5, kMinCompletionRatio5cm);
}

// The two-thread loop is not deterministic; it must meet the same accuracy and completion
// thresholds and its own ATE bound (measured 1.1 cm ATE on 100 frames against 0.9 cm for the
// synchronous loop, docs/slam.md).
TEST_F(Regression, ThreadedModeMeetsTheSameThresholds) {
  const Scores s = run_and_score("threaded", "--set system.mode=threaded");
  EXPECT_LT(s.ate_m, kMaxAteRmseThreadedM);
  EXPECT_LT(s.acc_m, kMaxAccuracyM);
  EXPECT_GT(s.cr5, kMinCompletionRatio5cm);
}

TEST_F(Regression, BrokenPipelineIsCaught) {
  // Tracking off: poses stay at the constant-velocity prediction from the first frame.
  const Scores s = run_and_score("no-tracking", "--set tracking.enabled=false", /*must_succeed=*/false);
  EXPECT_TRUE(s.ate_m > kMaxAteRmseM || s.acc_m > kMaxAccuracyM || s.cr5 < kMinCompletionRatio5cm);
}

}  // namespace
}  // namespace unislam
