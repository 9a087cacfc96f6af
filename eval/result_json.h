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
#include "eval/protocol.h"
#include "eval/recon_metrics.h"
#include "eval/stats.h"
#include "eval/trajectory_metrics.h"

namespace unislam::eval {

struct InputFile {
  std::string role;  // "gt", "est", "rec", "poses", ...
  std::string path;
  uint64_t size_bytes = 0;
  std::string sha256;
};
// Error when the file cannot be read.
Result<InputFile> describe_input(const std::string& role, const std::string& path);

// {"tool", "version", "metric", "protocol" (when given), "seed", "inputs"}.
nlohmann::json result_header(const std::string& metric, const EvalProtocol* protocol,
                             const std::vector<InputFile>& inputs);

nlohmann::json to_json(const ErrorStats& s);
nlohmann::json to_json(const Association& a);
nlohmann::json to_json(const TrajectoryEvaluation& t);
nlohmann::json to_json(const ReconMetrics& m);
nlohmann::json to_json(const IcpResult& r);
nlohmann::json to_json(const DepthL1Result& r);
nlohmann::json culling_summary_json(const CullingResult& r, const CullingOptions& opt);

}  // namespace unislam::eval
