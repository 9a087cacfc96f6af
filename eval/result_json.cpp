// JSON forms of the evaluation results (nlohmann_json). Non-finite numbers never reach here:
// each metric reports counts of 0 instead of NaN.
#include "eval/result_json.h"

#include "core/fileutil.h"

namespace unislam::eval {

using nlohmann::json;

json result_header(const std::string& metric, const EvalProtocol* protocol, const std::vector<InputFile>& inputs) {
  json j;
  j["tool"] = "unislam eval";
  j["version"] = UNISLAM_VERSION;
  j["metric"] = metric;
  if (protocol) {
    j["protocol"] = to_json(*protocol);
    j["seed"] = protocol->seed;
  }
  json in = json::array();
  for (const auto& f : inputs)
    in.push_back({{"role", f.role}, {"path", f.path}, {"size_bytes", f.size_bytes}, {"sha256", f.sha256}});
  j["inputs"] = in;
  return j;
}

std::string format_result_json(const json& j) { return j.dump(2) + "\n"; }

Status write_result_json(const std::string& path, const json& j) {
  return write_file_atomic(path, format_result_json(j));
}

json to_json(const ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"std", s.std},
          {"min", s.min},   {"max", s.max},   {"count", s.count}};
}

json to_json(const Association& a) {
  return {{"pairs", a.pairs.size()},
          {"gt_poses", a.gt_count},
          {"est_poses", a.est_count},
          {"skipped_non_finite_gt", a.skipped_non_finite_gt},
          {"skipped_non_finite_est", a.skipped_non_finite_est}};
}

json to_json(const TrajectoryEvaluation& t) {
  json m = json::array();
  const Mat4d s = t.gt_from_est.matrix();
  for (int r = 0; r < 4; ++r) m.push_back({s(r, 0), s(r, 1), s(r, 2), s(r, 3)});
  return {{"association", to_json(t.association)},
          {"alignment", {{"gt_from_est", m}, {"scale", t.gt_from_est.scale}}},
          {"ate_m", to_json(t.ate_m)},
          {"rpe_delta", t.rpe_delta},
          {"rpe_delta_unit", to_string(t.rpe_delta_unit)},
          {"rpe_pairs", t.rpe_pairs.size()},
          {"rpe_translation_m", to_json(t.rpe_translation_m)},
          {"rpe_rotation_deg", to_json(t.rpe_rotation_deg)}};
}

json to_json(const ReconMetrics& m) {
  json cr = json::array();
  for (auto [thr, frac] : m.completion_ratio) cr.push_back({{"threshold_m", thr}, {"ratio", frac}});
  return {{"variant", m.variant},
          {"accuracy_m", m.accuracy_m},
          {"completion_m", m.completion_m},
          {"chamfer_l1_m", m.chamfer_l1_m},
          {"completion_ratio", cr},
          {"fscore_threshold_m", m.fscore_threshold_m},
          {"precision", m.precision},
          {"recall", m.recall},
          {"fscore", m.fscore},
          {"rec_samples", m.rec_count},
          {"gt_samples", m.gt_count}};
}

json to_json(const IcpResult& r) {
  json m = json::array();
  const Mat4d t = r.target_from_source.matrix();
  for (int i = 0; i < 4; ++i) m.push_back({t(i, 0), t(i, 1), t(i, 2), t(i, 3)});
  return {{"gt_from_rec", m}, {"iterations", r.iterations}, {"fitness", r.fitness}, {"inlier_rmse_m", r.inlier_rmse_m}};
}

json to_json(const DepthL1Result& r) {
  return {{"variant", r.variant},           {"depth_l1_m", r.depth_l1_m}, {"per_view_m", to_json(r.per_view_m)},
          {"views_used", r.views_used},     {"views_skipped", r.views_skipped}};
}

json culling_summary_json(const CullingResult& r, const CullingOptions& opt) {
  return {{"mode", to_string(opt.mode)}, {"faces_in", r.faces_in}, {"faces_kept", r.faces_kept},
          {"cameras", r.cameras_used},   {"rays_cast", r.rays_cast}, {"vertices_kept", r.mesh.vertices.size()}};
}

}  // namespace unislam::eval
