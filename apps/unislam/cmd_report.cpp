// `unislam report`: tables like the paper's from run directories (stats.json + metrics/*.json).
#include <cstdio>
#include <memory>
#include <sstream>

#include "apps/unislam/commands.h"
#include "core/fileutil.h"
#include "core/status.h"
#include "reports/reference.h"
#include "reports/run_report.h"

namespace unislam::app {
namespace {

struct ReportArgs {
  std::vector<std::string> runs;
  std::string out = "report-out";
  std::string formats = "md,tex,csv,json";
  std::string reference;
};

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
  std::vector<ResultTable> tables = build_report_tables(runs);
  if (!a.reference.empty()) {
    auto ref = value_or_throw(reference_tables(a.reference));
    tables.insert(tables.end(), ref.begin(), ref.end());
  }
  ok_or_throw(write_report_tables(tables, a.out, split_commas(a.formats)));
  std::printf("%zu runs, %zu tables written to %s\n", runs.size(), tables.size(), a.out.c_str());
  return kExitOk;
}

CommandRegistrar reg({"report",
                      [](CLI::App& app) -> std::function<int()> {
                        auto* sub = app.add_subcommand(
                            "report", "tables like the paper's (Markdown, LaTeX, CSV, JSON) from run directories");
                        auto a = std::make_shared<ReportArgs>();
                        sub->add_option("runs", a->runs, "run directories (stats.json, metrics/*.json)")->required();
                        sub->add_option("--out", a->out, "output folder")->capture_default_str();
                        sub->add_option("--formats", a->formats, "comma list of md, tex, csv, json")->capture_default_str();
                        sub->add_option("--reference", a->reference,
                                        "append the paper's published tables for a dataset (replica)");
                        return [a]() { return report_command(*a); };
                      },
                      50});

}  // namespace
}  // namespace unislam::app
