// report.html (docs/evaluation.md, "report.html"): one self-contained page with every table of
// the report and, per run, plots drawn as inline SVG (reports/svg_plot.h) from what the run
// directory holds: the aligned top-down trajectory coloured by per-frame ATE, ATE over frames,
// image uncertainty over frames with the BA events marked beside the camera speed, tracking and
// mapping time per frame, the rendered and input images, and the uncertainty maps on a log scale.
// Pictures are written beside the page (DIR/figures/), so it opens from file:// with no server.
// A plot whose data a run lacks is replaced by a sentence saying what is missing.
#pragma once

#include <string>
#include <vector>

#include "core/status.h"
#include "reports/run_report.h"
#include "reports/table.h"

namespace unislam {

struct HtmlReportOptions {
  std::string title = "unislam report";
  std::vector<std::string> intro;  // paragraphs of plain text (escaped)
};

// The page's HTML: tables, then one section per run (in the order given), then the Pareto front
// when the runs have several labels and form a study (reports/pareto.h). Pictures are written
// into `out_dir`/figures/ (created). Errors only for what cannot be written; a run's missing or
// unreadable data becomes a note in its section.
Result<std::string> html_report(const std::vector<RunRecord>& runs, const std::vector<ResultTable>& tables,
                                const std::string& out_dir, const HtmlReportOptions& options);

// html_report() written to `out_dir`/report.html (atomically).
Status write_html_report(const std::vector<RunRecord>& runs, const std::vector<ResultTable>& tables,
                         const std::string& out_dir, const HtmlReportOptions& options);

}  // namespace unislam
