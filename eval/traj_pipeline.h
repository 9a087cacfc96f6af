// `eval traj` as a library function: two trajectory files in, ATE / RPE (trajectory_metrics.h)
// with the inputs' provenance out, and the result's JSON and text forms (docs/evaluation.md,
// Trajectory metrics).
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "core/status.h"
#include "core/trajectory.h"
#include "eval/input_file.h"
#include "eval/trajectory_metrics.h"

namespace unislam::eval {

// Reads a trajectory in the named format: tum|replica|kitti|euroc, or auto (from the values per line,
// core detect_trajectory_format). The error names the file, or the unknown format.
Result<Trajectory> load_trajectory(const std::string& path, const std::string& format_name);

struct TrajEvalInputs {
  std::string gt_path{}, est_path{};
  std::string gt_format = "auto", est_format = "auto";  // as load_trajectory
};

struct TrajEvalProtocol {
  TrajectoryEvalOptions options;
  // TUM greedy association when both files carry timestamps, else by index; replaces
  // options.association.method.
  bool auto_association = true;
};

struct TrajEvalResult {
  std::vector<InputFile> inputs;  // gt, est
  TrajectoryEvalOptions options;  // as applied (association method resolved)
  TrajectoryEvaluation evaluation;
};

// Error (naming the file) when a file cannot be read or parsed, or (naming both) when no pair
// can be associated or the alignment is degenerate.
Result<TrajEvalResult> evaluate_trajectory_files(const TrajEvalInputs& in, const TrajEvalProtocol& protocol);
// The same on trajectories already in memory (the Python module's arrays, docs/python.md): no
// inputs are recorded, and `gt_name` / `est_name` stand for the files in the error.
Result<TrajEvalResult> evaluate_trajectories(const Trajectory& gt, const Trajectory& est,
                                             const TrajEvalProtocol& protocol, const std::string& gt_name,
                                             const std::string& est_name);

// The result file: result_header("trajectory") with the options and the metrics.
nlohmann::json to_json(const TrajEvalResult& r);
// The text table `unislam eval traj` prints (ATE and RPE in cm / degrees).
std::string to_text(const TrajEvalResult& r);

}  // namespace unislam::eval
