// The Pareto study of a preset's configurations (docs/performance.md, "Pareto study"): per label
// and scene the median over repeated runs (seeds), a conservative aggregate over scenes (a preset
// must meet its targets on every scene, so the slowest scene's FPS and the worst scene's error
// count), and which labels are non-dominated in error against FPS. Written as pareto.md,
// pareto.csv and pareto.png by `unislam report --pareto`.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/status.h"
#include "reports/run_report.h"

namespace unislam {

// One configuration's speed and error, for the front.
struct ParetoPoint {
  double fps = 0;
  double error = 0;  // lower is better, any unit
};

// For each point: true when it is non-dominated, i.e. no other point has fps >= and error <=
// with at least one strictly better. Equal points do not dominate each other (both stay on the
// front). O(n log n). Points must be finite (contract).
std::vector<bool> pareto_front(const std::vector<ParetoPoint>& points);

// Per-scene medians over a label's runs (or, for the aggregate row, the conservative value over
// scenes); nullopt where no run had the metric.
struct ParetoCell {
  int runs = 0;
  std::optional<double> fps, ate_m, accuracy_m, completion_m;
  std::optional<double> completion_ratio_5cm;  // fraction in [0, 1]
};

struct ParetoRow {
  std::string label;
  std::vector<ParetoCell> per_scene;  // in ParetoStudy::scenes order; runs == 0 where none
  // Over scenes: FPS the minimum, ATE / accuracy / completion the maximum, CR the minimum. A
  // metric is set only when every scene of the study has it for this label (an error that is
  // unknown on one scene cannot be bounded), so a label missing a scene is off both fronts.
  ParetoCell aggregate;
  // On the front of the labels with an aggregate FPS and ATE (accuracy); nullopt when this
  // label has no such aggregate.
  std::optional<bool> on_ate_front, on_accuracy_front;
};

struct ParetoStudy {
  std::vector<std::string> scenes;  // in the order first seen
  std::vector<ParetoRow> rows;      // by aggregate FPS, fastest first (labels without one last)
};

// Errors (naming the run directory) when a run has no FPS (stats.json totals.fps) or no ATE
// (metrics/traj.json), or when there are no runs.
Result<ParetoStudy> build_pareto_study(const std::vector<RunRecord>& runs);

std::string pareto_markdown(const ParetoStudy& study);
std::string pareto_csv(const ParetoStudy& study);  // '#' comment lines, then a header row
// Two panels side by side, ATE [cm] and accuracy [cm] against FPS (aggregates); front points
// joined and marked. Sizes in pixels.
ImageU8 plot_pareto(const ParetoStudy& study, int width_px = 1400, int height_px = 620);

// Writes pareto.md, pareto.csv and pareto.png into out_dir (created if missing).
Status write_pareto(const ParetoStudy& study, const std::string& out_dir, int plot_width_px = 1400,
                    int plot_height_px = 620);

}  // namespace unislam
