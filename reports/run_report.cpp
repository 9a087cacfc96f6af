// Run directory reader and report tables.
#include "reports/run_report.h"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/fileutil.h"
#include "slam/system/run_stats.h"

namespace unislam {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

Result<json> read_json(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.status();
  try {
    return json::parse(*text);
  } catch (const std::exception& e) {
    return error_at(path, std::string("invalid JSON: ") + e.what());
  }
}

std::optional<double> num(const json& j, std::initializer_list<const char*> path) {
  const json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return std::nullopt;
    p = &(*p)[k];
  }
  if (!p->is_number()) return std::nullopt;
  const double v = p->get<double>();
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

// A recorded number, or none when it is not finite (NaN is how stats.json's null reads).
std::optional<double> finite(double v) {
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// The protocol settings that bear on one metric file: mesh metrics (culling, samples, ICP, CR
// thresholds) or Depth L1 (ICP, variant, views); both record the whole protocol, but a caption
// should name only what produced its numbers.
enum class ProtocolPart { kMesh, kDepthL1 };

std::string protocol_text(const json& p, ProtocolPart part) {
  std::string t = "protocol " + p.value("name", std::string("?"));
  const bool mesh = part == ProtocolPart::kMesh;
  if (mesh && p.contains("culling")) {
    const auto& c = p["culling"];
    t += ": culling " + c.value("mode", std::string("?"));
    if (c.value("mode", std::string()) == "occlusion" || c.value("mode", std::string()) == "virtual-cams")
      t += " (every " + fmt(c.value("frame_stride", 1.0)) + " poses, eps " + fmt(100 * c.value("occlusion_eps_m", 0.0)) + " cm)";
  }
  if (mesh && p.contains("samples")) t += ", " + fmt(p["samples"].get<double>()) + " samples";
  if (p.contains("icp")) t += std::string(mesh ? ", ICP " : ": ICP ") + (p["icp"].get<bool>() ? "on" : "off");
  if (mesh && p.contains("completion_ratio_thresholds_m")) {
    t += ", CR thresholds";
    for (const auto& x : p["completion_ratio_thresholds_m"]) t += " " + fmt(100 * x.get<double>()) + " cm";
  }
  if (!mesh && p.contains("depth_l1")) {
    const auto& d = p["depth_l1"];
    t += ", " + d.value("variant", std::string("?")) + " pixels over " + fmt(d.value("views", 0.0)) + " views";
  }
  if (p.contains("seed")) t += ", seed " + fmt(p["seed"].get<double>());
  return t;
}

}  // namespace

Result<RunRecord> read_run_dir(const std::string& dir) {
  RunRecord r;
  r.dir = dir;
  // stats.json through the run's own codec (slam/system/run_stats.h).
  auto stats = read_run_stats(dir + "/stats.json");
  if (!stats) return stats.status();
  const RunStats& s = *stats;
  r.label = s.label;
  std::string root = s.dataset.root;
  while (!root.empty() && root.back() == '/') root.pop_back();
  r.scene = root.empty() ? fs::path(dir).filename().string() : fs::path(root).filename().string();
  const RunSummary& t = s.summary;
  r.fps = finite(t.fps);
  r.tracking_ms_per_it = finite(t.tracking_ms_per_iteration);
  r.tracking_it_per_frame = finite(t.tracking_iterations_per_frame);
  r.mapping_ms_per_it = finite(t.mapping_ms_per_iteration);
  r.mapping_it_per_frame = finite(t.mapping_iterations_per_frame);
  r.total_minutes = finite(t.total_minutes);
  r.parameter_count = static_cast<double>(t.parameter_count);
  r.peak_memory_bytes = static_cast<double>(t.peak_memory_bytes);
  const std::string m = dir + "/metrics/";
  if (fs::exists(m + "traj.json")) {
    auto j = read_json(m + "traj.json");
    if (!j) return j.status();
    r.ate_rmse_m = num(*j, {"result", "ate_m", "rmse"});
  }
  if (fs::exists(m + "mesh.json")) {
    auto j = read_json(m + "mesh.json");
    if (!j) return j.status();
    r.accuracy_m = num(*j, {"result", "sample_to_sample", "accuracy_m"});
    r.completion_m = num(*j, {"result", "sample_to_sample", "completion_m"});
    r.accuracy_p2m_m = num(*j, {"result", "point_to_mesh", "accuracy_m"});
    r.completion_p2m_m = num(*j, {"result", "point_to_mesh", "completion_m"});
    const json* cr = nullptr;
    if ((*j).contains("result") && (*j)["result"].contains("sample_to_sample"))
      cr = &(*j)["result"]["sample_to_sample"]["completion_ratio"];
    if (cr && cr->is_array())
      for (const auto& e : *cr)
        if (e.contains("threshold_m") && e.contains("ratio"))
          r.completion_ratio[e["threshold_m"].get<double>()] = e["ratio"].get<double>();
    if ((*j).contains("protocol")) {
      r.protocol = (*j)["protocol"].value("name", std::string());
      r.protocol_text = protocol_text((*j)["protocol"], ProtocolPart::kMesh);
    }
  }
  if (fs::exists(m + "depth_l1.json")) {
    auto j = read_json(m + "depth_l1.json");
    if (!j) return j.status();
    r.depth_l1_m = num(*j, {"result", "depth_l1_m"});
    if ((*j).contains("protocol")) r.depth_l1_text = protocol_text((*j)["protocol"], ProtocolPart::kDepthL1);
  }
  if (fs::exists(m + "render.json")) {
    auto j = read_json(m + "render.json");
    if (!j) return j.status();
    r.psnr_db = num(*j, {"result", "psnr_db"});
    r.ssim = num(*j, {"result", "ssim"});
    r.ms_ssim = num(*j, {"result", "ms_ssim"});
  }
  return r;
}

std::vector<ResultTable> build_report_tables(const std::vector<RunRecord>& runs) {
  std::vector<std::string> scenes, labels;
  for (const auto& r : runs) {
    if (std::find(scenes.begin(), scenes.end(), r.scene) == scenes.end()) scenes.push_back(r.scene);
    if (std::find(labels.begin(), labels.end(), r.label) == labels.end()) labels.push_back(r.label);
  }
  std::string proto;
  for (const auto& r : runs)
    if (!r.protocol_text.empty()) proto = r.protocol_text;
  const std::string proto_caption = proto.empty() ? "" : "; " + proto;
  std::vector<ResultTable> out;
  auto per_scene = [&](const std::string& id, const std::string& caption, bool lower, int decimals, double scale,
                       auto getter) {
    std::vector<TableColumn> cols;
    for (const auto& s : scenes) cols.push_back({s, lower, decimals});
    ResultTable t(id, caption, cols, true);
    bool any = false;
    for (const auto& l : labels) {
      for (const auto& r : runs) {
        if (r.label != l) continue;
        const std::optional<double> v = getter(r);
        if (v) {
          t.add(l, r.scene, *v * scale);
          any = true;
        }
      }
    }
    if (any) out.push_back(std::move(t));
  };
  const std::string median_note = " (median over runs; [min, max] n=runs where repeated)";
  per_scene("ate", "Tracking: ATE RMSE [cm]" + median_note, true, 2, 100.0, [](const RunRecord& r) { return r.ate_rmse_m; });
  std::string depth_proto;
  for (const auto& r : runs)
    if (!r.depth_l1_text.empty()) depth_proto = "; " + r.depth_l1_text;
  per_scene("depth_l1", "Reconstruction: Depth L1 [cm]" + median_note + depth_proto, true, 2, 100.0,
            [](const RunRecord& r) { return r.depth_l1_m; });
  per_scene("accuracy", "Reconstruction: accuracy [cm], sample-to-sample" + median_note + proto_caption, true, 2, 100.0,
            [](const RunRecord& r) { return r.accuracy_m; });
  per_scene("completion", "Reconstruction: completion [cm], sample-to-sample" + median_note + proto_caption, true, 2,
            100.0, [](const RunRecord& r) { return r.completion_m; });
  std::set<double> thresholds;
  for (const auto& r : runs)
    for (const auto& [thr, v] : r.completion_ratio) thresholds.insert(thr);
  for (auto it = thresholds.rbegin(); it != thresholds.rend(); ++it) {
    const double thr = *it;
    char id[64];
    std::snprintf(id, sizeof(id), "completion_ratio_%gcm", thr * 100);
    per_scene(id, "Reconstruction: completion ratio < " + fmt(thr * 100) + " cm [%]" + median_note + proto_caption, false,
              2, 100.0, [thr](const RunRecord& r) -> std::optional<double> {
                auto f = r.completion_ratio.find(thr);
                if (f == r.completion_ratio.end()) return std::nullopt;
                return f->second;
              });
  }
  per_scene("accuracy_p2m", "Reconstruction: accuracy [cm], point-to-mesh (exact)" + median_note + proto_caption, true, 2,
            100.0, [](const RunRecord& r) { return r.accuracy_p2m_m; });
  per_scene("completion_p2m", "Reconstruction: completion [cm], point-to-mesh (exact)" + median_note + proto_caption, true,
            2, 100.0, [](const RunRecord& r) { return r.completion_p2m_m; });
  const std::string lpips = "; LPIPS: not available (needs pretrained network weights)";
  per_scene("psnr", "Rendering: PSNR [dB]" + median_note + lpips, false, 2, 1.0, [](const RunRecord& r) { return r.psnr_db; });
  per_scene("ssim", "Rendering: SSIM" + median_note + lpips, false, 3, 1.0, [](const RunRecord& r) { return r.ssim; });
  per_scene("ms_ssim", "Rendering: MS-SSIM (reported as SSIM by Uni-SLAM)" + median_note + lpips, false, 3, 1.0,
            [](const RunRecord& r) { return r.ms_ssim; });

  // Runtime and memory: every run of a label (all scenes) aggregated by median.
  ResultTable rt("runtime", "Runtime and memory (median over all runs of a configuration, this machine)",
                 {{"Tracking [ms/it]", true, 1}, {"Track it./frame", true, 1}, {"Mapping [ms/it]", true, 1},
                  {"Map it./frame", true, 1}, {"FPS", false, 2}, {"Total [min]", true, 2}, {"Params [M]", true, 2},
                  {"Peak mem [MB]", true, 0}},
                 false);
  bool any_rt = false;
  for (const auto& r : runs) {
    auto add = [&](const char* col, const std::optional<double>& v, double scale) {
      if (v) {
        rt.add(r.label, col, *v * scale);
        any_rt = true;
      }
    };
    add("Tracking [ms/it]", r.tracking_ms_per_it, 1);
    add("Track it./frame", r.tracking_it_per_frame, 1);
    add("Mapping [ms/it]", r.mapping_ms_per_it, 1);
    add("Map it./frame", r.mapping_it_per_frame, 1);
    add("FPS", r.fps, 1);
    add("Total [min]", r.total_minutes, 1);
    add("Params [M]", r.parameter_count, 1e-6);
    add("Peak mem [MB]", r.peak_memory_bytes, 1.0 / (1024.0 * 1024.0));
  }
  if (any_rt) out.push_back(std::move(rt));

  // Ablation summary: per label, the mean over scenes of the per-scene medians.
  if (labels.size() > 1) {
    ResultTable ab("ablation", "Configurations compared: mean over scenes of per-scene medians" + proto_caption,
                   {{"ATE [cm]", true, 2}, {"Acc. [cm]", true, 2}, {"Comp. [cm]", true, 2}, {"CR<5cm [%]", false, 2},
                    {"PSNR [dB]", false, 2}},
                   false);
    for (const auto& l : labels) {
      auto mean_of_medians = [&](auto getter) -> std::optional<double> {
        double sum = 0;
        int n = 0;
        for (const auto& s : scenes) {
          std::vector<double> v;
          for (const auto& r : runs)
            if (r.label == l && r.scene == s) {
              auto x = getter(r);
              if (x) v.push_back(*x);
            }
          auto st = aggregate_runs(v);
          if (st) {
            sum += st->median;
            ++n;
          }
        }
        if (n == 0) return std::nullopt;
        return sum / n;
      };
      auto put = [&](const char* col, std::optional<double> v, double scale) {
        if (v) ab.add(l, col, *v * scale);
      };
      put("ATE [cm]", mean_of_medians([](const RunRecord& r) { return r.ate_rmse_m; }), 100);
      put("Acc. [cm]", mean_of_medians([](const RunRecord& r) { return r.accuracy_m; }), 100);
      put("Comp. [cm]", mean_of_medians([](const RunRecord& r) { return r.completion_m; }), 100);
      put("CR<5cm [%]", mean_of_medians([](const RunRecord& r) -> std::optional<double> {
            auto f = r.completion_ratio.find(0.05);
            if (f == r.completion_ratio.end()) return std::nullopt;
            return f->second;
          }),
          100);
      put("PSNR [dB]", mean_of_medians([](const RunRecord& r) { return r.psnr_db; }), 1);
    }
    out.push_back(std::move(ab));
  }
  return out;
}

Status write_report_tables(const std::vector<ResultTable>& tables, const std::string& out_dir,
                           const std::vector<std::string>& formats) {
  for (const auto& f : formats) {
    std::string content;
    std::string name;
    if (f == "md") {
      name = "tables.md";
      for (const auto& t : tables) content += t.to_markdown() + "\n";
    } else if (f == "tex") {
      name = "tables.tex";
      content = "% requires \\usepackage{booktabs}\n";
      for (const auto& t : tables) content += t.to_latex() + "\n";
    } else if (f == "csv") {
      name = "tables.csv";
      content = "table,row,reference,column,median,min,max,count,best\n";
      for (const auto& t : tables) {
        const std::string c = t.to_csv();
        content += c.substr(c.find('\n') + 1);
      }
    } else if (f == "json") {
      name = "tables.json";
      content = "[\n";
      for (size_t i = 0; i < tables.size(); ++i) content += tables[i].to_json() + (i + 1 < tables.size() ? ",\n" : "\n");
      content += "]\n";
    } else {
      return Status::Error("unknown report format '" + f + "' (expected md, tex, csv or json)");
    }
    Status s = write_file_atomic(out_dir + "/" + name, content);
    if (!s) return s;
  }
  return Status::Ok();
}

}  // namespace unislam
