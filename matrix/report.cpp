// The matrix's report and the states of its cells (docs/matrix.md, "Report and status").
#include "matrix/report.h"

#include <algorithm>
#include <filesystem>

#include "core/fileutil.h"
#include "reports/ablation_report.h"
#include "reports/html_report.h"
#include "reports/pareto.h"
#include "reports/reference.h"
#include "reports/run_report.h"

namespace unislam::matrix {
namespace fs = std::filesystem;

std::vector<CellSummary> summarize_cells(const MatrixPlan& plan) {
  std::vector<CellSummary> out;
  for (const auto& c : plan.cells) {
    CellSummary s;
    s.index = c.index;
    s.label = c.label;
    s.state = cell_state(plan, c.index);
    const CellPaths p = cell_paths(plan, c.index);
    if (s.state == CellState::kDone) {
      // Where it ran, for a Slurm task (the done marker's "slurm").
      if (auto t = read_file(p.done)) {
        const auto at = t->find("\"slurm\": \"");
        if (at != std::string::npos) {
          const auto from = at + 10, to = t->find('"', at + 10);
          if (to != std::string::npos) s.detail = "Slurm task " + t->substr(from, to - from);
        }
      }
    } else if (s.state == CellState::kFailed) {
      if (auto t = read_file(p.failed)) s.detail = *t;
    } else if (s.state == CellState::kRunning || s.state == CellState::kInterrupted) {
      if (auto t = read_file(p.running)) s.detail = *t;
    }
    while (!s.detail.empty() && s.detail.back() == '\n') s.detail.pop_back();
    for (size_t at = s.detail.find('\n'); at != std::string::npos; at = s.detail.find('\n', at))
      s.detail.replace(at, 1, "; ");  // one line per cell
    out.push_back(std::move(s));
  }
  return out;
}

namespace {
// The spec's ablation tables with rows named by run label: the variant's name, or with several
// presets or configs one row per run configuration ("fast: a) none").
std::vector<AblationGroup> ablation_groups(const MatrixSpec& spec) {
  std::vector<AblationGroup> out;
  for (const auto& a : spec.report.ablations) {
    AblationGroup g{a.name, a.caption, {}, a.paper};
    for (size_t r = 0; r < spec.runs.size(); ++r)
      for (const auto& [variant, text] : a.rows)
        g.rows.emplace_back(run_label(spec, r, variant), spec.runs.size() > 1 ? spec.runs[r].name + ": " + text : text);
    out.push_back(std::move(g));
  }
  return out;
}
}  // namespace

Result<MatrixReportResult> write_matrix_report(const MatrixPlan& plan, const std::string& out_dir_in) {
  MatrixReportResult res;
  res.out_dir = out_dir_in.empty() ? plan.dir + "/report" : out_dir_in;
  std::vector<RunRecord> runs;
  for (const auto& s : summarize_cells(plan)) {
    if (s.state != CellState::kDone) {
      res.missing.push_back(s);
      continue;
    }
    auto r = read_run_dir(plan.cells[s.index].run_dir);
    if (!r) return r.status();
    runs.push_back(std::move(r).value());
  }
  if (runs.empty()) return Status::Error(plan.dir + ": no cell is done yet (unislam matrix status " + plan.dir + ")");
  res.reported = static_cast<int>(runs.size());
  const MatrixReport& rep = plan.spec.report;
  if (rep.pareto) {
    auto study = build_pareto_study(runs);
    if (!study) return study.status();
    if (Status s = write_pareto(*study, res.out_dir); !s) return s;
  } else {
    std::vector<ResultTable> tables;
    if (!rep.ablations.empty()) {
      auto ablation = build_ablation_tables(runs, ablation_groups(plan.spec));
      if (!ablation) return ablation.status();
      tables = std::move(ablation).value();
    }
    for (auto& t : build_report_tables(runs)) tables.push_back(std::move(t));
    if (!rep.reference.empty()) {
      auto ref = reference_tables(rep.reference);
      if (!ref) return ref.status();
      tables.insert(tables.end(), ref->begin(), ref->end());
    }
    std::vector<std::string> formats = rep.formats;
    const bool html = std::find(formats.begin(), formats.end(), "html") != formats.end();
    formats.erase(std::remove(formats.begin(), formats.end(), "html"), formats.end());
    if (Status s = write_report_tables(tables, res.out_dir, formats); !s) return s;
    if (html) {
      HtmlReportOptions options;
      options.title = "unislam matrix report";
      options.intro.push_back(std::to_string(runs.size()) + " of " + std::to_string(plan.cells.size()) +
                              " cells of the matrix " + plan.dir + " (unislam matrix report).");
      if (Status s = write_html_report(runs, tables, res.out_dir, options); !s) return s;
    }
  }
  std::string md = "# Cells of " + plan.dir + "\n\n" + std::to_string(res.reported) + " of " +
                   std::to_string(plan.cells.size()) + " cells reported.\n\n";
  if (res.missing.empty()) {
    md += "No cell is missing.\n";
  } else {
    md += "| cell | label | state | detail |\n|---|---|---|---|\n";
    for (const auto& m : res.missing) {
      std::string d = m.detail;
      std::replace(d.begin(), d.end(), '\n', ' ');
      std::replace(d.begin(), d.end(), '|', '/');
      md += "| " + std::to_string(m.index) + " | " + m.label + " | " + to_string(m.state) + " | " + d + " |\n";
    }
  }
  if (Status s = write_file_atomic(res.out_dir + "/cells.md", md); !s) return s;
  return res;
}

}  // namespace unislam::matrix
