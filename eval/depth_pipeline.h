// `eval depth-l1` as a library function (docs/evaluation.md, Depth L1): the reconstruction
// ICP-aligned to the ground truth when the protocol says so, views read from a file or sampled
// from the seed, then depth_l1(); with the result's JSON and text forms.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "core/se3.h"
#include "core/status.h"
#include "eval/depth_l1.h"
#include "eval/icp.h"
#include "eval/input_file.h"
#include "eval/protocol.h"

namespace unislam::eval {

struct DepthEvalInputs {
  std::string gt_path{}, rec_path{};  // PLY
  std::string poses_in{};         // when set: the views (one 4x4 per line) instead of sampling
  std::string poses_out{};        // when set: the views used are written here (replica format)
  std::string unseen_points{};    // when set (and sampling): points no view may see
};

struct DepthEvalResult {
  EvalProtocol protocol;
  std::vector<InputFile> inputs;  // gt, rec, then poses_in or unseen_points
  std::string views_from;         // the poses file, or "sampled (seed N)"
  std::vector<SE3d> views;        // camera-to-world
  IcpResult icp;                  // meaningful when protocol.icp
  DepthL1Result depth_l1;
};

// Errors name the file: unreadable or unusable meshes, an empty or unreadable poses file, views
// that cannot be sampled, or no usable view.
Result<DepthEvalResult> evaluate_depth_l1(const DepthEvalInputs& in, const EvalProtocol& protocol);

// The result file: result_header("depth-l1") with the views' origin, ICP and the metric.
nlohmann::json to_json(const DepthEvalResult& r);
// The text table `unislam eval depth-l1` prints (cm).
std::string to_text(const DepthEvalResult& r);

}  // namespace unislam::eval
