// Reads run directories (stats.json, config.resolved.yaml, metrics/*.json written by
// `unislam eval ... --json`) and builds the paper's table shapes: per-scene tracking,
// reconstruction and rendering, runtime and memory, and an ablation summary. Runs with the
// same label on the same scene are repeated runs and aggregate by median.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"
#include "reports/table.h"

namespace unislam {

struct RunRecord {
  std::string dir, label, scene;
  // Tracking (metrics/traj.json).
  std::optional<double> ate_rmse_m;
  // Reconstruction (metrics/mesh.json, sample-to-sample unless named) and Depth L1.
  std::optional<double> accuracy_m, completion_m, accuracy_p2m_m, completion_p2m_m;
  std::map<double, double> completion_ratio;  // threshold (m) -> fraction
  std::optional<double> depth_l1_m;
  // Rendering (metrics/render.json).
  std::optional<double> psnr_db, ssim, ms_ssim;
  // Runtime (stats.json totals).
  std::optional<double> fps, tracking_ms_per_it, tracking_it_per_frame, mapping_ms_per_it, mapping_it_per_frame,
      total_minutes, parameter_count, peak_memory_bytes;
  std::string protocol;       // protocol name of the mesh metrics
  std::string protocol_text;  // its parameters, for captions
  std::string depth_l1_text;  // the Depth L1 file's protocol parameters
  // Whether Depth L1's views avoided the dataset's unseen points (depth_l1.json "unseen_points":
  // "used"), and their count or why none were used; unset for files written before the key.
  std::optional<bool> depth_l1_unseen;
  std::string depth_l1_unseen_note;
};

// What a Depth L1 caption says about unseen points for these runs (those with a Depth L1 value):
// used by all, by none (with the reason when all share it), or which scenes used them; "" when
// no run has a Depth L1 value.
std::string depth_l1_unseen_caption(const std::vector<RunRecord>& runs);

// Errors when stats.json is missing or malformed (naming the file, and the key: it is read
// through the run's codec, slam/system/run_stats.h); metrics files are optional, and so is each
// key in them (null reads as not recorded), but a metrics file that exists and does not parse,
// or holds a key of the wrong type, is an error naming the file and the key path.
Result<RunRecord> read_run_dir(const std::string& dir);

// The tables for a set of runs (scenes as columns in the order first seen, labels as rows).
std::vector<ResultTable> build_report_tables(const std::vector<RunRecord>& runs);

// Writes tables.md / tables.tex / tables.csv / tables.json (the chosen formats) into out_dir.
Status write_report_tables(const std::vector<ResultTable>& tables, const std::string& out_dir,
                           const std::vector<std::string>& formats);

}  // namespace unislam
