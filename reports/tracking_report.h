// The per-frame diagnosis of tracking in report.html (docs/evaluation.md, "report.html"): what
// stats.json records for every tracked frame (docs/slam.md, "Hard frames": how far the
// optimisation moved the start and how far ICP moved the prediction, the median depth residual,
// the share of rays in unmapped space, the iterations), plotted over frames with the sequence's
// fast-motion burst marked when its synth.json records one (docs/synth.md, "Degraded variant").
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "core/status.h"
#include "slam/system/run_stats.h"

namespace unislam {

// synth.json "path"."burst_begin" / "burst_end": burst steps [begin, end) (step i goes from
// frame i to i + 1). nullopt, no error, when there is no such file or no burst (clean
// sequences, data not made by `unislam synth`); an error naming the file and key otherwise.
Result<std::optional<std::pair<int, int>>> read_burst_steps(const std::string& synth_json_path);

// The tracking of each frame (stats.json frames[].tracking): three stacked SVG plots over frames
// (metres moved and depth residual in cm; unmapped share in %; iterations), the burst shaded when
// given. Frames without a tracking record (the first, unreadable ones) are left out; a run
// written before the diagnosis existed gives zero lines.
std::string tracking_diagnosis_plot(const RunStats& stats, const std::optional<std::pair<int, int>>& burst);

// For the caption: how many frames started from ICP, were escalated, re-tracked (recovered /
// not), mapped for unmapped space, from the totals.
std::string tracking_diagnosis_sentence(const RunStats& stats);

}  // namespace unislam
