// unislam: one binary, git-style subcommands (docs/architecture.md, "The command line").
#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>

#include "apps/unislam/commands.h"
#include "core/log.h"
#include "core/parallel.h"
#include "core/status.h"

int main(int argc, char** argv) {
  using namespace unislam;
  CLI::App app{
      "unislam: Uni-SLAM (uncertainty-aware neural implicit RGB-D SLAM, WACV 2025) on the CPU,\n"
      "with dataset loaders, a synthetic sequence generator and the evaluation protocols of the\n"
      "dense neural SLAM literature. Run 'unislam SUBCOMMAND --help' for each subcommand."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("unislam ") + UNISLAM_VERSION);
  std::string log_level = "info";
  int threads = 0;
  app.add_option("--log-level", log_level, "debug|info|warning|error|quiet (stderr)")
      ->capture_default_str();
  app.add_option("--threads", threads, "worker threads, 0 = all cores")->capture_default_str();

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

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? app::kExitOk : app::kExitUsage;
  }
  LogLevel level;
  if (!parse_log_level(log_level, &level)) {
    std::fprintf(stderr, "unislam: --log-level: unknown level '%s'\n", log_level.c_str());
    return app::kExitUsage;
  }
  set_log_level(level);
  if (threads > 0) set_num_threads(threads);

  try {
    for (auto& [sub, run] : runs)
      if (sub->parsed()) return run();
  } catch (const InputError& e) {
    std::fprintf(stderr, "unislam: error: %s\n", e.what());
    return app::kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unislam: internal error: %s\n", e.what());
    return app::kExitBadInput;
  }
  return app::kExitUsage;
}
