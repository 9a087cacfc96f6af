// `unislam matrix plan|run|local|status|report|slurm`: the benchmark matrix (docs/matrix.md):
// datasets x presets x seeds x variants, each cell a run plus its evaluations, run here N at a
// time or as a Slurm job array, then one report. The work is the matrix library's
// (matrix/plan.h, matrix/local.h, matrix/slurm.h, matrix/report.h) and one cell's
// (apps/unislam/matrix_cell.h); this file maps flags onto them and prints.
#include <unistd.h>

#include <climits>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "apps/unislam/commands.h"
#include "apps/unislam/matrix_cell.h"
#include "core/fileutil.h"
#include "core/log.h"
#include "core/output_dir.h"
#include "core/parallel.h"
#include "core/status.h"
#include "matrix/local.h"
#include "matrix/plan.h"
#include "matrix/report.h"
#include "matrix/slurm.h"

namespace unislam::app {
namespace {
namespace fs = std::filesystem;
using namespace unislam::matrix;

std::string self_exe() {
  char buf[PATH_MAX + 1] = {};
  const ssize_t n = readlink("/proc/self/exe", buf, PATH_MAX);
  if (n <= 0) throw InputError("cannot find the unislam binary (/proc/self/exe)");
  return std::string(buf, static_cast<size_t>(n));
}

// --json: one object on stdout (the logs stay on stderr).
void print_json(const nlohmann::ordered_json& j) { std::printf("%s\n", j.dump().c_str()); }

nlohmann::ordered_json cell_json(const CellSummary& c) {
  nlohmann::ordered_json j;
  j["index"] = c.index;
  j["label"] = c.label;
  j["state"] = to_string(c.state);
  j["detail"] = c.detail;
  return j;
}

struct PlanArgs {
  std::string spec, out;
  std::vector<std::string> sets;
  bool json = false;
};

int plan_command(const PlanArgs& a) {
  auto text = value_or_throw(read_file(a.spec));
  text = value_or_throw(apply_spec_overrides(text, a.spec, a.sets));
  const MatrixSpec spec = value_or_throw(parse_spec(text, a.spec, fs::current_path().string()));
  ok_or_throw(check_spec(spec, a.spec));  // every file and every cell's options, before any work
  const MatrixPlan plan = value_or_throw(
      plan_matrix(spec, a.out, [](const std::string& name) { log_info("matrix: synthesising " + name); }));
  if (a.json) {
    nlohmann::ordered_json j;
    j["dir"] = plan.dir;
    j["cells"] = plan.cells.size();
    j["datasets"] = spec.datasets.size();
    j["runs"] = spec.runs.size();
    j["seeds"] = spec.seeds.size();
    j["variants"] = spec.variants.size();
    j["cells_tsv"] = plan.dir + "/cells.tsv";
    j["spec"] = plan.dir + "/spec.resolved.yaml";
    nlohmann::ordered_json labels = nlohmann::ordered_json::array();
    for (const auto& c : plan.cells) labels.push_back(c.label);
    j["labels"] = labels;
    print_json(j);
    return kExitOk;
  }
  std::printf("planned %zu cells (%zu datasets x %zu presets/configs x %zu seeds x %zu variants) in %s\n",
              plan.cells.size(), spec.datasets.size(), spec.runs.size(), spec.seeds.size(), spec.variants.size(),
              (plan.dir + "/cells.tsv").c_str());
  return kExitOk;
}

struct RunCellArgs {
  std::string dir;
  int cell = -1;
  bool json = false;
};

struct LocalArgs {
  std::string dir;
  int jobs = 1;
  bool json = false;
};

int local_command(const LocalArgs& a) {
  if (a.jobs < 1) throw UsageError("--jobs must be >= 1, got " + std::to_string(a.jobs));
  const MatrixPlan plan = value_or_throw(load_plan(a.dir));
  LocalOptions o;
  o.exe = self_exe();
  o.jobs = a.jobs;
  o.threads = threads_per_cell(plan.spec, num_threads(), a.jobs);
  const LogLevel level = log_level();
  o.log_level = level == LogLevel::kDebug ? "debug" : level == LogLevel::kWarning ? "warning"
              : level == LogLevel::kError ? "error" : level == LogLevel::kQuiet ? "quiet" : "info";
  log_info("matrix: " + std::to_string(a.jobs) + " cell(s) at once, " + std::to_string(o.threads) +
           " thread(s) each");
  const LocalResult r = value_or_throw(run_local(plan, o, [](const LocalProgress& p) {
    std::fprintf(stderr, "matrix: %d/%d done, %d failed, %d running, %d pending, ETA %s | %s\n", p.done, p.total,
                 p.failed, p.running, p.pending, p.eta_s < 0 ? "n/a" : format_duration(p.eta_s).c_str(),
                 p.event.c_str());
  }));
  if (!r.failed_cells.empty()) {
    std::string list;
    for (int c : r.failed_cells) list += "\n  cell " + std::to_string(c) + " (" + plan.cells[c].label + "): " +
                                         cell_paths(plan, c).log;
    throw InputError(std::to_string(r.failed_cells.size()) + " cell(s) failed:" + list);
  }
  if (a.json) {
    nlohmann::ordered_json j;
    j["dir"] = plan.dir;
    j["cells"] = plan.cells.size();
    j["ran"] = r.ran;
    j["done"] = r.done;
    j["failed"] = r.failed;
    j["skipped_running"] = r.skipped_running;
    print_json(j);
    return kExitOk;
  }
  if (r.skipped_running > 0)
    std::printf("%d cell(s) are being run by another process; `unislam matrix status %s` shows them\n",
                r.skipped_running, a.dir.c_str());
  std::printf("%s: all %zu cells done\n", plan.dir.c_str(), plan.cells.size());
  return kExitOk;
}

struct StatusArgs {
  std::string dir;
  bool json = false;
};

int status_command(const StatusArgs& a) {
  const MatrixPlan plan = value_or_throw(load_plan(a.dir));
  const auto cells = summarize_cells(plan);
  int n[5] = {};
  for (const auto& c : cells) ++n[static_cast<int>(c.state)];
  if (a.json) {
    nlohmann::ordered_json j;
    j["dir"] = plan.dir;
    nlohmann::ordered_json counts;
    for (CellState st : {CellState::kDone, CellState::kRunning, CellState::kFailed, CellState::kInterrupted,
                         CellState::kPending})
      counts[to_string(st)] = n[static_cast<int>(st)];
    j["counts"] = counts;
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const auto& c : cells) list.push_back(cell_json(c));
    j["cells"] = list;
    j["slurm_jobs"] = submitted_jobs(plan);
    if (!submitted_jobs(plan).empty()) {
      auto lines = sacct_lines(plan);
      j["sacct"] = lines ? *lines : "error: " + lines.status().message();
    }
    print_json(j);
    return kExitOk;
  }
  std::printf("%s: %zu cells: %d done, %d running, %d failed, %d interrupted, %d pending\n", plan.dir.c_str(),
              cells.size(), n[static_cast<int>(CellState::kDone)], n[static_cast<int>(CellState::kRunning)],
              n[static_cast<int>(CellState::kFailed)], n[static_cast<int>(CellState::kInterrupted)],
              n[static_cast<int>(CellState::kPending)]);
  for (const auto& c : cells)
    std::printf("%4d  %-11s %s%s%s\n", c.index, to_string(c.state), c.label.c_str(), c.detail.empty() ? "" : "  ",
                c.detail.c_str());
  if (!submitted_jobs(plan).empty()) {
    auto lines = sacct_lines(plan);
    if (lines) std::printf("sacct:\n%s", lines->c_str());
    else std::printf("sacct: %s\n", lines.status().message().c_str());
  }
  return kExitOk;
}

struct ReportArgs {
  std::string dir, out;
  bool json = false;
};

int report_command(const ReportArgs& a) {
  const MatrixPlan plan = value_or_throw(load_plan(a.dir));
  // The report is made again as cells finish: an earlier matrix report in the folder is replaced
  // (emptied first, so no table of a format or cell no longer reported is left); a folder that
  // holds anything else is refused.
  OutputDirRule rule;
  rule.holds = "a matrix report";
  rule.holds_none = "no matrix report";
  rule.markers = {"cells.md", "tables.md", "tables.tex", "tables.csv", "tables.json", "report.html", "pareto.md"};
  rule.replace_own = true;
  const std::string out = a.out.empty() ? plan.dir + "/report" : a.out;
  std::string notice;
  ok_or_throw(prepare_output_dir(out, rule, false, &notice));
  if (!notice.empty()) log_info("matrix report: " + notice);
  const MatrixReportResult r = value_or_throw(write_matrix_report(plan, a.out));
  if (a.json) {
    nlohmann::ordered_json j;
    j["out"] = r.out_dir;
    j["cells"] = plan.cells.size();
    j["reported"] = r.reported;
    j["pareto"] = plan.spec.report.pareto;
    nlohmann::ordered_json missing = nlohmann::ordered_json::array();
    for (const auto& m : r.missing) missing.push_back(cell_json(m));
    j["missing"] = missing;
    j["files"] = files_in(r.out_dir);
    print_json(j);
    return kExitOk;
  }
  std::printf("%d of %zu cells reported (%s) to %s\n", r.reported, plan.cells.size(),
              plan.spec.report.pareto ? "Pareto study" : "tables", r.out_dir.c_str());
  for (const auto& m : r.missing)
    std::printf("missing: cell %d (%s): %s%s%s\n", m.index, m.label.c_str(), to_string(m.state),
                m.detail.empty() ? "" : ": ", m.detail.c_str());
  return kExitOk;
}

struct SlurmArgs {
  std::string dir;
  SlurmOptions options;
  bool submit = false;
  bool json = false;
};

int slurm_command(SlurmArgs a) {
  const MatrixPlan plan = value_or_throw(load_plan(a.dir));
  a.options.exe = self_exe();
  if (a.options.cpus == 0) a.options.cpus = plan.spec.threads > 0 ? plan.spec.threads : 1;  // the spec's threads
  ok_or_throw(check_slurm_options(a.options));
  const std::string script = plan.dir + "/slurm/matrix.sbatch";
  ok_or_throw(ensure_dir(plan.dir + "/slurm"));
  ok_or_throw(write_file_atomic(script, slurm_script(plan, a.options)));
  const std::string id = a.submit ? value_or_throw(submit_slurm(plan, script)) : "";
  if (a.json) {
    nlohmann::ordered_json j;
    j["script"] = script;
    j["cells"] = plan.cells.size();
    j["cpus"] = a.options.cpus;
    j["job_id"] = a.submit ? nlohmann::ordered_json(id) : nullptr;
    print_json(j);
    return kExitOk;
  }
  std::printf("%s\n", script.c_str());
  if (a.submit) std::printf("submitted job %s\n", id.c_str());
  return kExitOk;
}

CommandRegistrar reg({"matrix", [](CLI::App& app) -> std::function<int()> {
  auto* sub = app.add_subcommand(
      "matrix", "the benchmark matrix: datasets x presets x seeds x variants, run here or on Slurm, one report "
                "(docs/matrix.md)");
  sub->require_subcommand(1);
  sub->footer(
      "The spec (YAML; every key checked before any work, docs/matrix.md):\n"
      "  datasets: [folder, {synth: {scene: room, variant: sensor, size: 640x480, frames: 200}}]\n"
      "  presets: [fast]            # or configs: [configs/replica/room0.yaml]\n"
      "  seeds: [0, 1]\n"
      "  variants: {base: {}, notrackmask: {tracking.reweight.rgb: false}}   # name -> --set overrides\n"
      "  set: {system.render_every: 10}                                       # every cell's overrides\n"
      "  evaluations: [traj, {mesh: {protocol: co-slam}}, depth-l1, {render: {every: 1}}]\n"
      "  threads: 0   resume: true   report: {formats: [md, csv], reference: replica, pareto: false}\n"
      "Folder: DIR/spec.resolved.yaml, DIR/cells.tsv, DIR/data/NAME (recipes), DIR/runs/SCENE/VARIANT/sSEED\n"
      "(metrics/traj.json, mesh.json, depth_l1.json, render.json), DIR/cells/I/ (done, failed, running,\n"
      "log), DIR/slurm/matrix.sbatch, DIR/report/. configs/matrix/ holds the ablation and Pareto specs.");

  auto plan = std::make_shared<PlanArgs>();
  auto* p = sub->add_subcommand("plan", "check a matrix spec (YAML) and expand it into cells in a folder: "
                                        "cells.tsv, spec.resolved.yaml, synthesised datasets");
  p->add_option("spec", plan->spec, "the spec (docs/matrix.md, \"The spec\")")->required();
  p->add_option("--out", plan->out, "the matrix folder: new, empty, or planned from the same spec")->required();
  p->add_flag("--json", plan->json, "print one JSON object to stdout: the folder, the cells and their labels");
  p->add_option("--set", plan->sets,
                "override the spec: KEY=YAML for a top-level key (seeds=[0]), synth.KEY=V for every recipe "
                "(synth.size=64x48), variants.only=[a,b] to keep some variants");

  auto run = std::make_shared<RunCellArgs>();
  auto* r = sub->add_subcommand("run", "run one cell (its run, then its evaluations) with its markers: skipped "
                                       "when done, resumed when interrupted");
  r->add_option("dir", run->dir, "the planned matrix folder")->required();
  r->add_option("--cell", run->cell, "the cell's index (cells.tsv)")->required();
  r->add_flag("--json", run->json, "print one JSON object to stdout: the cell's done marker and its state");

  auto local = std::make_shared<LocalArgs>();
  auto* l = sub->add_subcommand("local", "run every unfinished cell on this machine, N at a time (threads "
                                         "divided among them: the global --threads, or all cores, over N)");
  l->add_option("dir", local->dir, "the planned matrix folder")->required();
  l->add_option("--jobs", local->jobs, "cells at once")->capture_default_str();
  l->add_flag("--json", local->json, "print one JSON object to stdout: cells run, done, failed (progress on stderr)");

  auto status = std::make_shared<StatusArgs>();
  auto* s = sub->add_subcommand("status", "cells done / running / failed / interrupted / pending from the "
                                          "markers, and sacct's lines of the submitted Slurm jobs");
  s->add_option("dir", status->dir, "the planned matrix folder")->required();
  s->add_flag("--json", status->json, "print one JSON object to stdout: the counts and every cell's state");

  auto report = std::make_shared<ReportArgs>();
  auto* rep = sub->add_subcommand("report", "the tables (median of the seeds, [min, max]) of every finished "
                                            "cell, as `unislam report` writes them, and the cells missing");
  rep->add_option("dir", report->dir, "the planned matrix folder")->required();
  rep->add_option("--out", report->out,
                  "output folder (default DIR/report): new, empty or an earlier matrix report's, which is replaced");
  rep->add_flag("--json", report->json,
                "print one JSON object to stdout: the folder, the cells reported and missing, the files");

  auto slurm = std::make_shared<SlurmArgs>();
  auto* sl = sub->add_subcommand("slurm", "write DIR/slurm/matrix.sbatch, a Slurm job array of one task per cell "
                                          "(--requeue safe), and with --submit submit it");
  sl->add_option("dir", slurm->dir, "the planned matrix folder")->required();
  sl->add_option("--partition", slurm->options.partition, "sbatch --partition (default: the cluster's)");
  sl->add_option("--time", slurm->options.time, "sbatch --time per task, e.g. 2:00:00 (default: the partition's)");
  slurm->options.cpus = 0;
  sl->add_option("--cpus", slurm->options.cpus, "cpus per task, and the cell's --threads (default: the spec's "
                                                "threads, else 1)");
  sl->add_option("--max-parallel", slurm->options.max_parallel, "tasks at once (--array=0-N%K; 0 = no limit)")
      ->capture_default_str();
  sl->add_option("--job-name", slurm->options.job_name, "sbatch --job-name")->capture_default_str();
  sl->add_flag("--submit", slurm->submit, "submit with sbatch and print the job id");
  sl->add_flag("--json", slurm->json, "print one JSON object to stdout: the script, and the job id with --submit");

  return [=]() -> int {
    if (p->parsed()) return plan_command(*plan);
    if (r->parsed()) return run_matrix_cell(value_or_throw(load_plan(run->dir)), run->cell, run->json);
    if (l->parsed()) return local_command(*local);
    if (s->parsed()) return status_command(*status);
    if (rep->parsed()) return report_command(*report);
    if (sl->parsed()) return slurm_command(*slurm);
    return kExitUsage;
  };
}, /*order=*/60});

}  // namespace
}  // namespace unislam::app
