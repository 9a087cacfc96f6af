// `eval mesh` as a library function (docs/evaluation.md, Reconstruction metrics): both meshes
// culled by the same cameras, the reconstruction ICP-aligned to the ground truth, both sampled,
// then accuracy / completion / completion ratio / Chamfer-L1 / F-score in the sample-to-sample
// and point-to-mesh variants; with the result's JSON and text forms.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "core/status.h"
#include "eval/culling.h"
#include "eval/icp.h"
#include "eval/input_file.h"
#include "eval/protocol.h"
#include "eval/recon_metrics.h"

namespace unislam::eval {

// The cameras that cull both meshes and where they came from (the caller reads them from a
// dataset or a trajectory; the eval library does not depend on the dataset loaders).
struct MeshCameras {
  CullingCameras cameras;             // no world_from_cam: no culling is possible
  std::string from = "none";          // "dataset DIR", "trajectory FILE", recorded in the result
  std::vector<InputFile> inputs;      // files the cameras were read from, recorded after the meshes
};

struct MeshEvalInputs {
  std::string gt_path{}, rec_path{};  // PLY
  MeshCameras cameras{};
  std::string save_culled_dir{};      // when set: gt_culled.ply and rec_culled.ply written there
};

struct MeshEvalResult {
  EvalProtocol protocol;              // as applied: the culling mode after the camera checks below
  std::vector<InputFile> inputs;      // gt, rec, then the cameras' files
  std::string cameras_from;
  size_t cameras = 0, virtual_cameras = 0;
  std::string culling_note;           // set when the protocol's culling was skipped for lack of cameras
  CullingResult gt_culled, rec_culled;  // rec_culled.mesh is the ICP-aligned reconstruction
  IcpResult icp;                      // meaningful when protocol.icp
  ReconMetrics sample_to_sample, point_to_mesh;
};

// The protocol's culling mode is adjusted as the command line documents: occlusion becomes
// virtual-cams when virtual cameras are given, and any mode becomes none (with a note and a
// warning) when there are no real cameras. Errors name the file: unreadable or unusable meshes,
// sensor-depth culling without sensor depth, virtual-cams culling without virtual cameras,
// culling that removes every face, or a culled mesh with no area to sample.
Result<MeshEvalResult> evaluate_mesh(const MeshEvalInputs& in, const EvalProtocol& protocol);

// The result file: result_header("mesh") with the cameras, culling, ICP and both variants.
nlohmann::json to_json(const MeshEvalResult& r);
// The text table `unislam eval mesh` prints (distances in cm, ratios in %).
std::string to_text(const MeshEvalResult& r);

}  // namespace unislam::eval
