// Depth L1 evaluation of two mesh files.
#include "eval/depth_pipeline.h"

#include <nlohmann/json.hpp>

#include "core/mesh.h"
#include "core/trajectory.h"
#include "eval/mesh_ops.h"
#include "eval/result_json.h"
#include "eval/text_table.h"

namespace unislam::eval {

using nlohmann::json;

Result<DepthEvalResult> evaluate_depth_l1(const DepthEvalInputs& in, const EvalProtocol& protocol) {
  DepthEvalResult r;
  r.protocol = protocol;
  const EvalProtocol& p = r.protocol;
  auto add_input = [&r](const std::string& role, const std::string& path) -> Status {
    auto f = describe_input(role, path);
    if (!f.ok()) return f.status();
    r.inputs.push_back(std::move(f).value());
    return Status::Ok();
  };
  if (Status s = add_input("gt", in.gt_path); !s.ok()) return s;
  if (Status s = add_input("rec", in.rec_path); !s.ok()) return s;
  auto gt = read_eval_mesh(in.gt_path);
  if (!gt.ok()) return gt.status();
  auto rec = read_eval_mesh(in.rec_path);
  if (!rec.ok()) return rec.status();
  if (p.icp) r.icp = align_mesh_icp(&*rec, *gt, p.icp_options);
  if (!in.poses_in.empty()) {
    if (Status s = add_input("poses_in", in.poses_in); !s.ok()) return s;
    auto t = read_trajectory(in.poses_in, TrajectoryFormat::kReplica);
    if (!t.ok()) return t.status();
    r.views = std::move(t->world_from_cam);
    if (r.views.empty()) return Status::Error(in.poses_in + ": no poses");
    r.views_from = in.poses_in;
  } else {
    std::vector<Vec3f> unseen;
    if (!in.unseen_points.empty()) {
      if (Status s = add_input("unseen_points", in.unseen_points); !s.ok()) return s;
      auto pts = read_points(in.unseen_points);
      if (!pts.ok()) return pts.status();
      unseen = std::move(pts).value();
    }
    auto views = sample_depth_l1_views(*gt, p.depth_l1, p.seed, unseen);
    if (!views.ok()) return views.status();
    r.views = std::move(views).value();
    r.views_from = "sampled (seed " + std::to_string(p.seed) + ")";
  }
  if (!in.poses_out.empty()) {
    Trajectory t;
    for (size_t i = 0; i < r.views.size(); ++i) t.push_back(static_cast<double>(i), r.views[i]);
    if (Status s = write_trajectory(in.poses_out, t, TrajectoryFormat::kReplica); !s.ok()) return s;
  }
  auto d = depth_l1(*gt, *rec, r.views, p.depth_l1);
  if (!d.ok()) return Status::Error(in.rec_path + " vs " + in.gt_path + ": " + d.status().message());
  r.depth_l1 = std::move(d).value();
  return r;
}

json to_json(const DepthEvalResult& r) {
  json j = result_header("depth-l1", &r.protocol, r.inputs);
  j["views_from"] = r.views_from;
  j["icp"] = r.protocol.icp ? to_json(r.icp) : json(nullptr);
  j["result"] = to_json(r.depth_l1);
  return j;
}

std::string to_text(const DepthEvalResult& r) {
  const EvalProtocol& p = r.protocol;
  const DepthL1Result& d = r.depth_l1;
  std::string out;
  appendf(&out, "Depth L1: %s vs ground truth %s\n", r.inputs.at(1).path.c_str(), r.inputs.at(0).path.c_str());
  appendf(&out, "protocol %s: variant %s, %zu views %s (%dx%d, f %s), ICP %s\n", p.name.c_str(), d.variant.c_str(),
          r.views.size(), r.views_from.c_str(), p.depth_l1.width, p.depth_l1.height,
          table_number(p.depth_l1.focal_px, 1).c_str(), p.icp ? "on" : "off");
  appendf(&out, "\n%s%12s%12s%12s%8s%9s\n", pad_right("metric", 16).c_str(), "mean", "median", "max", "views",
          "skipped");
  appendf(&out, "%s%12s%12s%12s%8zu%9zu\n", pad_right("Depth L1 [cm]", 16).c_str(),
          table_number(d.depth_l1_m * 100).c_str(), table_number(d.per_view_m.median * 100).c_str(),
          table_number(d.per_view_m.max * 100).c_str(), d.views_used, d.views_skipped);
  return out;
}

}  // namespace unislam::eval
