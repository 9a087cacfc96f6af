// Report tables from fixture run directories: values land in the right cells, repeated runs
// aggregate by median (odd and even counts), files in every format, bad inputs named.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "reports/run_report.h"
#include "slam/system/run_stats.h"
#include "tests/support/run_tool.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

class RunReport : public ::testing::Test {
 protected:
  // One run directory with the given metric values (metres / fractions as the tools write).
  std::string make_run(const std::string& name, const std::string& label, const std::string& scene, double ate_m,
                       double acc_m, double cr5, double psnr, double fps) {
    const std::string dir = root_ + "/" + name;
    // stats.json as the run writes it (its codec), with the values the tables read.
    RunStats stats;
    stats.label = label;
    stats.preset = "paper";
    stats.dataset.root = "/data/" + scene + "/";
    stats.summary.fps = fps;
    stats.summary.tracking_ms_per_iteration = 10.0;
    stats.summary.tracking_iterations_per_frame = 8.0;
    stats.summary.mapping_ms_per_iteration = 20.0;
    stats.summary.mapping_iterations_per_frame = 3.25;
    stats.summary.total_minutes = 1.5;
    stats.summary.parameter_count = 2500000;
    stats.summary.peak_memory_bytes = 104857600;
    EXPECT_TRUE(write_run_stats(dir + "/stats.json", stats).ok());
    json traj = {{"result", {{"ate_m", {{"rmse", ate_m}}}}}};
    EXPECT_TRUE(write_file_atomic(dir + "/metrics/traj.json", traj.dump()).ok());
    json mesh = {{"protocol", {{"name", "co-slam"}, {"culling", {{"mode", "occlusion"}, {"frame_stride", 2}, {"occlusion_eps_m", 0.03}}},
                               {"samples", 200000}, {"icp", true}, {"completion_ratio_thresholds_m", {0.05}}, {"seed", 0}}},
                 {"result", {{"sample_to_sample", {{"accuracy_m", acc_m}, {"completion_m", 2 * acc_m},
                                                   {"completion_ratio", {{{"threshold_m", 0.05}, {"ratio", cr5}}}}}},
                             {"point_to_mesh", {{"accuracy_m", acc_m / 2}, {"completion_m", acc_m}}}}}};
    EXPECT_TRUE(write_file_atomic(dir + "/metrics/mesh.json", mesh.dump()).ok());
    json render = {{"result", {{"psnr_db", psnr}, {"ssim", 0.9}, {"ms_ssim", nullptr}}}};
    EXPECT_TRUE(write_file_atomic(dir + "/metrics/render.json", render.dump()).ok());
    return dir;
  }
  const test::TempDir tmp_;
  const std::string root_ = tmp_.path();
};

const ResultTable* find(const std::vector<ResultTable>& ts, const std::string& id) {
  for (const auto& t : ts)
    if (t.id() == id) return &t;
  return nullptr;
}

TEST_F(RunReport, TablesAggregateRepeatedRunsByMedian) {
  std::vector<RunRecord> runs;
  // "paper" on room: 3 runs (median 1.0 cm), on office: 2 runs (median 2.5 cm).
  for (auto [n, ate] : std::vector<std::pair<const char*, double>>{{"a1", 0.010}, {"a2", 0.030}, {"a3", 0.005}})
    runs.push_back(read_run_dir(make_run(n, "paper", "room", ate, 0.01, 0.9, 25, 2)).value());
  for (auto [n, ate] : std::vector<std::pair<const char*, double>>{{"b1", 0.020}, {"b2", 0.030}})
    runs.push_back(read_run_dir(make_run(n, "paper", "office", ate, 0.02, 0.8, 24, 3)).value());
  runs.push_back(read_run_dir(make_run("c1", "fast", "room", 0.04, 0.03, 0.7, 20, 9)).value());
  EXPECT_EQ(runs[0].scene, "room");
  EXPECT_EQ(runs[0].label, "paper");

  const auto tables = build_report_tables(runs);
  const ResultTable* ate = find(tables, "ate");
  ASSERT_TRUE(ate);
  ASSERT_EQ(ate->rows().size(), 2u);
  EXPECT_EQ(ate->rows()[0].label, "paper");
  EXPECT_DOUBLE_EQ(ate->cell(0, 0)->median, 1.0);  // cm
  EXPECT_EQ(ate->cell(0, 0)->count, 3);
  EXPECT_DOUBLE_EQ(ate->cell(0, 1)->median, 2.5);  // even count: mean of the middle two
  EXPECT_DOUBLE_EQ(ate->cell(0, 2)->median, 1.75); // Avg.
  EXPECT_DOUBLE_EQ(ate->cell(1, 0)->median, 4.0);
  EXPECT_FALSE(ate->cell(1, 1));
  EXPECT_TRUE(ate->is_best(0, 0));
  EXPECT_NE(find(tables, "accuracy")->caption().find("protocol co-slam"), std::string::npos);
  const ResultTable* cr = find(tables, "completion_ratio_5cm");
  ASSERT_TRUE(cr);
  EXPECT_DOUBLE_EQ(cr->cell(0, 0)->median, 90.0);
  EXPECT_TRUE(cr->is_best(0, 0));  // higher is better
  EXPECT_FALSE(find(tables, "ms_ssim"));  // no run had MS-SSIM
  const ResultTable* rt = find(tables, "runtime");
  ASSERT_TRUE(rt);
  EXPECT_DOUBLE_EQ(rt->cell(0, 4)->median, 2.0);  // FPS median of 2,2,2,3,3
  EXPECT_DOUBLE_EQ(rt->cell(0, 6)->median, 2.5);  // params in millions
  EXPECT_TRUE(rt->is_best(1, 4));
  const ResultTable* ab = find(tables, "ablation");
  ASSERT_TRUE(ab);
  EXPECT_DOUBLE_EQ(ab->cell(0, 0)->median, 1.75);  // mean over scenes of the medians
  EXPECT_DOUBLE_EQ(ab->cell(0, 4)->median, 24.5);

  ASSERT_TRUE(write_report_tables(tables, root_ + "/report", {"md", "tex", "csv", "json"}).ok());
  for (const char* f : {"tables.md", "tables.tex", "tables.csv", "tables.json"}) EXPECT_TRUE(fs::exists(root_ + "/report/" + f));
  const std::string csv = read_file(root_ + "/report/tables.csv").value();
  EXPECT_NE(csv.find("\"ate\",\"paper\",0,\"room\",1,0.5,3,3,1"), std::string::npos) << csv;
  const json parsed = json::parse(read_file(root_ + "/report/tables.json").value());
  EXPECT_TRUE(parsed.is_array());
  EXPECT_FALSE(write_report_tables(tables, root_ + "/report", {"docx"}).ok());
}

// The Depth L1 caption says whether the views avoided the dataset's unseen points, per scene
// when the runs differ, and that older files did not record it.
TEST_F(RunReport, DepthL1CaptionSaysWhetherUnseenPointsWereUsed) {
  auto with_depth = [&](const std::string& name, const std::string& scene, const json& unseen) {
    const std::string dir = make_run(name, "paper", scene, 0.01, 0.01, 0.9, 25, 2);
    json d = {{"protocol", {{"name", "co-slam"}, {"depth_l1", {{"variant", "gt-valid"}, {"views", 200}}}}},
              {"result", {{"depth_l1_m", 0.02}}}};
    if (!unseen.is_null()) d["unseen_points"] = unseen;
    EXPECT_TRUE(write_file_atomic(dir + "/metrics/depth_l1.json", d.dump()).ok());
    return read_run_dir(dir).value();
  };
  const json used = {{"used", true}, {"points", 1234}, {"sha256", std::string(64, 'a')}, {"views_redrawn", 3}};
  const json off = {{"used", false}, {"reason", "turned off by the protocol (depth_l1.use_unseen=false)"}};
  auto caption = [](const std::vector<RunRecord>& runs) { return find(build_report_tables(runs), "depth_l1")->caption(); };
  const RunRecord a = with_depth("a", "room", used), b = with_depth("b", "office", off),
                  c = with_depth("c", "lab", nullptr);
  EXPECT_TRUE(a.depth_l1_unseen.value());
  EXPECT_EQ(a.depth_l1_unseen_note, "1234 points");
  EXPECT_NE(caption({a}).find("views redrawn while they see an unseen point"), std::string::npos) << caption({a});
  EXPECT_NE(caption({b}).find("no unseen points, so the views also see what no frame saw (turned off by the protocol"),
            std::string::npos)
      << caption({b});
  EXPECT_NE(caption({c}).find("unseen points not recorded"), std::string::npos) << caption({c});
  EXPECT_NE(caption({a, b, c}).find("unseen points used on room; not used on office; not recorded on lab"),
            std::string::npos)
      << caption({a, b, c});
  EXPECT_EQ(depth_l1_unseen_caption({read_run_dir(make_run("d", "paper", "x", 0.01, 0.01, 0.9, 25, 2)).value()}), "");
}

TEST_F(RunReport, MissingOrBrokenFilesAreNamed) {
  auto missing = read_run_dir(root_ + "/nothing");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("stats.json"), std::string::npos);
  const std::string dir = make_run("x", "paper", "room", 0.01, 0.01, 0.9, 25, 2);
  // stats.json is read strictly: a renamed key is an error naming it.
  const std::string text = read_file(dir + "/stats.json").value();
  const std::string renamed = root_ + "/renamed";
  std::string changed = text;
  changed.replace(changed.find("\"fps\""), 5, "\"FPS\"");
  ASSERT_TRUE(write_file_atomic(renamed + "/stats.json", changed).ok());
  auto bad = read_run_dir(renamed);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find(renamed + "/stats.json"), std::string::npos) << bad.status().message();
  EXPECT_NE(bad.status().message().find("key 'totals.fps': missing"), std::string::npos) << bad.status().message();
  ASSERT_TRUE(write_file_atomic(dir + "/metrics/mesh.json", "{not json").ok());
  auto broken = read_run_dir(dir);
  ASSERT_FALSE(broken.ok());
  EXPECT_NE(broken.status().message().find("mesh.json"), std::string::npos);
}

// A metrics value of the wrong type used to read as "not recorded" (or escape as a bare
// nlohmann exception): it is an error naming the file and the key path, from the library and
// from `unislam report` (exit 1).
TEST_F(RunReport, TypeErrorsInMetricsNameFileAndKey) {
  struct Case {
    const char* file;
    json content;
    std::string key_and_what;
  };
  const json cr_bad = {{"result", {{"sample_to_sample", {{"completion_ratio", {{{"threshold_m", "5cm"}, {"ratio", 0.9}}}}}}}}};
  const std::vector<Case> cases = {
      {"traj.json", {{"result", {{"ate_m", {{"rmse", "0.01"}}}}}}, "key 'result.ate_m.rmse': expected a number"},
      {"traj.json", {{"result", {1, 2}}}, "key 'result': expected an object"},
      {"traj.json", json::array({1}), "key '(top level)': expected an object"},
      {"mesh.json", cr_bad, "key 'result.sample_to_sample.completion_ratio[0].threshold_m': expected a number"},
      {"mesh.json", {{"result", {{"sample_to_sample", {{"completion_ratio", 5}}}}}},
       "key 'result.sample_to_sample.completion_ratio': expected an array"},
      {"mesh.json", {{"protocol", {{"name", "co-slam"}, {"icp", "yes"}}}}, "key 'protocol.icp': expected true or false"},
      {"mesh.json", {{"protocol", {{"culling", {{"mode", 3}}}}}}, "key 'protocol.culling.mode': expected a string"},
      {"depth_l1.json", {{"protocol", {{"depth_l1", {{"views", "all"}}}}}}, "key 'protocol.depth_l1.views': expected a number"},
      {"render.json", {{"result", {{"psnr_db", true}}}}, "key 'result.psnr_db': expected a number"},
  };
  for (size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    const std::string dir = make_run("types" + std::to_string(k), "paper", "room", 0.01, 0.01, 0.9, 25, 2);
    const std::string file = dir + "/metrics/" + c.file;
    ASSERT_TRUE(write_file_atomic(file, c.content.dump()).ok());
    auto r = read_run_dir(dir);
    ASSERT_FALSE(r.ok()) << c.key_and_what;
    EXPECT_EQ(r.status().message(), file + ": " + c.key_and_what);
    if (k == 0) {
      const test::ToolRun run = test::run_unislam("report --out " + root_ + "/out " + dir);
      EXPECT_EQ(run.rc, 1);
      EXPECT_EQ(run.err, "unislam: error: " + file + ": " + c.key_and_what + "\n");
    }
  }
  // null is how a non-finite number is written: not recorded, not an error.
  const std::string dir = make_run("nulls", "paper", "room", 0.01, 0.01, 0.9, 25, 2);
  ASSERT_TRUE(write_file_atomic(dir + "/metrics/traj.json", R"({"result": {"ate_m": {"rmse": null}}})").ok());
  auto r = read_run_dir(dir);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(r->ate_rmse_m.has_value());
  EXPECT_EQ(r->protocol, "co-slam");
}

}  // namespace
}  // namespace unislam
