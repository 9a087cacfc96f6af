// The matrix spec (matrix/spec.h) and the planned folder (matrix/plan.h): the issue's example
// plans 8 cells in the documented order; each bad input is refused with the file, the line, the
// key and what was expected, before any work; the resolved spec reads back to itself; a folder
// planned from another spec is refused; the cell states follow the markers and the lock; the
// Slurm script holds the array, the per-task logs and --requeue.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "matrix/plan.h"
#include "matrix/slurm.h"
#include "matrix/spec.h"
#include "tests/support/run_tool.h"

namespace unislam::matrix {
namespace {
namespace fs = std::filesystem;
using test::Contains;
using test::run_unislam;
using test::TempDir;

const char* kIssueExample = R"(datasets: [data/room, data/office]
presets: [fast]
seeds: [0, 1]
variants:
  base: {}
  notrackmask: {tracking.reweight.rgb: false}
evaluations: [traj]
)";

std::string parse_error(const std::string& yaml) {
  auto s = parse_spec(yaml, "spec.yaml", "/base");
  return s.ok() ? "(parsed)" : s.status().message();
}

TEST(MatrixSpec, IssueExamplePlansEightCellsSeedsOutermost) {
  auto s = parse_spec(kIssueExample, "spec.yaml", "/base");
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->datasets.size(), 2u);
  EXPECT_EQ(s->datasets[0].path, "/base/data/room");
  EXPECT_EQ(s->datasets[1].name, "office");
  const auto cells = expand_cells(*s, "/m");
  ASSERT_EQ(cells.size(), 8u);  // 2 datasets x 1 preset x 2 seeds x 2 variants
  const std::vector<std::string> labels = {"room/base/s0",   "room/notrackmask/s0", "office/base/s0",
                                           "office/notrackmask/s0", "room/base/s1", "room/notrackmask/s1",
                                           "office/base/s1", "office/notrackmask/s1"};
  for (size_t i = 0; i < cells.size(); ++i) {
    EXPECT_EQ(cells[i].index, static_cast<int>(i));
    EXPECT_EQ(cells[i].label, labels[i]);
    EXPECT_EQ(cells[i].run_dir, "/m/runs/" + labels[i]);
  }
  EXPECT_EQ(run_label(*s, cells[1]), "notrackmask");
  ASSERT_EQ(s->variants[1].sets.size(), 1u);
  EXPECT_EQ(override_text(s->variants[1].sets[0]), "tracking.reweight.rgb=false");
}

// depth-l1 uses the dataset's unseen points unless `unseen: false`; the resolved form names the
// key only when it is off, so specs written before it resolve as they did.
TEST(MatrixSpec, DepthL1UnseenKey) {
  const std::string head = "datasets: [d/x]\npresets: [fast]\nseeds: [0]\nevaluations: [{mesh: {protocol: co-slam}}, ";
  auto on = parse_spec(head + "depth-l1]\n", "f", "/");
  auto off = parse_spec(head + "{depth-l1: {unseen: false}}]\n", "f", "/");
  ASSERT_TRUE(on.ok() && off.ok()) << on.status().message() << off.status().message();
  EXPECT_TRUE(on->evaluations[1].unseen);
  EXPECT_FALSE(off->evaluations[1].unseen);
  EXPECT_EQ(resolved_spec_yaml(*on).find("unseen"), std::string::npos);
  EXPECT_NE(resolved_spec_yaml(*off).find("unseen: false"), std::string::npos);
  auto back = parse_spec(resolved_spec_yaml(*off), "f", "/");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_FALSE(back->evaluations[1].unseen);
  EXPECT_FALSE(parse_spec(head + "{depth-l1: {unseen: maybe}}]\n", "f", "/").ok());
}

TEST(MatrixSpec, SeveralPresetsNameThePresetInLabels) {
  auto s = parse_spec("datasets: [d/x]\npresets: [fast, paper]\nseeds: [3]\nevaluations: [traj]\n", "f", "/");
  ASSERT_TRUE(s.ok()) << s.status().message();
  const auto cells = expand_cells(*s, "/m");
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_EQ(cells[1].label, "x/paper/base/s3");
  EXPECT_EQ(run_label(*s, cells[1]), "paper:base");  // never merged with fast's runs as seeds
}

TEST(MatrixSpec, BadInputNamesFileLineKeyAndExpectation) {
  EXPECT_EQ(parse_error("datasets: [a]\npresets: [fast]\nseeds: [0]\nevaluations: [traj]\ncolour: 1\n"),
            "spec.yaml:5: colour: unknown key (expected one of datasets, presets, configs, seeds, variants, set, "
            "evaluations, threads, resume, report)");
  EXPECT_EQ(parse_error("presets: [fast]\nseeds: [0]\nevaluations: [traj]\n"),
            "spec.yaml:1: datasets: missing (expected a list of dataset folders or synth: recipes)");
  EXPECT_EQ(parse_error("datasets: [a]\npresets: [fast]\nseeds: [0, x]\nevaluations: [traj]\n"),
            "spec.yaml:3: seeds[1]: expected an integer in [0, 4611686018427387904], got 'x'");
  EXPECT_EQ(parse_error("datasets: [a]\npresets: [fast]\nseeds: [0, 0]\nevaluations: [traj]\n"),
            "spec.yaml:3: seeds[1]: seed 0 is listed twice");
  EXPECT_EQ(parse_error("datasets: [a]\npresets: [fast]\nseeds: [0]\nevaluations: [traj, psnr]\n"),
            "spec.yaml:4: evaluations[1]: expected one of traj, mesh, depth-l1, render, got 'psnr'");
  EXPECT_EQ(parse_error("datasets: [a]\npresets: [fast]\nseeds: [0]\nevaluations: [{mesh: {protocol: x}}]\n"),
            "spec.yaml:4: evaluations[0].mesh.protocol: expected one of nice-slam, co-slam, uni-slam, got 'x'");
  EXPECT_EQ(parse_error("datasets: [a]\npresets: [fast]\nseeds: [0]\nevaluations: [traj, depth-l1]\n"),
            "spec.yaml:4: evaluations[1]: depth-l1 renders the culled meshes of the mesh evaluation: expected mesh "
            "before it in the list");
  EXPECT_EQ(parse_error("datasets:\n  - {synth: {scene: room, size: 64}}\npresets: [fast]\nseeds: [0]\n"
                        "evaluations: [traj]\n"),
            "spec.yaml:2: datasets[0].synth.size: expected WxH with both >= 32, e.g. 640x480, got '64'");
  EXPECT_EQ(parse_error("datasets:\n  - {synth: {scene: castle}}\npresets: [fast]\nseeds: [0]\nevaluations: [traj]\n"),
            "spec.yaml:2: datasets[0].synth.scene: expected one of office, room, thin, got 'castle'");
  EXPECT_EQ(parse_error("datasets: [a/room, b/room]\npresets: [fast]\nseeds: [0]\nevaluations: [traj]\n"),
            "spec.yaml:1: datasets[1]: the name 'room' is taken by datasets[0] (expected unique names: give one a "
            "name:)");
  EXPECT_EQ(parse_error("datasets: [a]\npresets: [fast]\nseeds: [0]\nvariants:\n  my variant: {}\n"
                        "evaluations: [traj]\n"),
            "spec.yaml:5: variants.my variant: expected a name of letters, digits and . _ + - (it names folders), "
            "got 'my variant'");
  EXPECT_EQ(parse_error("datasets: [a]\nseeds: [0]\nevaluations: [traj]\n"),
            "spec.yaml:1: presets: missing (expected presets: [fast] or configs: [file.yaml])");
  EXPECT_EQ(parse_error("datasets: [a]\npresets: [fast]\nseeds: [0]\nevaluations: [traj]\nresume: maybe\n"),
            "spec.yaml:5: resume: expected true or false, got 'maybe'");
  EXPECT_TRUE(Contains(parse_error("datasets: [a\n"), "spec.yaml:2: not valid YAML"));
}

TEST(MatrixSpec, CheckRefusesMissingDatasetsAndBadOverridesBeforeAnyWork) {
  auto s = parse_spec("datasets: [/no/such/room]\npresets: [fast]\nseeds: [0]\nevaluations: [traj]\n", "spec.yaml", "/");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(check_spec(*s, "spec.yaml").message(),
            "spec.yaml: datasets[0]: no dataset folder /no/such/room (expected a folder any loader reads)");
  const std::string recipe = "datasets: [{synth: {size: 64x48, frames: 4}}]\nseeds: [0]\nevaluations: [traj]\n";
  s = parse_spec(recipe + "presets: [fast]\nvariants: {a: {tracking.iteratons: 3}}\n", "spec.yaml", "/");
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(check_spec(*s, "spec.yaml").message(),
            "spec.yaml: variants.a with fast on a synthetic dataset: variants.a: unknown config key "
            "'tracking.iteratons'");
  s = parse_spec(recipe + "presets: [fastest]\n", "spec.yaml", "/");
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(Contains(check_spec(*s, "spec.yaml").message(), "spec.yaml: variants.base with fastest on a synthetic "
                                                               "dataset: "));
  s = parse_spec(recipe + "presets: [fast]\n", "spec.yaml", "/");
  ASSERT_TRUE(s.ok());
  EXPECT_TRUE(check_spec(*s, "spec.yaml").ok());
}

TEST(MatrixSpec, ResolvedSpecReadsBackToItself) {
  const std::string yaml = R"(datasets:
  - {synth: {scene: office, variant: sensor, size: 80x60, frames: 9, seed: 2}, name: off}
  - some/folder
presets: [fast]
seeds: [4, 1]
variants:
  full: {}
  lists: {render.thresholds: [0.1, 0.2], mapping.ba: none}
set: {system.render_every: 10}
evaluations: [traj, {mesh: {protocol: co-slam}}, {depth-l1: {views: 20}}, {render: {every: 5}}]
threads: 2
resume: false
report: {formats: [md, html], reference: replica}
)";
  auto s = parse_spec(yaml, "a.yaml", "/w");
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->evaluations[2].protocol, "co-slam");  // depth-l1 reads the mesh evaluation's culled meshes
  EXPECT_EQ(override_text(s->variants[1].sets[0]), "render.thresholds=[0.1, 0.2]");
  const std::string resolved = resolved_spec_yaml(*s);
  auto back = parse_spec(resolved, "spec.resolved.yaml", "/elsewhere");
  ASSERT_TRUE(back.ok()) << back.status().message() << "\n" << resolved;
  EXPECT_EQ(resolved_spec_yaml(*back), resolved);
  EXPECT_EQ(back->datasets[1].path, "/w/some/folder");
  EXPECT_FALSE(back->resume);
  EXPECT_EQ(back->threads, 2);
}

TEST(MatrixSpec, AblationTablesNameVariantsAndReadBack) {
  const std::string head =
      "datasets: [some/folder]\npresets: [fast]\nseeds: [0]\nvariants: {full: {}, rw-none: {mapping.ba: none}}\n"
      "evaluations: [traj]\n";
  const std::string yaml = head +
                           "report:\n  ablations:\n    - {name: rw, caption: 'Reweighting: x', paper: reweighting,\n"
                           "       rows: {rw-none: a) none, full: 'd) both, the method'}}\n";
  auto s = parse_spec(yaml, "a.yaml", "/w");
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->report.ablations.size(), 1u);
  const MatrixAblation& a = s->report.ablations[0];
  EXPECT_EQ(a.name, "rw");
  EXPECT_EQ(a.caption, "Reweighting: x");
  EXPECT_EQ(a.paper, "reweighting");
  ASSERT_EQ(a.rows.size(), 2u);  // in the spec's order, not sorted
  EXPECT_EQ(a.rows[0], (std::pair<std::string, std::string>{"rw-none", "a) none"}));
  EXPECT_EQ(a.rows[1].second, "d) both, the method");
  const std::string resolved = resolved_spec_yaml(*s);
  auto back = parse_spec(resolved, "spec.resolved.yaml", "/elsewhere");
  ASSERT_TRUE(back.ok()) << back.status().message() << "\n" << resolved;
  EXPECT_EQ(resolved_spec_yaml(*back), resolved);
  EXPECT_EQ(cells_spec_yaml(*back), cells_spec_yaml(*parse_spec(head, "b.yaml", "/w")));
  EXPECT_EQ(parse_error(head + "report: {ablations: [{name: t, rows: {nope: x}}]}\n"),
            "spec.yaml:6: report.ablations[0].rows.nope: no such variant (expected one of the spec's variants)");
  EXPECT_EQ(parse_error(head + "report: {ablations: [{name: t, rows: {full: x}, paper: tum}]}\n"),
            "spec.yaml:6: report.ablations[0].paper: expected one of reweighting, ba, design, got 'tum'");
  EXPECT_EQ(parse_error(head + "report: {ablations: [{name: t}]}\n"),
            "spec.yaml:6: report.ablations[0].rows: expected a map of variant names to row texts");
  EXPECT_EQ(parse_error(head + "report: {ablations: [{name: t, rows: {full: x}}, {name: t, rows: {full: y}}]}\n"),
            "spec.yaml:6: report.ablations[1]: the name 't' is listed twice");
  EXPECT_EQ(parse_error(head + "report: {ablations: [{name: t, rows: {full: x}, colour: 1}]}\n"),
            "spec.yaml:6: report.ablations[0].colour: unknown key (expected one of name, caption, rows, paper)");
}

TEST(MatrixSpec, OverridesReplaceKeysRecipesAndSelectVariants) {
  const std::string yaml =
      "datasets: [{synth: {scene: room}}, {synth: {scene: office}}]\npresets: [fast]\nseeds: [0, 1, 2]\n"
      "variants: {a: {}, b: {mapping.ba: none}, c: {}}\nevaluations: [traj]\n";
  auto text = apply_spec_overrides(yaml, "s.yaml", {"seeds=[7]", "synth.size=64x48", "synth.frames=5",
                                                    "variants.only=[c, a]"});
  ASSERT_TRUE(text.ok()) << text.status().message();
  auto s = parse_spec(*text, "s.yaml", "/");
  ASSERT_TRUE(s.ok()) << s.status().message() << "\n" << *text;
  EXPECT_EQ(s->seeds, std::vector<int64_t>{7});
  for (const auto& d : s->datasets) {
    EXPECT_EQ(d.synth->width, 64);
    EXPECT_EQ(d.synth->frames, 5);
  }
  ASSERT_EQ(s->variants.size(), 2u);
  EXPECT_EQ(s->variants[0].name, "c");
  // An ablation table keeps the rows of the kept variants; one left without rows goes.
  const std::string tables = yaml + "report: {ablations: [{name: t1, rows: {a: x, b: y}}, {name: t2, rows: {b: z}}]}\n";
  auto pruned_text = apply_spec_overrides(tables, "s.yaml", {"variants.only=[c, a]"});
  ASSERT_TRUE(pruned_text.ok()) << pruned_text.status().message();
  auto pruned = parse_spec(*pruned_text, "s.yaml", "/");
  ASSERT_TRUE(pruned.ok()) << pruned.status().message() << "\n" << *pruned_text;
  ASSERT_EQ(pruned->report.ablations.size(), 1u);
  EXPECT_EQ(pruned->report.ablations[0].name, "t1");
  EXPECT_EQ(pruned->report.ablations[0].rows, (Overrides{{"a", "x"}}));
  auto none_left = parse_spec(*apply_spec_overrides(tables, "s.yaml", {"variants.only=[c]"}), "s.yaml", "/");
  ASSERT_TRUE(none_left.ok()) << none_left.status().message();
  EXPECT_TRUE(none_left->report.ablations.empty());
  EXPECT_EQ(apply_spec_overrides(yaml, "s.yaml", {"variants.only=[d]"}).status().message(),
            "--set variants.only=[d]: s.yaml has no variant 'd'");
  EXPECT_EQ(apply_spec_overrides(yaml, "s.yaml", {"sizes=1"}).status().message(),
            "--set sizes=1: unknown key 'sizes' (expected one of datasets, presets, configs, seeds, variants, set, "
            "evaluations, threads, resume, report, synth.KEY or variants.only)");
}

TEST(MatrixPlanFolder, RefusesAnotherSpecAndForeignFolders) {
  const TempDir tmp;
  auto s = parse_spec("datasets: [{synth: {size: 32x32, frames: 2}}]\npresets: [fast]\nseeds: [0]\n"
                      "evaluations: [traj]\n", "s.yaml", "/");
  ASSERT_TRUE(s.ok());
  const std::string dir = tmp.file("m");
  auto plan = plan_matrix(*s, dir);
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  EXPECT_TRUE(fs::exists(dir + "/data/room/synth.json"));
  EXPECT_EQ(test::read_text_file(dir + "/cells.tsv"),
            "index\tlabel\tscene\tseed\tvariant\tpreset\trun_dir\n0\troom/base/s0\troom\t0\tbase\tfast\t" + dir +
                "/runs/room/base/s0\n");
  const auto synth_time = fs::last_write_time(dir + "/data/room/synth.json");
  ASSERT_TRUE(plan_matrix(*s, dir).ok());  // the same spec again: nothing redone
  EXPECT_EQ(fs::last_write_time(dir + "/data/room/synth.json"), synth_time);
  auto other = *s;
  other.seeds = {1};
  EXPECT_EQ(plan_matrix(other, dir).status().message(),  // line 5: the seeds
            dir + " was planned from another spec (" + dir + "/spec.resolved.yaml differs from this spec's resolved "
            "form at line 5); results of two specs never mix: plan into a new folder");
  // Only the report changes: the same cells, planned again, the new report section kept.
  auto reported = *s;
  reported.report.formats = {"md"};
  reported.report.ablations.push_back({"t", "caption", {{"base", "the base row"}}, "ba"});
  ASSERT_TRUE(plan_matrix(reported, dir).ok());
  EXPECT_EQ(fs::last_write_time(dir + "/data/room/synth.json"), synth_time);
  EXPECT_EQ(test::read_text_file(dir + "/spec.resolved.yaml"), resolved_spec_yaml(reported));
  auto reported_other = reported;
  reported_other.seeds = {1};
  EXPECT_EQ(plan_matrix(reported_other, dir).status().message(),  // still line 5, not the report's lines
            dir + " was planned from another spec (" + dir + "/spec.resolved.yaml differs from this spec's resolved "
            "form at line 5); results of two specs never mix: plan into a new folder");
  std::ofstream(tmp.file("foreign.txt")) << "x";
  EXPECT_EQ(plan_matrix(*s, tmp.path()).status().message(),
            tmp.path() + ": holds files but no spec.resolved.yaml (expected a new, empty or planned matrix folder)");
  EXPECT_TRUE(Contains(load_plan(tmp.path()).status().message(), ": not a planned matrix folder (no cells.tsv"));
}

TEST(MatrixPlanFolder, CellStatesFollowMarkersAndTheLock) {
  const TempDir tmp;
  auto s = parse_spec("datasets: [{synth: {size: 32x32, frames: 2}}]\npresets: [fast]\nseeds: [0]\n"
                      "evaluations: [traj]\n", "s.yaml", "/");
  ASSERT_TRUE(s.ok());
  auto plan = plan_matrix(*s, tmp.file("m"));
  ASSERT_TRUE(plan.ok());
  const CellPaths p = cell_paths(*plan, 0);
  EXPECT_EQ(cell_state(*plan, 0), CellState::kPending);
  std::ofstream(p.running) << "pid 1";
  EXPECT_EQ(cell_state(*plan, 0), CellState::kInterrupted);  // nobody holds the lock: killed
  {
    const CellLock lock(p.lock);
    ASSERT_TRUE(lock.held());
    EXPECT_FALSE(CellLock(p.lock).held());
    EXPECT_EQ(cell_state(*plan, 0), CellState::kRunning);
  }
  fs::remove(p.running);
  std::ofstream(p.failed) << "why";
  EXPECT_EQ(cell_state(*plan, 0), CellState::kFailed);
  std::ofstream(p.done) << "{}";
  EXPECT_EQ(cell_state(*plan, 0), CellState::kDone);
}

TEST(MatrixSlurm, ScriptIsAJobArrayOfOneCellPerTask) {
  MatrixPlan plan;
  plan.dir = "/m";
  auto s = parse_spec(kIssueExample, "s.yaml", "/");
  ASSERT_TRUE(s.ok());
  plan.spec = *s;
  plan.cells = expand_cells(plan.spec, plan.dir);
  SlurmOptions o;
  o.exe = "/opt/unislam";
  o.partition = "gpu";
  o.time = "1:00:00";
  o.cpus = 4;
  o.max_parallel = 3;
  const std::string script = slurm_script(plan, o);
  for (const char* line : {"#SBATCH --array=0-7%3\n", "#SBATCH --output=/m/cells/%a/slurm-%A_%a.log\n",
                           "#SBATCH --requeue\n", "#SBATCH --cpus-per-task=4\n", "#SBATCH --partition=gpu\n",
                           "#SBATCH --time=1:00:00\n",
                           "exec '/opt/unislam' --threads \"${SLURM_CPUS_PER_TASK:-4}\" matrix run '/m' --cell "
                           "\"$SLURM_ARRAY_TASK_ID\"\n"})
    EXPECT_TRUE(Contains(script, line));
  o.max_parallel = 0;
  o.partition.clear();
  const std::string unlimited = slurm_script(plan, o);
  EXPECT_TRUE(Contains(unlimited, "#SBATCH --array=0-7\n"));
  EXPECT_FALSE(Contains(unlimited, "--partition").operator bool());
  o.cpus = 0;
  EXPECT_EQ(check_slurm_options(o).message(), "--cpus must be >= 1, got 0");
  o.cpus = 1;
  o.time = "1 h";
  EXPECT_EQ(check_slurm_options(o).message(), "--time: expected a word without spaces or quotes, got '1 h'");
}

TEST(MatrixCli, BadSpecExitsOneBeforeAnyWork) {
  const TempDir tmp;
  const std::string spec = tmp.file("bad.yaml");
  std::ofstream(spec) << "datasets: [" << tmp.file("missing") << "]\npresets: [fast]\nseeds: [0]\nevaluations: [traj]\n";
  const auto r = run_unislam("matrix plan '" + spec + "' --out '" + tmp.file("m") + "'");
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err, "unislam: error: " + spec + ": datasets[0]: no dataset folder " + tmp.file("missing") +
                       " (expected a folder any loader reads)\n");
  EXPECT_FALSE(fs::exists(tmp.file("m")));
  const auto not_planned = run_unislam("matrix run '" + tmp.path() + "' --cell 0");
  EXPECT_EQ(not_planned.rc, 1);
  EXPECT_TRUE(Contains(not_planned.err, ": not a planned matrix folder (no cells.tsv or spec.resolved.yaml; run "
                                        "`unislam matrix plan SPEC --out "));
}

TEST(MatrixCli, CellOutOfRangeAndBadJobsExitOne) {
  const TempDir tmp;
  const std::string spec = tmp.file("s.yaml");
  std::ofstream(spec) << "datasets: [{synth: {size: 32x32, frames: 2}}]\npresets: [fast]\nseeds: [0]\n"
                         "evaluations: [traj]\n";
  const std::string dir = tmp.file("m");
  ASSERT_EQ(run_unislam("--log-level warning matrix plan '" + spec + "' --out '" + dir + "'").rc, 0);
  const auto cell = run_unislam("matrix run '" + dir + "' --cell 3");
  EXPECT_EQ(cell.rc, 1);
  EXPECT_EQ(cell.err, "unislam: error: --cell 3: expected a cell of " + dir + ", 0 to 0\n");
  const auto jobs = run_unislam("matrix local '" + dir + "' --jobs 0");
  EXPECT_EQ(jobs.rc, 2);  // a usage error: a bad option value
  EXPECT_EQ(jobs.err, "unislam: error: --jobs must be >= 1, got 0\n");
  const auto report = run_unislam("matrix report '" + dir + "'");
  EXPECT_EQ(report.rc, 1);
  EXPECT_EQ(report.err, "unislam: error: " + dir + ": no cell is done yet (unislam matrix status " + dir + ")\n");
  // --out onto a folder that holds no matrix report: refused and left as it was.
  const std::string other = tmp.file("other");
  std::filesystem::create_directories(other);
  std::ofstream(other + "/notes.txt") << "mine";
  const auto foreign = run_unislam("matrix report '" + dir + "' --out '" + other + "'");
  EXPECT_EQ(foreign.rc, 1);
  EXPECT_EQ(foreign.err, "unislam: error: " + other + ": the folder is not empty and holds no matrix report (no "
                         "cells.md, tables.md, tables.tex, tables.csv, tables.json, report.html, pareto.md in it): "
                         "choose an empty or new --out\n");
  EXPECT_TRUE(std::filesystem::exists(other + "/notes.txt"));
  const auto status = run_unislam("matrix status '" + dir + "'");
  EXPECT_EQ(status.rc, 0);
  EXPECT_TRUE(Contains(status.out, "1 cells: 0 done, 0 running, 0 failed, 0 interrupted, 1 pending"));
}

// --json of plan, status, local, run, report and slurm: one JSON object on stdout each, its fields
// those of the files the folder holds.
TEST(MatrixCli, JsonResultsMatchTheFolder) {
  const TempDir tmp;
  const std::string spec = tmp.file("s.yaml");
  std::ofstream(spec) << "datasets: [{synth: {size: 32x32, frames: 4}}]\npresets: [fast]\nseeds: [0]\n"
                         "evaluations: [traj]\nset: {field.log2_table_geometry: 12, "
                         "field.log2_table_appearance: 12, mesh.voxel_m: 0.05}\n";
  const std::string dir = tmp.file("m");
  auto run_json = [](const std::string& args) {
    const auto r = run_unislam("--log-level warning " + args + " --json");
    EXPECT_EQ(r.rc, 0) << args << "\n" << r.err;
    return nlohmann::json::parse(r.out);  // throws (the test fails) unless stdout is one JSON value
  };
  const auto plan = run_json("matrix plan '" + spec + "' --out '" + dir + "'");
  EXPECT_EQ(plan.at("dir"), dir);
  ASSERT_EQ(plan.at("cells"), 1);
  EXPECT_EQ(plan.at("cells_tsv"), dir + "/cells.tsv");
  std::ifstream tsv(dir + "/cells.tsv");
  std::string header, row;
  std::getline(tsv, header);
  std::getline(tsv, row);
  EXPECT_EQ(row.substr(0, row.find('\t', 2)), "0\t" + plan.at("labels").at(0).get<std::string>());
  EXPECT_TRUE(fs::exists(plan.at("spec").get<std::string>()));

  auto status = run_json("matrix status '" + dir + "'");
  EXPECT_EQ(status.at("counts").at("pending"), 1);
  EXPECT_EQ(status.at("cells").at(0).at("state"), "pending");
  EXPECT_EQ(status.at("cells").at(0).at("label"), plan.at("labels").at(0));

  const auto local = run_json("matrix local '" + dir + "'");
  EXPECT_EQ(local.at("ran"), 1);
  EXPECT_EQ(local.at("done"), 1);
  EXPECT_EQ(local.at("failed"), 0);
  EXPECT_TRUE(fs::exists(dir + "/cells/0/done"));
  // matrix run of a done cell: its done marker.
  const auto cell = run_json("matrix run '" + dir + "' --cell 0");
  EXPECT_EQ(cell.at("state"), "done before");
  const auto marker = nlohmann::json::parse(test::read_text_file(dir + "/cells/0/done"));
  EXPECT_EQ(cell.at("run_dir"), marker.at("run_dir"));
  EXPECT_EQ(cell.at("finished_utc"), marker.at("finished_utc"));
  status = run_json("matrix status '" + dir + "'");
  EXPECT_EQ(status.at("counts").at("done"), 1);
  EXPECT_EQ(status.at("counts").at("pending"), 0);
  EXPECT_EQ(status.at("cells").at(0).at("state"), "done");

  const auto report = run_json("matrix report '" + dir + "'");
  EXPECT_EQ(report.at("out"), dir + "/report");
  EXPECT_EQ(report.at("reported"), 1);
  EXPECT_TRUE(report.at("missing").empty());
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir + "/report")) files += e.is_regular_file();
  EXPECT_EQ(report.at("files").size(), files);
  for (const auto& f : report.at("files")) EXPECT_TRUE(fs::exists(dir + "/report/" + f.get<std::string>())) << f;
  EXPECT_TRUE(Contains(report.at("files").dump(), "\"tables.md\""));

  const auto slurm = run_json("matrix slurm '" + dir + "'");
  EXPECT_EQ(slurm.at("script"), dir + "/slurm/matrix.sbatch");
  EXPECT_TRUE(Contains(test::read_text_file(slurm.at("script").get<std::string>()), "--array=0-0"));
  EXPECT_TRUE(slurm.at("job_id").is_null());
}

}  // namespace
}  // namespace unislam::matrix
