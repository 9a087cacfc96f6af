// Ablation tables: groups of configurations per scene, with the paper's rows as references.
#include "reports/ablation_report.h"

#include <algorithm>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>

#include "reports/reference_data.h"

namespace unislam {

namespace {

// A column of an ablation table: where our runs take it from (none: only the paper's rows) and
// the paper's key for it (none: the paper's table does not report it).
struct AblationColumn {
  const char* title;
  bool lower;
  int decimals;
  std::function<std::optional<double>(const RunRecord&)> ours;  // in the column's unit
  const char* paper_key;                                          // nullptr: none
};

std::optional<double> scaled(const std::optional<double>& v, double s) {
  if (!v) return std::nullopt;
  return *v * s;
}

const std::vector<AblationColumn>& ablation_columns() {
  static const std::vector<AblationColumn> cols = {
      {"ATE [cm]", true, 2, [](const RunRecord& r) { return scaled(r.ate_rmse_m, 100); }, "ate_rmse_cm"},
      {"Depth L1 [cm]", true, 2, [](const RunRecord& r) { return scaled(r.depth_l1_m, 100); }, "depth_l1_cm"},
      {"Acc. [cm]", true, 2, [](const RunRecord& r) { return scaled(r.accuracy_m, 100); }, "accuracy_cm"},
      {"Comp. [cm]", true, 2, [](const RunRecord& r) { return scaled(r.completion_m, 100); }, "completion_cm"},
      {"CR<5cm [%]", false, 2,
       [](const RunRecord& r) -> std::optional<double> {
         const auto f = r.completion_ratio.find(0.05);
         if (f == r.completion_ratio.end()) return std::nullopt;
         return f->second * 100;
       },
       nullptr},
      {"CR<1cm [%]", false, 2,
       [](const RunRecord& r) -> std::optional<double> {
         const auto f = r.completion_ratio.find(0.01);
         if (f == r.completion_ratio.end()) return std::nullopt;
         return f->second * 100;
       },
       "completion_ratio_1cm_pct"},
      {"PSNR [dB]", false, 2, [](const RunRecord& r) { return r.psnr_db; }, "psnr_db"},
  };
  return cols;
}

Result<nlohmann::ordered_json> paper_ablations() {
  try {
    return nlohmann::ordered_json::parse(kReferenceAblationJson);
  } catch (const std::exception& e) {
    return Status::Error(std::string("embedded ablation reference is not valid JSON: ") + e.what());
  }
}

}  // namespace

std::vector<std::string> paper_ablation_names() { return {"reweighting", "ba", "design"}; }

Result<std::vector<ResultTable>> build_ablation_tables(const std::vector<RunRecord>& runs,
                                                       const std::vector<AblationGroup>& groups) {
  auto paper = paper_ablations();
  if (!paper) return paper.status();
  std::vector<std::string> scenes;
  for (const auto& r : runs)
    if (std::find(scenes.begin(), scenes.end(), r.scene) == scenes.end()) scenes.push_back(r.scene);
  const auto& cols = ablation_columns();
  std::vector<ResultTable> out;
  for (const auto& g : groups) {
    const nlohmann::ordered_json* ref = nullptr;
    if (!g.paper.empty()) {
      const auto names = paper_ablation_names();
      if (std::find(names.begin(), names.end(), g.paper) == names.end())
        return Status::Error("ablation group '" + g.name + "': unknown paper table '" + g.paper +
                             "' (expected reweighting, ba or design)");
      ref = &(*paper)["tables"][g.paper];
    }
    for (const auto& scene : scenes) {
      // Which columns any row of this table fills: measured rows, then the paper's.
      std::vector<bool> used(cols.size(), false);
      bool any_run = false;
      for (const auto& [label, text] : g.rows)
        for (const auto& r : runs)
          if (r.label == label && r.scene == scene) {
            any_run = true;
            for (size_t c = 0; c < cols.size(); ++c) used[c] = used[c] || cols[c].ours(r).has_value();
          }
      if (!any_run) continue;
      if (ref)
        for (const auto& [row, values] : (*ref)["rows"].items())
          for (size_t c = 0; c < cols.size(); ++c)
            used[c] = used[c] || (cols[c].paper_key && values.contains(cols[c].paper_key));
      std::vector<TableColumn> tcols;
      for (size_t c = 0; c < cols.size(); ++c)
        if (used[c]) tcols.push_back({cols[c].title, cols[c].lower, cols[c].decimals});
      std::string caption = g.caption + ": " + scene + " (median over seeds; [min, max] n=seeds)";
      if (ref)
        caption += "; the paper's rows (italics) are its numbers on " + (*ref)["dataset"].get<std::string>() +
                   ", another dataset and a GPU, for the direction of each effect, not for its size";
      // Depth L1 says whether its views avoided the unseen points (as the main tables do).
      const auto depth_col = std::find_if(cols.begin(), cols.end(), [](const AblationColumn& c) {
        return std::string(c.title) == "Depth L1 [cm]";
      });
      if (depth_col != cols.end() && used[depth_col - cols.begin()]) {
        std::vector<RunRecord> these;
        for (const auto& [label, text] : g.rows)
          for (const auto& r : runs)
            if (r.label == label && r.scene == scene) these.push_back(r);
        if (const std::string u = depth_l1_unseen_caption(these); !u.empty()) caption += "; Depth L1: " + u;
      }
      ResultTable t("ablation_" + g.name + "_" + scene, caption, tcols, false);
      t.set_best_among_measured(true);
      for (const auto& [label, text] : g.rows)
        for (const auto& r : runs) {
          if (r.label != label || r.scene != scene) continue;
          for (size_t c = 0; c < cols.size(); ++c)
            if (used[c])
              if (const auto v = cols[c].ours(r)) t.add(text, cols[c].title, *v);
        }
      if (ref)
        for (const auto& [row, values] : (*ref)["rows"].items())
          for (size_t c = 0; c < cols.size(); ++c)
            if (used[c] && cols[c].paper_key && values.contains(cols[c].paper_key))
              t.add(row, cols[c].title, values[cols[c].paper_key].get<double>(), true);
      out.push_back(std::move(t));
    }
  }
  return out;
}

}  // namespace unislam
