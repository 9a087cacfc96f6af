// Ablation tables (reports/ablation_report.h): one per group and scene, the group's rows in
// its order with the median and range of their seeds, runs of other labels left out, the
// paper's published rows appended as references (values as printed in the paper, Depth L1
// converted from metres), best values marked among the measured rows only.
#include <gtest/gtest.h>

#include "reports/ablation_report.h"

namespace unislam {
namespace {

RunRecord run(const std::string& label, const std::string& scene, double ate_m, double psnr) {
  RunRecord r;
  r.label = label;
  r.scene = scene;
  r.ate_rmse_m = ate_m;
  r.psnr_db = psnr;
  return r;
}

size_t column(const ResultTable& t, const std::string& name) {
  const auto cols = t.columns();
  for (size_t c = 0; c < cols.size(); ++c)
    if (cols[c].name == name) return c;
  ADD_FAILURE() << t.id() << " has no column " << name;
  return 0;
}

TEST(AblationReport, GroupRowsPerSceneWithThePapersRows) {
  const std::vector<RunRecord> runs = {
      run("full", "room", 0.03, 25.0),    run("full", "room", 0.05, 24.0), run("full", "room", 0.04, 26.0),
      run("rw-none", "room", 0.06, 23.0), run("other", "room", 0.001, 40.0), run("full", "office", 0.02, 27.0),
  };
  const std::vector<AblationGroup> groups = {
      {"rw", "Reweighting", {{"rw-none", "a) none"}, {"full", "d) the method"}}, "reweighting"}};
  auto tables = build_ablation_tables(runs, groups);
  ASSERT_TRUE(tables.ok()) << tables.status().message();
  ASSERT_EQ(tables->size(), 2u);
  const ResultTable& room = (*tables)[0];
  EXPECT_EQ(room.id(), "ablation_rw_room");
  EXPECT_EQ((*tables)[1].id(), "ablation_rw_office");
  // Columns: those a row fills. Ours: ATE, PSNR; the paper's reweighting table adds Depth L1.
  std::vector<std::string> names;
  for (const auto& c : room.columns()) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"ATE [cm]", "Depth L1 [cm]", "PSNR [dB]"}));
  // Rows: the group's order (not the runs'), then the paper's five rows a)-e).
  ASSERT_EQ(room.rows().size(), 7u);
  EXPECT_EQ(room.rows()[0].label, "a) none");
  EXPECT_EQ(room.rows()[1].label, "d) the method");
  EXPECT_FALSE(room.rows()[1].reference);
  EXPECT_EQ(room.rows()[2].label, "a) none");
  EXPECT_TRUE(room.rows()[2].reference);
  EXPECT_EQ(room.rows()[5].label, "d) both, colour unmasked in mapping (the method)");
  const size_t ate = column(room, "ATE [cm]"), depth = column(room, "Depth L1 [cm]"), psnr = column(room, "PSNR [dB]");
  const auto mine = room.cell(1, ate);
  ASSERT_TRUE(mine);
  EXPECT_EQ(mine->count, 3);  // the three seeds of `full` on room; `other` and office not in it
  EXPECT_DOUBLE_EQ(mine->median, 4.0);
  EXPECT_DOUBLE_EQ(mine->min, 3.0);
  EXPECT_DOUBLE_EQ(mine->max, 5.0);
  EXPECT_DOUBLE_EQ(room.cell(1, psnr)->median, 25.0);
  EXPECT_FALSE(room.cell(1, depth));  // not measured
  EXPECT_DOUBLE_EQ(room.cell(5, ate)->median, 2.05);   // the paper's d) row
  EXPECT_DOUBLE_EQ(room.cell(5, depth)->median, 9.9);  // 0.099 m
  EXPECT_DOUBLE_EQ(room.cell(2, psnr)->median, 16.76);
  // Best among our rows only: the paper's 2.05 cm is lower, yet our 4.0 is marked and it is not.
  EXPECT_TRUE(room.is_best(1, ate));
  EXPECT_FALSE(room.is_best(0, ate));
  EXPECT_FALSE(room.is_best(5, ate));
  EXPECT_NE(room.to_markdown().find("| *a) none* (paper) |"), std::string::npos);
  EXPECT_NE(room.caption().find("TUM RGB-D"), std::string::npos);
  // office: only `full` ran there.
  EXPECT_EQ((*tables)[1].rows()[0].label, "d) the method");
  EXPECT_EQ((*tables)[1].rows()[0].runs[0], std::vector<double>{2.0});
}

TEST(AblationReport, PaperTablesAndTheirColumns) {
  const std::vector<RunRecord> runs = {run("full", "room", 0.01, 30.0)};
  auto design = build_ablation_tables(runs, {{"d", "Design", {{"full", "h-h"}}, "design"}});
  ASSERT_TRUE(design.ok());
  const ResultTable& t = (*design)[0];
  // The design table reports reconstruction and its 1 cm completion ratio, which our runs
  // here lack: the columns are the paper's, the paper's rows fill them.
  EXPECT_EQ(t.columns().size(), 6u);
  const size_t cr1 = column(t, "CR<1cm [%]");
  EXPECT_DOUBLE_EQ(t.cell(4, cr1)->median, 66.86);  // h-h-n (the method), after our row and three paper rows
  EXPECT_FALSE(t.cell(0, cr1));
  auto ba = build_ablation_tables(runs, {{"b", "BA", {{"full", "all"}}, "ba"}});
  ASSERT_TRUE(ba.ok());
  EXPECT_EQ((*ba)[0].rows().size(), 6u);
  EXPECT_DOUBLE_EQ((*ba)[0].cell(1, 0)->median, 17.58);  // w/o BA
  // No paper: only our rows; a group none of whose labels ran: no table.
  auto plain = build_ablation_tables(runs, {{"p", "P", {{"full", "x"}}, ""}, {"q", "Q", {{"nope", "y"}}, ""}});
  ASSERT_TRUE(plain.ok());
  ASSERT_EQ(plain->size(), 1u);
  EXPECT_EQ((*plain)[0].rows().size(), 1u);
  EXPECT_EQ(build_ablation_tables(runs, {{"x", "X", {{"full", "x"}}, "tum"}}).status().message(),
            "ablation group 'x': unknown paper table 'tum' (expected reweighting, ba or design)");
}

}  // namespace
}  // namespace unislam
