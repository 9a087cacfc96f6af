// Result files: every result JSON records the tool version, protocol (all parameters), seed and
// the input files' sizes and SHA-256 hashes (docs/evaluation.md, first paragraph).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/status.h"
#include "eval/culling.h"
#include "eval/depth_l1.h"
#include "eval/icp.h"
#include "eval/input_file.h"
#include "eval/protocol.h"
#include "eval/recon_metrics.h"
#include "eval/stats.h"
#include "eval/trajectory_metrics.h"

namespace unislam::eval {

// {"tool", "version", "metric", "protocol" (when given), "seed", "inputs"}.
nlohmann::json result_header(const std::string& metric, const EvalProtocol* protocol,
                             const std::vector<InputFile>& inputs);

// The text of a result file: `j` indented by 2, one trailing newline. `unislam eval --json` prints
// exactly this and `unislam demo` writes it, so the demo's metrics files equal what a user gets.
std::string format_result_json(const nlohmann::json& j);
// format_result_json(j) written atomically to `path` (parent folders created).
Status write_result_json(const std::string& path, const nlohmann::json& j);

nlohmann::json to_json(const ErrorStats& s);
nlohmann::json to_json(const Association& a);
nlohmann::json to_json(const TrajectoryEvaluation& t);
nlohmann::json to_json(const ReconMetrics& m);
nlohmann::json to_json(const IcpResult& r);
nlohmann::json to_json(const DepthL1Result& r);
nlohmann::json culling_summary_json(const CullingResult& r, const CullingOptions& opt);

}  // namespace unislam::eval
