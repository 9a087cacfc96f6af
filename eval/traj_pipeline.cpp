// Trajectory evaluation of two files.
#include "eval/traj_pipeline.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "eval/result_json.h"
#include "eval/text_table.h"

namespace unislam::eval {

using nlohmann::json;

Result<Trajectory> load_trajectory(const std::string& path, const std::string& format_name) {
  TrajectoryFormat f;
  if (format_name == "auto") {
    auto detected = detect_trajectory_format(path, "pass --gt-format/--est-format");
    if (!detected.ok()) return detected.status();
    f = *detected;
  } else if (!parse_trajectory_format(format_name, &f)) {
    return Status::Error("unknown trajectory format '" + format_name + "' (expected tum|replica|kitti|euroc|auto)");
  }
  return read_trajectory(path, f);
}

Result<TrajEvalResult> evaluate_trajectory_files(const TrajEvalInputs& in, const TrajEvalProtocol& protocol) {
  auto gt = load_trajectory(in.gt_path, in.gt_format);
  if (!gt.ok()) return gt.status();
  auto est = load_trajectory(in.est_path, in.est_format);
  if (!est.ok()) return est.status();
  auto evaluated = evaluate_trajectories(*gt, *est, protocol, in.gt_path, in.est_path);
  if (!evaluated.ok()) return evaluated.status();
  TrajEvalResult r = std::move(evaluated).value();
  for (const auto& [role, path] : {std::pair{"gt", in.gt_path}, std::pair{"est", in.est_path}}) {
    auto f = describe_input(role, path);
    if (!f.ok()) return f.status();
    r.inputs.push_back(std::move(f).value());
  }
  return r;
}

Result<TrajEvalResult> evaluate_trajectories(const Trajectory& gt, const Trajectory& est,
                                             const TrajEvalProtocol& protocol, const std::string& gt_name,
                                             const std::string& est_name) {
  TrajEvalResult r;
  r.options = protocol.options;
  if (protocol.auto_association)
    r.options.association.method =
        gt.has_timestamps && est.has_timestamps ? AssociationMethod::kTumGreedy : AssociationMethod::kIndex;
  auto ev = evaluate_trajectory(gt, est, r.options);
  if (!ev.ok()) return Status::Error(est_name + " vs " + gt_name + ": " + ev.status().message());
  r.evaluation = std::move(ev).value();
  return r;
}

json to_json(const TrajEvalResult& r) {
  json j = result_header("trajectory", nullptr, r.inputs);
  j["options"] = {{"association", to_string(r.options.association.method)},
                  {"max_difference_s", r.options.association.effective_max_difference()},
                  {"est_time_offset_s", r.options.association.est_time_offset_s},
                  {"alignment", to_string(r.options.alignment)},
                  {"rpe_delta", r.options.rpe_delta},
                  {"rpe_delta_unit", to_string(r.options.rpe_delta_unit)}};
  j["result"] = to_json(r.evaluation);
  return j;
}

std::string to_text(const TrajEvalResult& r) {
  const TrajectoryEvaluation& ev = r.evaluation;
  const Association& a = ev.association;
  std::string out;
  appendf(&out, "Trajectory: %s vs ground truth %s\n", r.inputs.at(1).path.c_str(), r.inputs.at(0).path.c_str());
  appendf(&out,
          "association %s: %zu pairs (ground truth %zu poses, estimate %zu poses, %zu non-finite GT skipped, "
          "%zu non-finite estimates skipped)\n",
          to_string(r.options.association.method).c_str(), a.pairs.size(), a.gt_count, a.est_count,
          a.skipped_non_finite_gt, a.skipped_non_finite_est);
  if (a.gt_count != a.est_count || a.pairs.size() < std::min(a.gt_count, a.est_count))
    appendf(&out, "note: partial result, only the associated pairs are scored\n");
  if (r.options.association.est_time_offset_s != 0)
    appendf(&out, "estimate timestamps shifted by %+g s before association\n", r.options.association.est_time_offset_s);
  appendf(&out, "alignment %s (scale %s), RPE delta %g %s (%zu pairs)\n\n", to_string(r.options.alignment).c_str(),
          table_number(ev.gt_from_est.scale, 4).c_str(), r.options.rpe_delta,
          to_string(r.options.rpe_delta_unit).c_str(), ev.rpe_pairs.size());
  appendf(&out, "%s%9s%9s%9s%9s%9s%9s%8s\n", pad_right("metric", 16).c_str(), "rmse", "mean", "median", "std", "min",
          "max", "count");
  auto row = [&out](const char* name, const ErrorStats& s, double scale) {
    appendf(&out, "%s%9s%9s%9s%9s%9s%9s%8zu\n", pad_right(name, 16).c_str(), table_number(s.rmse * scale).c_str(),
            table_number(s.mean * scale).c_str(), table_number(s.median * scale).c_str(),
            table_number(s.std * scale).c_str(), table_number(s.min * scale).c_str(),
            table_number(s.max * scale).c_str(), s.count);
  };
  row("ATE [cm]", ev.ate_m, 100.0);
  row("RPE trans [cm]", ev.rpe_translation_m, 100.0);
  row("RPE rot [deg]", ev.rpe_rotation_deg, 1.0);
  return out;
}

}  // namespace unislam::eval
