// `unislam report`: tables like the paper's from run directories (stats.json + metrics/*.json),
// or with --pareto the accuracy-against-speed study of a preset's configurations (reports/pareto.h).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/unislam/commands.h"
#include "core/fileutil.h"
#include "core/log.h"
#include "core/output_dir.h"
#include "core/status.h"
#include "reports/html_report.h"
#include "reports/pareto.h"
#include "reports/reference.h"
#include "reports/run_report.h"

namespace unislam::app {
namespace {

struct ReportArgs {
  std::vector<std::string> runs;
  std::string out = "report-out";
  std::string formats = "md,tex,csv,json";
  std::string reference;
  bool pareto = false;
  bool overwrite = false;
  bool json = false;
};

// report's output folder: its own files mark it; any other non-empty folder is refused.
void prepare_report_out(const ReportArgs& a) {
  OutputDirRule rule;
  rule.holds = "a report";
  rule.holds_none = "no report";
  rule.markers = {"tables.md", "tables.tex", "tables.csv", "tables.json", "report.html",
                  "pareto.md", "pareto.csv", "pareto.png"};
  std::string notice;
  ok_or_throw(prepare_output_dir(a.out, rule, a.overwrite, &notice));
  if (!notice.empty()) log_info("report: " + notice);
}

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string part;
  while (std::getline(ss, part, ','))
    if (!part.empty()) out.push_back(part);
  return out;
}

int report_command(const ReportArgs& a) {
  std::vector<RunRecord> runs;
  for (const auto& d : a.runs) runs.push_back(value_or_throw(read_run_dir(d)));
  if (a.pareto) {
    const ParetoStudy study = value_or_throw(build_pareto_study(runs));
    prepare_report_out(a);
    ok_or_throw(write_pareto(study, a.out));
    if (a.json) {
      nlohmann::ordered_json j;
      j["out"] = a.out;
      j["runs"] = runs.size();
      j["configurations"] = study.rows.size();
      j["scenes"] = study.scenes;
      j["files"] = files_in(a.out);
      std::printf("%s\n", j.dump().c_str());
      return kExitOk;
    }
    std::printf("%zu runs, %zu configurations, %zu scene(s): pareto.md, pareto.csv, pareto.png written to %s\n",
                runs.size(), study.rows.size(), study.scenes.size(), a.out.c_str());
    return kExitOk;
  }
  std::vector<ResultTable> tables = build_report_tables(runs);
  if (!a.reference.empty()) {
    auto ref = value_or_throw(reference_tables(a.reference));
    tables.insert(tables.end(), ref.begin(), ref.end());
  }
  // html is the page (reports/html_report.h); the other formats are table files.
  std::vector<std::string> formats = split_commas(a.formats);
  for (const auto& f : formats)
    if (f != "md" && f != "tex" && f != "csv" && f != "json" && f != "html")
      throw UsageError("--formats: unknown report format '" + f + "' (expected md, tex, csv, json or html)");
  const auto html = std::find(formats.begin(), formats.end(), "html");
  const bool want_html = html != formats.end();
  formats.erase(std::remove(formats.begin(), formats.end(), "html"), formats.end());
  prepare_report_out(a);
  ok_or_throw(write_report_tables(tables, a.out, formats));
  if (want_html) {
    HtmlReportOptions options;
    options.intro.push_back(std::to_string(runs.size()) + " run(s) reported by `unislam report` (unislam " +
                            UNISLAM_VERSION + "). Plots are drawn from each run's stats.json, metrics/traj.json and "
                            "renders/ (docs/evaluation.md, \"report.html\").");
    ok_or_throw(write_html_report(runs, tables, a.out, options));
  }
  if (a.json) {
    nlohmann::ordered_json j;
    j["out"] = a.out;
    j["runs"] = runs.size();
    j["table_count"] = tables.size();
    nlohmann::ordered_json ids = nlohmann::ordered_json::array();
    for (const auto& t : tables) ids.push_back(t.id());
    j["tables"] = ids;
    j["html"] = want_html;
    j["files"] = files_in(a.out);
    std::printf("%s\n", j.dump().c_str());
    return kExitOk;
  }
  std::printf("%zu runs, %zu tables written to %s%s\n", runs.size(), tables.size(), a.out.c_str(),
              want_html ? " (with report.html)" : "");
  return kExitOk;
}

CommandRegistrar reg({"report",
                      [](CLI::App& app) -> std::function<int()> {
                        auto* sub = app.add_subcommand(
                            "report",
                            "tables like the paper's (Markdown, LaTeX, CSV, JSON), or the Pareto study (--pareto), "
                            "from run directories");
                        sub->footer(
                            "With --pareto: pareto.md, pareto.csv and pareto.png instead of the tables. One row per\n"
                            "label: per scene the median over its runs of FPS, ATE, accuracy, completion and\n"
                            "completion ratio < 5 cm, then the conservative aggregate over scenes (minimum FPS and\n"
                            "CR, maximum ATE, accuracy and completion) and whether the label is on the ATE/FPS and\n"
                            "accuracy/FPS fronts (non-dominated). Every run needs stats.json totals.fps and\n"
                            "metrics/traj.json (exit 1 naming the directory otherwise). ci/pareto.sh runs the sweep.\n\n"
                            "With --formats html: report.html, one self-contained page (pictures in OUT/figures/)\n"
                            "with every table and per run: the top-down trajectory aligned to ground truth and\n"
                            "coloured by per-frame ATE, ATE over frames, image uncertainty over frames with local BA,\n"
                            "LLCO and global BA marked beside the camera speed, tracking and mapping ms per frame,\n"
                            "the fraction of tracking rays the pixel-uncertainty mask took out per frame (frames\n"
                            "that see the window, glass or the moving object shaded where the data is a sensor-variant\n"
                            "synthetic sequence), the rendered and input images and the uncertainty maps on a log\n"
                            "scale (at the last rendered frame; on sensor data at the rendered frame with the most\n"
                            "dark, glossy, backdrop and mover pixels), and the Pareto front when the runs have\n"
                            "several labels. A plot whose data a run lacks is replaced by a note naming what is\n"
                            "missing.");
                        auto a = std::make_shared<ReportArgs>();
                        sub->add_option("runs", a->runs, "run directories (stats.json, metrics/*.json)")->required();
                        sub->add_option("--out", a->out, "output folder: new or empty, or a report's with --overwrite")
                            ->capture_default_str();
                        sub->add_flag("--json", a->json,
                                      "print one JSON object to stdout: the folder, the runs, the tables' ids and "
                                      "the files written");
                        sub->add_flag("--overwrite", a->overwrite,
                                      "empty --out first when it holds a report (never a folder that holds none)");
                        auto* formats =
                            sub->add_option("--formats", a->formats,
                                            "comma list of md, tex, csv, json, html (report.html: the tables and "
                                            "per-run plots)")
                                ->capture_default_str();
                        auto* reference = sub->add_option("--reference", a->reference,
                                                          "append the paper's published tables for a dataset (replica)");
                        sub->add_flag("--pareto", a->pareto,
                                      "write the Pareto study of the runs' labels (accuracy and ATE against FPS) "
                                      "instead of the tables")
                            ->excludes(formats)
                            ->excludes(reference);
                        return [a]() { return report_command(*a); };
                      },
                      50});

}  // namespace
}  // namespace unislam::app
