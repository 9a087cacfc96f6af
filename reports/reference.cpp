// Reference tables from the embedded paper numbers.
#include "reports/reference.h"

#include <nlohmann/json.hpp>

#include "reports/reference_data.h"

namespace unislam {

std::vector<std::string> reference_sets() { return {"replica"}; }

Result<std::string> reference_json(const std::string& name) {
  if (name == "replica") return std::string(kReferenceReplicaJson);
  return Status::Error("unknown reference set '" + name + "' (available: replica)");
}

namespace {
struct MetricSpec {
  const char* key;
  const char* title;
  bool lower;
  int decimals;
};
}  // namespace

Result<std::vector<ResultTable>> reference_tables(const std::string& name) {
  auto text = reference_json(name);
  if (!text) return text.status();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(*text);
  } catch (const std::exception& e) {
    return Status::Error(std::string("embedded reference set is not valid JSON: ") + e.what());
  }
  std::vector<TableColumn> scene_cols;
  for (const auto& s : j["scenes"]) scene_cols.push_back({s.get<std::string>(), true, 2});
  const std::string notice = " (reported by the paper, on the real " + name + " data and different hardware)";
  std::vector<ResultTable> out;
  auto per_scene = [&](const std::string& id, const std::string& caption, const nlohmann::json& rows,
                       const char* metric, bool lower, int decimals) {
    std::vector<TableColumn> cols = scene_cols;
    for (auto& c : cols) {
      c.lower_is_better = lower;
      c.decimals = decimals;
    }
    ResultTable t(id, caption + notice, cols, true);
    for (auto it = rows.begin(); it != rows.end(); ++it) {
      const nlohmann::json& r = metric ? (*it)[metric] : *it;
      if (r.is_null()) continue;
      for (auto s = r["per_scene"].begin(); s != r["per_scene"].end(); ++s) t.add(it.key(), s.key(), s->get<double>(), true);
      t.set_average(it.key(), r["average"].get<double>());
    }
    out.push_back(std::move(t));
  };
  const auto& tables = j["tables"];
  per_scene("ref_" + name + "_ate", "Tracking ATE RMSE [cm] on " + name, tables["tracking_ate_rmse_cm"]["rows"],
            nullptr, true, 2);
  const MetricSpec recon[] = {{"depth_l1_cm", "Depth L1 [cm]", true, 2},
                              {"accuracy_cm", "Accuracy [cm]", true, 2},
                              {"completion_cm", "Completion [cm]", true, 2},
                              {"completion_ratio_5cm_pct", "Completion ratio < 5 cm [%]", false, 2},
                              {"completion_ratio_3cm_pct", "Completion ratio < 3 cm [%]", false, 2},
                              {"completion_ratio_1cm_pct", "Completion ratio < 1 cm [%]", false, 2}};
  for (const auto& m : recon)
    per_scene(std::string("ref_") + name + "_" + m.key, std::string(m.title) + " on " + name + ", protocol uni-slam",
              tables["reconstruction"]["rows"], m.key, m.lower, m.decimals);
  const MetricSpec render[] = {{"psnr_db", "PSNR [dB]", false, 2}, {"ssim", "SSIM (MS-SSIM)", false, 3},
                               {"lpips", "LPIPS", true, 3}};
  for (const auto& m : render)
    per_scene(std::string("ref_") + name + "_" + m.key, std::string(m.title) + " on " + name,
              tables["rendering"]["rows"], m.key, m.lower, m.decimals);
  ResultTable rt("ref_" + name + "_runtime", "Runtime and memory on " + name + " room0" + notice,
                 {{"Tracking [ms]", true, 1}, {"Track it.", true, 0}, {"Mapping [ms]", true, 1},
                  {"Map it.", true, 0}, {"FPS", false, 2}, {"Total [min]", true, 2}},
                 false);
  for (auto it = tables["runtime"]["rows"].begin(); it != tables["runtime"]["rows"].end(); ++it) {
    const auto& r = *it;
    rt.add(it.key(), "Tracking [ms]", r["tracking_ms"].get<double>(), true);
    rt.add(it.key(), "Track it.", r["tracking_iters"].get<double>(), true);
    rt.add(it.key(), "Mapping [ms]", r["mapping_ms"].get<double>(), true);
    rt.add(it.key(), "Map it.", r["mapping_iters"].get<double>(), true);
    rt.add(it.key(), "FPS", r["fps"].get<double>(), true);
    rt.add(it.key(), "Total [min]", r["total_min"].get<double>(), true);
  }
  out.push_back(std::move(rt));
  return out;
}

}  // namespace unislam
