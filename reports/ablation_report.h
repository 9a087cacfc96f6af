// Ablation tables like the paper's: one table per group of configurations and scene, the
// configurations as rows (median over seeds with [min, max]) and the metrics as columns, with
// the paper's published rows of the same ablation appended as reference rows (embedded from
// reports/reference/ablation_paper.json; docs/ablation.md shows the result).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/status.h"
#include "reports/run_report.h"
#include "reports/table.h"

namespace unislam {

struct AblationGroup {
  std::string name;     // the table's id: ablation_<name>_<scene>
  std::string caption;  // what the group compares
  // Run label -> the row's text, in table order (a label no run has gives no row).
  std::vector<std::pair<std::string, std::string>> rows;
  std::string paper;  // "" or one of paper_ablation_names(): its published rows are appended
};

// The paper's ablation tables that a group can name: reweighting, ba, design.
std::vector<std::string> paper_ablation_names();

// One table per group and scene (scenes in the order first seen). Columns: ATE RMSE, Depth L1,
// accuracy, completion (sample-to-sample), completion ratio < 5 cm, PSNR, and the completion
// ratio < 1 cm that only the paper's design table reports; a column no row fills is left out.
// Errors on an unknown paper table name.
Result<std::vector<ResultTable>> build_ablation_tables(const std::vector<RunRecord>& runs,
                                                       const std::vector<AblationGroup>& groups);

}  // namespace unislam
