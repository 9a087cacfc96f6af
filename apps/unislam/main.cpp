// unislam: one binary, git-style subcommands (docs/architecture.md, "The command line").
#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "apps/unislam/commands.h"
#include "core/log.h"
#include "core/parallel.h"
#include "core/status.h"

namespace {
using namespace unislam;

using app::print_error;

// The deepest subcommand the command line chose ("unislam eval traj" -> traj), and its path.
const CLI::App* chosen_command(const CLI::App& app, std::string* path) {
  const CLI::App* cur = &app;
  *path = "unislam";
  for (;;) {
    const auto subs = cur->get_subcommands();
    if (subs.empty()) return cur;
    cur = subs.front();
    *path += " " + cur->get_name();
  }
}

std::string subcommand_names(const CLI::App& app) {
  std::string names;
  for (const CLI::App* s : app.get_subcommands({})) names += (names.empty() ? "" : ", ") + s->get_name();
  return names;
}

// A parse error as one line naming the token at fault. CLI11 checks required options and
// subcommands before it reports what it did not recognise, so an unknown token is looked for
// first: `unislam frobnicate` is an unknown subcommand, not a missing one, and `eval traj --bogus`
// an unknown option, not a missing --gt.
std::string usage_message(const CLI::App& app, const CLI::ParseError& e) {
  std::string path;
  const CLI::App* cmd = chosen_command(app, &path);
  const std::string see = " (see '" + path + " --help')";
  const std::string ctx = path == "unislam" ? "" : path.substr(8) + ": ";  // "eval traj: "
  const std::vector<std::string> extras = app.remaining(true);
  if (!extras.empty()) {
    const std::string& t = extras.front();
    if (t.size() > 1 && t[0] == '-') return ctx + "unknown option '" + t + "'" + see;
    if (cmd->get_require_subcommand_min() > 0)
      return ctx + "unknown subcommand '" + t + "' (expected one of: " + subcommand_names(*cmd) + ")" + see;
    return ctx + "unexpected argument '" + t + "'" + see;
  }
  if (cmd->get_require_subcommand_min() > 0 && cmd->get_subcommands().empty())
    return ctx + "a subcommand is required (one of: " + subcommand_names(*cmd) + ")" + see;
  return ctx + e.what() + see;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "unislam: Uni-SLAM (uncertainty-aware neural implicit RGB-D SLAM, WACV 2025) on the CPU,\n"
      "with dataset loaders, a synthetic sequence generator and the evaluation protocols of the\n"
      "dense neural SLAM literature. Run 'unislam SUBCOMMAND --help' for each subcommand."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("unislam ") + UNISLAM_VERSION);
  std::string log_level = "info";
  int threads = 0;
  const char* global = "Global options (before or after the subcommand)";
  app.add_option("--log-level", log_level, "debug|info|warning|error|quiet (stderr)")
      ->capture_default_str()
      ->group(global);
  app.add_option("--threads", threads, "worker threads, 0 = all cores")->capture_default_str()->group(global);
  // Subcommands inherit it: an option a subcommand does not know is tried as a global one, so
  // `unislam synth --threads 1 ...` works as `unislam --threads 1 synth ...`.
  app.fallthrough();

  auto& registry = app::command_registry();
  std::stable_sort(registry.begin(), registry.end(),
                   [](const app::Command& a, const app::Command& b) { return a.order < b.order; });
  std::vector<std::pair<CLI::App*, std::function<int()>>> runs;
  for (auto& cmd : registry) {
    const size_t before = app.get_subcommands({}).size();
    auto run = cmd.setup(app);
    auto subs = app.get_subcommands({});
    if (subs.size() > before) runs.emplace_back(subs.back(), std::move(run));
  }
  // Each subcommand's --help names the global options too.
  std::vector<CLI::App*> unvisited = app.get_subcommands({});
  while (!unvisited.empty()) {
    CLI::App* s = unvisited.back();
    unvisited.pop_back();
    const std::string f = s->get_footer();
    s->footer(f + (f.empty() ? "" : "\n\n") +
              "Global options: --log-level LEVEL and --threads N, before or after the subcommand.");
    for (CLI::App* c : s->get_subcommands({})) unvisited.push_back(c);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    print_error(usage_message(app, e));
    return app::kExitUsage;
  }
  LogLevel level;
  if (!parse_log_level(log_level, &level)) {
    print_error("--log-level: unknown level '" + log_level + "' (expected debug, info, warning, error or quiet)");
    return app::kExitUsage;
  }
  set_log_level(level);
  for (const std::string& notice : app::take_deprecation_notices()) log_warning(notice);
  if (threads < 0) {
    print_error("--threads must be >= 0 (0 = all cores), got " + std::to_string(threads));
    return app::kExitUsage;
  }
  if (threads > 0) set_num_threads(threads);

  for (auto& [sub, run] : runs)
    if (sub->parsed()) return app::run_reporting_errors(run);
  return app::kExitUsage;
}
