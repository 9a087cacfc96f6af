// Depth L1 evaluation of two mesh files.
#include "eval/depth_pipeline.h"

#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/mesh.h"
#include "core/trajectory.h"
#include "eval/mesh_ops.h"
#include "eval/result_json.h"
#include "eval/text_table.h"

namespace unislam::eval {

using nlohmann::json;

std::string find_unseen_points(const DepthEvalInputs& in, const EvalProtocol& p, std::string* why_none) {
  std::string why;
  std::string found;
  if (!p.depth_l1.use_unseen) {
    why = "turned off by the protocol (depth_l1.use_unseen=false)";
  } else if (!in.unseen_points.empty()) {
    found = in.unseen_points;
  } else {
    namespace fs = std::filesystem;
    std::vector<std::string> candidates;
    if (!in.dataset_dir.empty()) candidates.push_back((fs::path(in.dataset_dir) / "unseen.ply").string());
    if (!in.gt_path.empty()) candidates.push_back((fs::path(in.gt_path).parent_path() / "unseen.ply").string());
    for (const std::string& c : candidates) {
      std::error_code ec;
      if (fs::exists(c, ec)) {
        found = c;
        break;
      }
    }
    if (found.empty()) {
      why = "no unseen.ply in";
      for (size_t i = 0; i < candidates.size(); ++i)
        why += (i ? " or " : " ") + fs::path(candidates[i]).parent_path().string();
      if (candidates.empty()) why = "no unseen-points file given";
    }
  }
  if (why_none) *why_none = why;
  return found;
}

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
    r.unseen.reason = "the views were read from " + in.poses_in;
  } else {
    if (!p.depth_l1.use_unseen && !in.unseen_points.empty())
      return Status::Error("unseen points " + in.unseen_points +
                           " given, but the protocol turns them off (depth_l1.use_unseen=false)");
    const std::string unseen_path = find_unseen_points(in, p, &r.unseen.reason);
    if (!unseen_path.empty()) {
      if (Status s = add_input("unseen_points", unseen_path); !s.ok()) return s;
      auto u = read_unseen_points(unseen_path);
      if (!u.ok()) return u.status();
      r.unseen.used = true;
      r.unseen.path = unseen_path;
      r.unseen.sha256 = r.inputs.back().sha256;
      r.unseen.file = std::move(u).value();
    }
    auto views = sample_depth_l1_views(*gt, p.depth_l1, p.seed, r.unseen.file.points, &r.unseen.redraws);
    if (!views.ok())
      return Status::Error(r.unseen.used ? r.unseen.path + ": " + views.status().message() : views.status().message());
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
  json u;
  u["used"] = r.unseen.used;
  if (r.unseen.used) {
    const UnseenPoints& f = r.unseen.file;
    u["path"] = r.unseen.path;
    u["sha256"] = r.unseen.sha256;
    u["points"] = f.points.size();
    u["views_redrawn"] = r.unseen.redraws.views_redrawn;
    u["draws_rejected"] = r.unseen.redraws.draws_rejected;
    u["most_rejected_per_view"] = r.unseen.redraws.most_rejected;
    if (f.recorded) {
      const UnseenOptions& o = f.options;
      u["recorded"] = {{"samples", o.samples},
                       {"seed", o.seed},
                       {"frame_stride", o.frame_stride},
                       {"pixel_stride", o.pixel_stride},
                       {"seen_radius_m", o.seen_radius_m},
                       {"near_m", o.near_m},
                       {"far_m", o.far_m},
                       {"depth_margin_m", o.depth_margin_m},
                       {"frames_used", f.frames_used},
                       {"frames_total", f.frames_total}};
    } else {
      u["recorded"] = nullptr;
    }
  } else {
    u["reason"] = r.unseen.reason;
  }
  j["unseen_points"] = u;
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
  if (r.unseen.used)
    appendf(&out, "unseen points: %s (%zu points; %zu views redrawn, %zu poses rejected)\n", r.unseen.path.c_str(),
            r.unseen.file.points.size(), r.unseen.redraws.views_redrawn, r.unseen.redraws.draws_rejected);
  else
    appendf(&out, "unseen points: none (%s)\n", r.unseen.reason.c_str());
  appendf(&out, "\n%s%12s%12s%12s%8s%9s\n", pad_right("metric", 16).c_str(), "mean", "median", "max", "views",
          "skipped");
  appendf(&out, "%s%12s%12s%12s%8zu%9zu\n", pad_right("Depth L1 [cm]", 16).c_str(),
          table_number(d.depth_l1_m * 100).c_str(), table_number(d.per_view_m.median * 100).c_str(),
          table_number(d.per_view_m.max * 100).c_str(), d.views_used, d.views_skipped);
  return out;
}

}  // namespace unislam::eval
