// Mesh evaluation: cull, align, sample, score.
#include "eval/mesh_pipeline.h"

#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "core/log.h"
#include "core/mesh.h"
#include "core/progress.h"
#include "eval/mesh_ops.h"
#include "eval/result_json.h"
#include "eval/surface_sampling.h"
#include "eval/text_table.h"

namespace unislam::eval {

using nlohmann::json;

Result<MeshEvalResult> evaluate_mesh(const MeshEvalInputs& in, const EvalProtocol& protocol) {
  MeshEvalResult r;
  r.protocol = protocol;
  EvalProtocol& p = r.protocol;
  for (const auto& [role, path] : {std::pair{"gt", in.gt_path}, std::pair{"rec", in.rec_path}}) {
    auto f = describe_input(role, path);
    if (!f.ok()) return f.status();
    r.inputs.push_back(std::move(f).value());
  }
  r.inputs.insert(r.inputs.end(), in.cameras.inputs.begin(), in.cameras.inputs.end());
  // The stages on a terminal (silent when stderr is not one: logs, CI).
  ProgressBar bar(6, "eval mesh");
  bar.tick(0, "reading the meshes");
  auto gt = read_eval_mesh(in.gt_path);
  if (!gt.ok()) return gt.status();
  auto rec = read_eval_mesh(in.rec_path);
  if (!rec.ok()) return rec.status();
  bar.tick(1, "culling the ground truth");

  const CullingCameras& cams = in.cameras.cameras;
  r.cameras_from = in.cameras.from;
  r.cameras = cams.world_from_cam.size();
  r.virtual_cameras = cams.virtual_world_from_cam.size();
  if (!cams.virtual_world_from_cam.empty() && p.culling.mode == CullingMode::kOcclusion)
    p.culling.mode = CullingMode::kVirtualCams;
  if (p.culling.mode != CullingMode::kNone && cams.world_from_cam.empty()) {
    r.culling_note = "no cameras given (--data or --traj/--cam): culling '" + to_string(p.culling.mode) + "' skipped";
    log_warning(r.culling_note);
    p.culling.mode = CullingMode::kNone;
  }
  if (p.culling.mode == CullingMode::kSensorDepth && !cams.sensor_depth)
    return Status::Error("sensor-depth culling (protocol " + p.name +
                         ") needs the dataset's depth images: pass --data DIR, or --culling frustum");
  if (p.culling.mode == CullingMode::kVirtualCams && cams.virtual_world_from_cam.empty())
    return Status::Error("virtual-cams culling needs --virtual-cams FILE (one 4x4 pose per line)");

  auto cull = [&](const TriangleMesh& m, const std::string& what, CullingResult* out) -> Status {
    auto c = cull_mesh(m, cams, p.culling);
    if (!c.ok()) return Status::Error(what + ": " + c.status().message());
    if (c->mesh.faces.empty())
      return Status::Error(what + ": culling '" + to_string(p.culling.mode) +
                           "' removed every face (do the cameras look at this mesh?)");
    *out = std::move(c).value();
    return Status::Ok();
  };
  if (Status s = cull(*gt, in.gt_path, &r.gt_culled); !s.ok()) return s;
  bar.tick(1, "culling the reconstruction");
  if (Status s = cull(*rec, in.rec_path, &r.rec_culled); !s.ok()) return s;
  bar.tick(1, p.icp ? "ICP" : "");
  if (!in.save_culled_dir.empty()) {
    namespace fs = std::filesystem;
    if (Status s = ensure_dir(in.save_culled_dir); !s.ok()) return s;
    if (Status s = write_ply((fs::path(in.save_culled_dir) / "gt_culled.ply").string(), r.gt_culled.mesh); !s.ok())
      return s;
    if (Status s = write_ply((fs::path(in.save_culled_dir) / "rec_culled.ply").string(), r.rec_culled.mesh); !s.ok())
      return s;
  }
  if (p.icp) r.icp = align_mesh_icp(&r.rec_culled.mesh, r.gt_culled.mesh, p.icp_options);
  bar.tick(1, "sampling the surfaces");
  const auto gt_samples = sample_surface(r.gt_culled.mesh, p.samples, p.seed);
  if (!gt_samples.ok()) return Status::Error(in.gt_path + " (culled): " + gt_samples.status().message());
  const auto rec_samples = sample_surface(r.rec_culled.mesh, p.samples, p.seed);
  if (!rec_samples.ok()) return Status::Error(in.rec_path + " (culled): " + rec_samples.status().message());
  bar.tick(1, "nearest-neighbour metrics");
  r.sample_to_sample = sample_to_sample_metrics(*rec_samples, *gt_samples, p.metrics);
  r.point_to_mesh = point_to_mesh_metrics(*rec_samples, r.rec_culled.mesh, *gt_samples, r.gt_culled.mesh, p.metrics);
  bar.tick(1, "done");
  bar.finish();
  return r;
}

json to_json(const MeshEvalResult& r) {
  const EvalProtocol& p = r.protocol;
  json j = result_header("mesh", &p, r.inputs);
  j["cameras"] = {{"from", r.cameras_from}, {"count", r.cameras}, {"virtual", r.virtual_cameras}};
  if (!r.culling_note.empty()) j["note"] = r.culling_note;
  j["culling"] = {{"gt", culling_summary_json(r.gt_culled, p.culling)},
                  {"rec", culling_summary_json(r.rec_culled, p.culling)}};
  j["icp"] = p.icp ? to_json(r.icp) : json(nullptr);
  j["result"] = {{"sample_to_sample", to_json(r.sample_to_sample)}, {"point_to_mesh", to_json(r.point_to_mesh)}};
  return j;
}

std::string to_text(const MeshEvalResult& r) {
  const EvalProtocol& p = r.protocol;
  const CullingResult &gt_c = r.gt_culled, &rec_c = r.rec_culled;
  std::string out;
  appendf(&out, "Reconstruction: %s vs ground truth %s\n", r.inputs.at(1).path.c_str(), r.inputs.at(0).path.c_str());
  appendf(&out, "protocol %s: culling %s (%zu cameras from %s), %zu samples per mesh, seed %llu, ICP %s\n",
          p.name.c_str(), to_string(p.culling.mode).c_str(), gt_c.cameras_used, r.cameras_from.c_str(), p.samples,
          static_cast<unsigned long long>(p.seed), p.icp ? "on" : "off");
  if (!r.culling_note.empty()) appendf(&out, "note: %s\n", r.culling_note.c_str());
  appendf(&out, "faces kept: ground truth %zu of %zu, reconstruction %zu of %zu\n", gt_c.faces_kept, gt_c.faces_in,
          rec_c.faces_kept, rec_c.faces_in);
  if (p.icp)
    appendf(&out, "ICP: %d iterations, fitness %s, inlier RMSE %s cm\n", r.icp.iterations,
            table_number(r.icp.fitness, 4).c_str(), table_number(r.icp.inlier_rmse_m * 100).c_str());
  appendf(&out, "\n%s", pad_right("variant", 18).c_str());
  appendf(&out, "%10s%10s%10s", "acc[cm]", "comp[cm]", "chamf[cm]");
  for (double thr : p.metrics.completion_ratio_thresholds_m)
    appendf(&out, "%10s", ("CR<" + table_number(thr * 100, 0) + "cm%").c_str());
  appendf(&out, "%8s%8s%8s\n", "P%", "R%", "F%");
  for (const ReconMetrics* m : {&r.sample_to_sample, &r.point_to_mesh}) {
    appendf(&out, "%s%10s%10s%10s", pad_right(m->variant, 18).c_str(), table_number(m->accuracy_m * 100).c_str(),
            table_number(m->completion_m * 100).c_str(), table_number(m->chamfer_l1_m * 100).c_str());
    for (auto [thr, frac] : m->completion_ratio) appendf(&out, "%10s", table_number(frac * 100, 2).c_str());
    appendf(&out, "%8s%8s%8s\n", table_number(m->precision * 100, 2).c_str(), table_number(m->recall * 100, 2).c_str(),
            table_number(m->fscore * 100, 2).c_str());
  }
  appendf(&out, "(sample-to-sample: the published definition; point-to-mesh: exact distance to the surface)\n");
  return out;
}

}  // namespace unislam::eval
