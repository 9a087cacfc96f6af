// The standard names of a run directory's metrics files: where `unislam eval ... --json` results
// go by convention (RUN/metrics/traj.json, ...), written by `unislam demo` and `unislam matrix
// run` and read by `unislam report` (docs/evaluation.md, "Metrics files of a run directory").
// Defined once here, in the layer that the writers and reports/ both see, so no file name is
// spelled twice.
#pragma once

#include <array>
#include <string>

namespace unislam::eval {

// The folder of a run directory that holds the metrics files.
inline constexpr const char* kMetricsDir = "metrics";

enum class MetricKind { kTraj, kMesh, kDepthL1, kRender };

inline constexpr std::array<MetricKind, 4> kMetricKinds = {MetricKind::kTraj, MetricKind::kMesh,
                                                           MetricKind::kDepthL1, MetricKind::kRender};

// The file name of a metric's result inside kMetricsDir ("traj.json").
inline const char* metric_file_name(MetricKind kind) {
  switch (kind) {
    case MetricKind::kTraj: return "traj.json";
    case MetricKind::kMesh: return "mesh.json";
    case MetricKind::kDepthL1: return "depth_l1.json";
    case MetricKind::kRender: return "render.json";
  }
  return "";
}

// The evaluation's name as `unislam eval` spells the subcommand ("depth-l1").
inline const char* metric_eval_name(MetricKind kind) {
  switch (kind) {
    case MetricKind::kTraj: return "traj";
    case MetricKind::kMesh: return "mesh";
    case MetricKind::kDepthL1: return "depth-l1";
    case MetricKind::kRender: return "render";
  }
  return "";
}

// RUN/metrics
inline std::string metrics_dir(const std::string& run_dir) { return run_dir + "/" + kMetricsDir; }

// RUN/metrics/traj.json and its siblings.
inline std::string metric_file_path(const std::string& run_dir, MetricKind kind) {
  return metrics_dir(run_dir) + "/" + metric_file_name(kind);
}

// "metrics/traj.json": the path relative to a run directory, for messages and help texts.
inline std::string metric_relative_path(MetricKind kind) {
  return std::string(kMetricsDir) + "/" + metric_file_name(kind);
}

}  // namespace unislam::eval
