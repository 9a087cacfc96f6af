// Named evaluation protocols (docs/evaluation.md, Named protocols): one struct with every
// parameter of every metric, presets `nice-slam`, `co-slam`, `uni-slam`, and per-field
// overrides by dotted key (e.g. "culling.occlusion_eps_m=0.05").
#pragma once

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "core/status.h"
#include "eval/culling.h"
#include "eval/depth_l1.h"
#include "eval/icp.h"
#include "eval/recon_metrics.h"
#include "eval/trajectory_metrics.h"

namespace unislam::eval {

struct EvalProtocol {
  std::string name = "custom";
  // Reconstruction
  CullingOptions culling;
  size_t samples = 200000;          // surface samples per mesh
  ReconMetricsOptions metrics;
  bool icp = true;                  // align reconstruction to ground truth before sampling
  IcpOptions icp_options;
  // Depth L1 (ICP alignment of the reconstruction as well when `icp`, as NICE-SLAM does)
  DepthL1Options depth_l1;
  // Trajectory
  TrajectoryEvalOptions trajectory;
  // Rendering
  int render_every = 5;             // every n-th frame
  uint64_t seed = 0;                // surface sampling, Depth L1 views, OBB
  Status Check() const;  // consistent values (e.g. samples > 0), else the first problem
};

std::vector<std::string> protocol_names();
// nice-slam | co-slam | uni-slam; error listing the names otherwise.
Result<EvalProtocol> protocol_preset(const std::string& name);
// The preset with each "key.path=value" override applied in order (the first error is returned).
Result<EvalProtocol> protocol_with_overrides(const std::string& name, const std::vector<std::string>& overrides);

nlohmann::json to_json(const EvalProtocol& p);
// Strict: every key must be known (the message names an unknown key).
Result<EvalProtocol> protocol_from_json(const nlohmann::json& j);
// "key.path=value" (value parsed as JSON, else taken as a string); error names the key.
Status override_protocol(EvalProtocol* p, const std::string& assignment);

}  // namespace unislam::eval
