// Result tables: median aggregation (odd and even run counts), best-value marking per column
// direction, and the numbers landing in the right cells of every output format.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "reports/table.h"

namespace unislam {
namespace {

TEST(AggregateRuns, MedianOfOddAndEvenCounts) {
  auto odd = aggregate_runs({5.0, 1.0, 3.0, 9.0, 7.0});
  ASSERT_TRUE(odd);
  EXPECT_EQ(odd->count, 5);
  EXPECT_DOUBLE_EQ(odd->median, 5.0);
  EXPECT_DOUBLE_EQ(odd->min, 1.0);
  EXPECT_DOUBLE_EQ(odd->max, 9.0);
  auto even = aggregate_runs({4.0, 1.0, 10.0, 2.0});
  EXPECT_DOUBLE_EQ(even->median, 3.0);
  EXPECT_EQ(even->count, 4);
  EXPECT_FALSE(aggregate_runs({}));
  // Non-finite runs are dropped, never propagated into a table.
  auto with_nan = aggregate_runs({1.0, std::nan(""), 3.0});
  EXPECT_EQ(with_nan->count, 2);
  EXPECT_DOUBLE_EQ(with_nan->median, 2.0);
}

ResultTable make_table() {
  ResultTable t("ate", "ATE RMSE [cm], protocol co-slam", {{"room", true, 2}, {"office", true, 2}}, true);
  for (double v : {1.0, 3.0, 2.0}) t.add("ours", "room", v);
  for (double v : {0.5, 0.7}) t.add("ours", "office", v);
  t.add("baseline", "room", 1.5);
  t.add("baseline", "office", 0.4);
  t.add("paper", "room", 0.49, true);
  return t;
}

TEST(ResultTable, CellsAveragesAndBestMarks) {
  const ResultTable t = make_table();
  ASSERT_EQ(t.rows().size(), 3u);
  ASSERT_EQ(t.columns().size(), 3u);
  EXPECT_DOUBLE_EQ(t.cell(0, 0)->median, 2.0);
  EXPECT_DOUBLE_EQ(t.cell(0, 1)->median, 0.6);
  EXPECT_DOUBLE_EQ(t.cell(0, 2)->median, 1.3);   // (2.0 + 0.6) / 2
  EXPECT_DOUBLE_EQ(t.cell(1, 2)->median, 0.95);  // (1.5 + 0.4) / 2
  EXPECT_FALSE(t.cell(2, 2));                     // the paper row lacks office: no average
  EXPECT_TRUE(t.is_best(2, 0));                   // 0.49 is the lowest room value
  EXPECT_FALSE(t.is_best(0, 0));
  EXPECT_TRUE(t.is_best(1, 1));
  EXPECT_TRUE(t.is_best(1, 2));
  EXPECT_FALSE(t.is_best(0, 2));
}

TEST(ResultTable, HigherIsBetterColumnsMarkTheMaximum) {
  ResultTable t("psnr", "PSNR", {{"PSNR", false, 2}, {"ATE", true, 2}}, false);
  t.add("a", "PSNR", 30.0);
  t.add("a", "ATE", 2.0);
  t.add("b", "PSNR", 31.0);
  t.add("b", "ATE", 1.0);
  EXPECT_TRUE(t.is_best(1, 0));
  EXPECT_FALSE(t.is_best(0, 0));
  EXPECT_TRUE(t.is_best(1, 1));
}

TEST(ResultTable, MarkdownHasTheNumbersInTheirCells) {
  const std::string md = make_table().to_markdown();
  std::istringstream in(md);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_GE(lines.size(), 7u);
  EXPECT_NE(lines[0].find("protocol co-slam"), std::string::npos);
  EXPECT_EQ(lines[2], "| | room ↓ | office ↓ | Avg. ↓ |");
  EXPECT_EQ(lines[4], "| ours | 2.00 <sub>[1.00, 3.00] n=3</sub> | 0.60 <sub>[0.50, 0.70] n=2</sub> | 1.30 |");
  EXPECT_EQ(lines[5], "| baseline | 1.50 | **0.40** | **0.95** |");
  EXPECT_EQ(lines[6], "| *paper* (paper) | **0.49** | - | - |");
}

TEST(ResultTable, LatexUsesBooktabsAndBold) {
  const std::string tex = make_table().to_latex();
  EXPECT_NE(tex.find("\\toprule"), std::string::npos);
  EXPECT_NE(tex.find("\\bottomrule"), std::string::npos);
  EXPECT_NE(tex.find("baseline & 1.50 & \\textbf{0.40} & \\textbf{0.95} \\\\"), std::string::npos) << tex;
  EXPECT_NE(tex.find("ours & 2.00\\,{\\scriptsize[1.00, 3.00]}"), std::string::npos) << tex;
  EXPECT_NE(tex.find("\\caption{ATE RMSE [cm], protocol co-slam}"), std::string::npos);
}

TEST(ResultTable, CsvAndJsonCarryMedianRangeCountAndBest) {
  const ResultTable t = make_table();
  const std::string csv = t.to_csv();
  EXPECT_NE(csv.find("\"ate\",\"ours\",0,\"room\",2,1,3,3,0\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\"ate\",\"baseline\",0,\"office\",0.4,0.4,0.4,1,1\n"), std::string::npos) << csv;
  const auto j = nlohmann::json::parse(t.to_json());
  EXPECT_EQ(j["rows"][0]["label"], "ours");
  EXPECT_DOUBLE_EQ(j["rows"][0]["cells"]["office"]["median"].get<double>(), 0.6);
  EXPECT_EQ(j["rows"][0]["cells"]["room"]["count"], 3);
  EXPECT_TRUE(j["rows"][2]["reference"].get<bool>());
  EXPECT_TRUE(j["rows"][1]["cells"]["Avg."]["best"].get<bool>());
  EXPECT_FALSE(j["rows"][2]["cells"].contains("office"));
}

}  // namespace
}  // namespace unislam

#include "reports/reference.h"

namespace unislam {
namespace {

TEST(ReferenceTables, ReplicaNumbersLandInTheirCells) {
  auto tables = reference_tables("replica");
  ASSERT_TRUE(tables.ok()) << tables.status().message();
  const ResultTable* ate = nullptr;
  const ResultTable* cr1 = nullptr;
  for (const auto& t : *tables) {
    if (t.id() == "ref_replica_ate") ate = &t;
    if (t.id() == "ref_replica_completion_ratio_1cm_pct") cr1 = &t;
  }
  ASSERT_TRUE(ate && cr1);
  EXPECT_NE(ate->caption().find("reported by the paper"), std::string::npos);
  // Uni-SLAM room0 0.49 cm, average as printed 0.45 (paper Table tab:trackingReplica).
  size_t uni = ate->rows().size();
  for (size_t r = 0; r < ate->rows().size(); ++r)
    if (ate->rows()[r].label == "Uni-SLAM") uni = r;
  ASSERT_LT(uni, ate->rows().size());
  EXPECT_DOUBLE_EQ(ate->cell(uni, 0)->median, 0.49);
  EXPECT_DOUBLE_EQ(ate->cell(uni, 8)->median, 0.45);
  EXPECT_TRUE(ate->is_best(uni, 0));
  // Completion ratio < 1 cm: higher is better; Uni-SLAM office1 88.18 is the column's best.
  for (size_t r = 0; r < cr1->rows().size(); ++r)
    if (cr1->rows()[r].label == "Uni-SLAM") {
      EXPECT_DOUBLE_EQ(cr1->cell(r, 4)->median, 88.18);
      EXPECT_TRUE(cr1->is_best(r, 4));
    }
  EXPECT_FALSE(reference_tables("kitti").ok());
}

}  // namespace
}  // namespace unislam

#include "reports/figures.h"

namespace unislam {
namespace {

TEST(Figures, TopDownPlotDrawsBothPathsInTheirColours) {
  // A square loop in the z = 1 plane (the principal plane); the estimate is offset.
  std::vector<Vec3d> gt, est;
  for (int i = 0; i <= 40; ++i) {
    const double a = 2 * M_PI * i / 40;
    gt.emplace_back(2 * std::cos(a), 2 * std::sin(a), 1.0);
    est.emplace_back(2 * std::cos(a) + 0.3, 2 * std::sin(a), 1.0);
  }
  const ImageU8 img = plot_trajectories_topdown(gt, est, 400, 400);
  ASSERT_EQ(img.width, 400);
  int green = 0, red = 0;
  for (int y = 60; y < 380; ++y)  // below the legend
    for (int x = 0; x < 400; ++x) {
      const uint8_t r = img.at(x, y, 0), g = img.at(x, y, 1), b = img.at(x, y, 2);
      if (g > 140 && r < 100 && b < 100) ++green;
      if (r > 200 && g < 80 && b < 80) ++red;
    }
  EXPECT_GT(green, 300);
  EXPECT_GT(red, 100);
}

TEST(Figures, ColorizeMapsTheRangeEnds) {
  ImageF m(2, 1, 1);
  m.at(0, 0) = 0.0f;
  m.at(1, 0) = 1.0f;
  const ImageU8 c = colorize(m, 0.0f, 1.0f);
  // Jet: low values blue, high values red.
  EXPECT_GT(c.at(0, 0, 2), 100);
  EXPECT_LT(c.at(0, 0, 0), 50);
  EXPECT_GT(c.at(1, 0, 0), 100);
  EXPECT_LT(c.at(1, 0, 2), 50);
  const ImageU8 s = side_by_side({c, c}, 3);
  EXPECT_EQ(s.width, 7);
}

}  // namespace
}  // namespace unislam
