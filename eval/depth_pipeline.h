// `eval depth-l1` as a library function (docs/evaluation.md, Depth L1): the reconstruction
// ICP-aligned to the ground truth when the protocol says so, views read from a file or sampled
// from the seed (redrawn while they see the dataset's unseen points), then depth_l1(); with the
// result's JSON and text forms.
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
#include "eval/unseen_points.h"

namespace unislam::eval {

struct DepthEvalInputs {
  std::string gt_path{}, rec_path{};  // PLY
  std::string poses_in{};         // when set: the views (one 4x4 per line) instead of sampling
  std::string poses_out{};        // when set: the views used are written here (replica format)
  // Points no sampled view may see (unseen.ply of eval/unseen_points.h, or x y z lines): this file
  // when set (it must exist), else DIR/unseen.ply of `dataset_dir`, else unseen.ply beside the
  // ground-truth mesh, when present; none when the protocol's depth_l1.use_unseen is false.
  std::string unseen_points{};
  std::string dataset_dir{};
};

// Whether the views avoided unseen points, and from which file (depth_l1.json "unseen_points").
struct DepthUnseenUse {
  bool used = false;
  std::string reason;             // when not used: why ("turned off by ...", "no unseen.ply in ...")
  std::string path, sha256;       // when used
  UnseenPoints file;              // when used: the points and their recorded settings
  DepthL1Redraws redraws;
};

struct DepthEvalResult {
  EvalProtocol protocol;
  std::vector<InputFile> inputs;  // gt, rec, then poses_in or unseen_points
  std::string views_from;         // the poses file, or "sampled (seed N)"
  std::vector<SE3d> views;        // camera-to-world
  DepthUnseenUse unseen;
  IcpResult icp;                  // meaningful when protocol.icp
  DepthL1Result depth_l1;
};

// The unseen-points file `in` leads to under `p` ("" when none: turned off, or no file found),
// and why none is used (empty when one is).
std::string find_unseen_points(const DepthEvalInputs& in, const EvalProtocol& p, std::string* why_none = nullptr);

// Errors name the file: unreadable or unusable meshes, an empty or unreadable poses file, an
// unreadable or invalid unseen-points file, views that cannot be sampled (too few avoid the
// unseen points), or no usable view.
Result<DepthEvalResult> evaluate_depth_l1(const DepthEvalInputs& in, const EvalProtocol& protocol);

// The result file: result_header("depth-l1") with the views' origin, ICP and the metric.
nlohmann::json to_json(const DepthEvalResult& r);
// The text table `unislam eval depth-l1` prints (cm).
std::string to_text(const DepthEvalResult& r);

}  // namespace unislam::eval
