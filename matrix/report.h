// The report of a matrix (`unislam matrix report`): the tables of every finished cell through
// the report code of `unislam report` (reports/run_report.h: median of the seeds, [min, max]),
// or its Pareto study, plus the list of the cells that are missing or failed.
#pragma once

#include <string>
#include <vector>

#include "core/status.h"
#include "matrix/plan.h"

namespace unislam::matrix {

struct CellSummary {
  int index = 0;
  std::string label;
  CellState state = CellState::kPending;
  std::string detail;  // failed: the reason and the log; running: the marker's text; done: the Slurm task
};

// Every cell's state from its markers.
std::vector<CellSummary> summarize_cells(const MatrixPlan& plan);

struct MatrixReportResult {
  int reported = 0;                  // finished cells in the tables
  std::vector<CellSummary> missing;  // every cell not done (failed among them)
  std::string out_dir;
};

// Writes the tables (the spec's report formats, or the Pareto study) of the done cells into
// out_dir (default DIR/report) and cells.md in out_dir, the cells not in them; an error when no
// cell is done.
Result<MatrixReportResult> write_matrix_report(const MatrixPlan& plan, const std::string& out_dir);

}  // namespace unislam::matrix
