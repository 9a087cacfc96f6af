// Pareto study: the front against a brute-force oracle (ties included), per-scene medians and the
// conservative aggregate on fixture run directories, the written files (PNG size and content),
// and errors that name the run directory (library and, when the tool is built, `unislam report
// --pareto` with its exit codes).
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "reports/pareto.h"
#include "slam/system/run_stats.h"
#include "tests/support/run_tool.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

// The definition, pair by pair: i is dominated when some j is at least as fast and at most as
// wrong, and strictly better in one of the two.
std::vector<bool> front_oracle(const std::vector<ParetoPoint>& p) {
  std::vector<bool> out(p.size(), true);
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = 0; j < p.size(); ++j)
      if (j != i && p[j].fps >= p[i].fps && p[j].error <= p[i].error &&
          (p[j].fps > p[i].fps || p[j].error < p[i].error))
        out[i] = false;
  return out;
}

TEST(ParetoFront, HandMadeCasesWithTies) {
  // (2, 1) beats both copies of (1, 1) and (2, 2); (0.5, 0.5) is slower but more accurate.
  const std::vector<ParetoPoint> p = {{1, 1}, {1, 1}, {2, 2}, {2, 1}, {0.5, 0.5}};
  EXPECT_EQ(pareto_front(p), (std::vector<bool>{false, false, false, true, true}));
  // Equal points do not dominate each other.
  EXPECT_EQ(pareto_front({{3, 1}, {3, 1}}), (std::vector<bool>{true, true}));
  // Same FPS: only the smaller error survives; same error: only the faster.
  EXPECT_EQ(pareto_front({{3, 1}, {3, 2}, {1, 1}}), (std::vector<bool>{true, false, false}));
  EXPECT_TRUE(pareto_front({}).empty());
  EXPECT_EQ(pareto_front({{1, 5}}), std::vector<bool>{true});
  EXPECT_THROW(pareto_front({{1, std::nan("")}}), ContractError);
}

TEST(ParetoFront, MatchesBruteForceOracleOnRandomPoints) {
  std::mt19937 rng(20250301);
  int fronts_with_ties = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = std::uniform_int_distribution<int>(0, 30)(rng);
    // Half the trials on a coarse integer grid, so equal FPS, equal errors and equal points occur.
    const bool grid = trial % 2 == 0;
    std::uniform_int_distribution<int> cell(0, 5);
    std::uniform_real_distribution<double> cont(0.0, 10.0);
    std::vector<ParetoPoint> p(n);
    for (auto& q : p) q = grid ? ParetoPoint{double(cell(rng)), double(cell(rng))} : ParetoPoint{cont(rng), cont(rng)};
    const auto expected = front_oracle(p);
    ASSERT_EQ(pareto_front(p), expected) << "trial " << trial << ", n " << n;
    for (size_t i = 0; i < p.size(); ++i)
      for (size_t j = i + 1; j < p.size(); ++j)
        if (expected[i] && expected[j] && p[i].fps == p[j].fps && p[i].error == p[j].error) ++fronts_with_ties;
  }
  EXPECT_GT(fronts_with_ties, 0);  // the grid trials did exercise equal points on the front
}

class ParetoStudyTest : public ::testing::Test {
 protected:
  // A run directory as `unislam run` + `unislam eval ... --json` write it (metres, fractions);
  // a negative accuracy leaves out metrics/mesh.json, a negative ATE metrics/traj.json.
  std::string make_run(const std::string& name, const std::string& label, const std::string& scene, double fps,
                       double ate_m, double acc_m, double cr5 = 0.99) {
    const std::string dir = root_ + "/" + name;
    RunStats stats;  // as the run writes it (its codec)
    stats.label = label;
    stats.preset = "paper";
    stats.dataset.root = "/data/" + scene + "/";
    stats.summary.fps = fps;
    EXPECT_TRUE(write_run_stats(dir + "/stats.json", stats).ok());
    if (ate_m >= 0) {
      json traj = {{"result", {{"ate_m", {{"rmse", ate_m}}}}}};
      EXPECT_TRUE(write_file_atomic(dir + "/metrics/traj.json", traj.dump()).ok());
    }
    if (acc_m >= 0) {
      json mesh = {{"protocol", {{"name", "co-slam"}}},
                   {"result", {{"sample_to_sample", {{"accuracy_m", acc_m}, {"completion_m", 2 * acc_m},
                                                     {"completion_ratio", {{{"threshold_m", 0.05}, {"ratio", cr5}}}}}}}}};
      EXPECT_TRUE(write_file_atomic(dir + "/metrics/mesh.json", mesh.dump()).ok());
    }
    return dir;
  }
  RunRecord rec(const std::string& dir) { return read_run_dir(dir).value(); }

  // Three labels on two scenes:
  //   base: room 3 seeds, office 2 seeds; cheap: faster but worse; partial: room only.
  std::vector<RunRecord> fixture() {
    std::vector<RunRecord> r;
    r.push_back(rec(make_run("base-room-0", "base", "room", 4.0, 0.010, 0.012, 0.98)));
    r.push_back(rec(make_run("base-room-1", "base", "room", 6.0, 0.030, 0.010, 0.96)));
    r.push_back(rec(make_run("base-room-2", "base", "room", 5.0, 0.020, 0.011, 0.99)));
    r.push_back(rec(make_run("base-office-0", "base", "office", 3.0, 0.012, 0.020, 0.90)));
    r.push_back(rec(make_run("base-office-1", "base", "office", 5.0, 0.016, -1)));  // no mesh metrics
    r.push_back(rec(make_run("cheap-room-0", "cheap", "room", 9.0, 0.040, 0.030, 0.95)));
    r.push_back(rec(make_run("cheap-office-0", "cheap", "office", 8.0, 0.050, 0.025, 0.97)));
    r.push_back(rec(make_run("partial-room-0", "partial", "room", 20.0, 0.001, 0.001)));
    return r;
  }
  const test::TempDir tmp_;
  const std::string root_ = tmp_.path();
};

TEST_F(ParetoStudyTest, MedianPerSceneAndConservativeAggregate) {
  const ParetoStudy s = build_pareto_study(fixture()).value();
  ASSERT_EQ(s.scenes, (std::vector<std::string>{"room", "office"}));
  ASSERT_EQ(s.rows.size(), 3u);
  // Sorted by aggregate FPS (cheap 8 > base 4); partial has no office run, so no aggregate: last.
  EXPECT_EQ(s.rows[0].label, "cheap");
  EXPECT_EQ(s.rows[1].label, "base");
  EXPECT_EQ(s.rows[2].label, "partial");

  const ParetoRow& base = s.rows[1];
  const ParetoCell& room = base.per_scene[0];
  const ParetoCell& office = base.per_scene[1];
  EXPECT_EQ(room.runs, 3);
  EXPECT_DOUBLE_EQ(*room.fps, 5.0);     // median of 4, 6, 5
  EXPECT_DOUBLE_EQ(*room.ate_m, 0.020); // median of 0.01, 0.03, 0.02
  EXPECT_DOUBLE_EQ(*room.accuracy_m, 0.011);
  EXPECT_DOUBLE_EQ(*room.completion_m, 0.022);
  EXPECT_DOUBLE_EQ(*room.completion_ratio_5cm, 0.98);
  EXPECT_EQ(office.runs, 2);
  EXPECT_DOUBLE_EQ(*office.fps, 4.0);      // even count: mean of the middle two
  EXPECT_DOUBLE_EQ(*office.ate_m, 0.014);
  EXPECT_DOUBLE_EQ(*office.accuracy_m, 0.020);  // only the run that has mesh metrics
  EXPECT_DOUBLE_EQ(*office.completion_ratio_5cm, 0.90);
  // Conservative: the slowest scene's FPS, the worst scene's errors, the lowest CR.
  EXPECT_EQ(base.aggregate.runs, 5);
  EXPECT_DOUBLE_EQ(*base.aggregate.fps, 4.0);
  EXPECT_DOUBLE_EQ(*base.aggregate.ate_m, 0.020);
  EXPECT_DOUBLE_EQ(*base.aggregate.accuracy_m, 0.020);
  EXPECT_DOUBLE_EQ(*base.aggregate.completion_m, 0.040);
  EXPECT_DOUBLE_EQ(*base.aggregate.completion_ratio_5cm, 0.90);
  const ParetoRow& cheap = s.rows[0];
  EXPECT_DOUBLE_EQ(*cheap.aggregate.fps, 8.0);
  EXPECT_DOUBLE_EQ(*cheap.aggregate.ate_m, 0.050);
  EXPECT_DOUBLE_EQ(*cheap.aggregate.accuracy_m, 0.030);
  EXPECT_DOUBLE_EQ(*cheap.aggregate.completion_ratio_5cm, 0.95);

  // Both complete labels trade speed for error, so both are on both fronts; the partial label,
  // which would dominate everything on room alone, is on neither.
  EXPECT_EQ(base.on_ate_front, std::optional<bool>(true));
  EXPECT_EQ(cheap.on_ate_front, std::optional<bool>(true));
  EXPECT_EQ(base.on_accuracy_front, std::optional<bool>(true));
  const ParetoRow& partial = s.rows[2];
  EXPECT_FALSE(partial.aggregate.fps);
  EXPECT_FALSE(partial.aggregate.ate_m);
  EXPECT_FALSE(partial.on_ate_front);
  EXPECT_FALSE(partial.on_accuracy_front);
  EXPECT_EQ(partial.per_scene[1].runs, 0);

  const std::string csv = pareto_csv(s);
  EXPECT_EQ(csv.rfind("# ", 0), 0u);  // header lines first
  EXPECT_NE(csv.find("minimum over scenes"), std::string::npos);
  EXPECT_NE(csv.find("label,room:runs,room:fps,room:ate_cm"), std::string::npos) << csv;
  // base: room 3 5 2 1.1 2.2 98, office 2 4 1.4 2 4 90, all 5 4 2 2 4 90, fronts 1 1.
  EXPECT_NE(csv.find("\nbase,3,5,2,1.1,2.2,98,2,4,1.4,2,4,90,5,4,2,2,4,90,1,1\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\npartial,1,20,0.1,0.1,0.2,99,0,,,,,,1,,,,,,,\n"), std::string::npos) << csv;
  const std::string md = pareto_markdown(s);
  EXPECT_NE(md.find("conservative"), std::string::npos);
  EXPECT_NE(md.find("| base | 3/2 | 5.00 | 2.00 | 1.10 | 2.20 | 98.00 | 4.00 | 1.40 | 2.00 | 4.00 | 90.00 | 4.00 | "
                    "2.00 | 2.00 | 4.00 | 90.00 | yes | yes |"),
            std::string::npos)
      << md;
}

TEST_F(ParetoStudyTest, DominatedLabelIsOffTheFront) {
  std::vector<RunRecord> r = fixture();
  // Slower than cheap and worse in both errors: dominated on both fronts.
  r.push_back(rec(make_run("slow-room-0", "slow", "room", 7.0, 0.060, 0.040)));
  r.push_back(rec(make_run("slow-office-0", "slow", "office", 7.5, 0.055, 0.035)));
  const ParetoStudy s = build_pareto_study(r).value();
  const auto slow = std::find_if(s.rows.begin(), s.rows.end(), [](const ParetoRow& x) { return x.label == "slow"; });
  ASSERT_NE(slow, s.rows.end());
  EXPECT_EQ(slow - s.rows.begin(), 1);  // aggregate FPS 7 between cheap (8) and base (4)
  EXPECT_EQ(slow->on_ate_front, std::optional<bool>(false));
  EXPECT_EQ(slow->on_accuracy_front, std::optional<bool>(false));
  EXPECT_NE(pareto_markdown(s).find("| slow | 1/1 |"), std::string::npos);
}

TEST_F(ParetoStudyTest, WritesTablesAndFigureOfTheRequestedSize) {
  const ParetoStudy s = build_pareto_study(fixture()).value();
  const std::string out = root_ + "/report";
  ASSERT_TRUE(write_pareto(s, out, 900, 500).ok());
  EXPECT_TRUE(fs::exists(out + "/pareto.md"));
  EXPECT_TRUE(fs::exists(out + "/pareto.csv"));
  const ImageU8 png = read_rgb8(out + "/pareto.png").value();
  EXPECT_EQ(png.width, 900);
  EXPECT_EQ(png.height, 500);
  // Something is drawn in each panel, and the front markers (red) are there in each.
  for (int half = 0; half < 2; ++half) {
    int ink = 0, red = 0;
    for (int y = 60; y < png.height; ++y)
      for (int x = half * 450; x < (half + 1) * 450; ++x) {
        const int r = png.at(x, y, 0), g = png.at(x, y, 1), b = png.at(x, y, 2);
        ink += r + g + b < 300;
        red += r > 180 && g < 80 && b < 80;
      }
    EXPECT_GT(ink, 500) << "panel " << half;
    EXPECT_GT(red, 50) << "panel " << half;
  }
}

TEST_F(ParetoStudyTest, RunsWithoutSpeedOrTrackingErrorAreNamed) {
  auto missing = read_run_dir(root_ + "/no-stats");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("stats.json"), std::string::npos);

  const std::string no_traj = make_run("no-traj", "base", "room", 5.0, -1, 0.01);
  auto e1 = build_pareto_study({rec(make_run("ok", "base", "room", 5.0, 0.01, 0.01)), rec(no_traj)});
  ASSERT_FALSE(e1.ok());
  EXPECT_NE(e1.status().message().find(no_traj), std::string::npos) << e1.status().message();
  EXPECT_NE(e1.status().message().find("ATE"), std::string::npos);

  // A speed that is not a number (stats.json null) is no speed.
  const std::string no_fps = root_ + "/no-fps";
  RunStats stats;
  stats.label = "base";
  stats.summary.fps = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(write_run_stats(no_fps + "/stats.json", stats).ok());
  auto e2 = build_pareto_study({rec(no_fps)});
  ASSERT_FALSE(e2.ok());
  EXPECT_NE(e2.status().message().find(no_fps), std::string::npos);
  EXPECT_NE(e2.status().message().find("FPS"), std::string::npos);

  EXPECT_FALSE(build_pareto_study({}).ok());
}

#ifdef UNISLAM_BIN
// The tool's exit status and output (stdout and stderr together).
std::pair<int, std::string> run_tool(const std::string& args) {
  const test::ToolRun r = test::run_unislam(args);
  return {r.rc, r.out + r.err};
}

TEST_F(ParetoStudyTest, ReportCommandWritesTheStudyAndNamesBadRuns) {
  std::string dirs;
  for (const char* n : {"base-room-0", "base-office-0", "cheap-room-0", "cheap-office-0"}) dirs += " " + root_ + "/" + n;
  fixture();
  const std::string out = root_ + "/cli";
  auto [rc, text] = run_tool("report --pareto" + dirs + " --out " + out);
  EXPECT_EQ(rc, 0) << text;
  for (const char* f : {"pareto.md", "pareto.csv", "pareto.png"}) EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  EXPECT_FALSE(fs::exists(out + "/tables.md"));

  auto [rc1, t1] = run_tool("report --pareto" + dirs + " " + root_ + "/nowhere --out " + out);
  EXPECT_EQ(rc1, 1) << t1;
  EXPECT_NE(t1.find(root_ + "/nowhere"), std::string::npos) << t1;
  const std::string no_traj = make_run("no-traj", "base", "room", 5.0, -1, 0.01);
  auto [rc2, t2] = run_tool("report --pareto" + dirs + " " + no_traj + " --out " + out);
  EXPECT_EQ(rc2, 1) << t2;
  EXPECT_NE(t2.find(no_traj), std::string::npos) << t2;
  auto [rc3, t3] = run_tool("report --pareto" + dirs + " --reference replica --out " + out);
  EXPECT_EQ(rc3, 2) << t3;  // usage: the reference tables do not belong in the study
  auto [rc4, t4] = run_tool("report --help");
  EXPECT_EQ(rc4, 0);
  EXPECT_NE(t4.find("--pareto"), std::string::npos) << t4;
}
#endif

}  // namespace
}  // namespace unislam
