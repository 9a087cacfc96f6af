// The command line's conventions (apps/unislam/main.cpp, README "Usage"): a usage error exits 2
// and names the token at fault, an unknown subcommand or option is named as such (before a
// missing required option), the global options work before or after the subcommand and every
// --help lists them, and every error is one line starting with "unislam: error:". Also: the
// former option names, `run --json` and `report --json` against the files they wrote, progress
// lines in a pipe, a threaded-mode fault at the command line, and what any throw becomes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/unislam/commands.h"
#include "core/status.h"
#include "tests/support/run_tool.h"

#ifndef UNISLAM_BIN
#error "UNISLAM_BIN must name the unislam executable"
#endif

namespace unislam {
namespace {
namespace fs = std::filesystem;
using test::Contains;
using test::run_unislam;
using test::TempDir;
using test::ToolRun;

// Every line of `err` is an error line: "unislam: error: ...".
::testing::AssertionResult AllErrorLines(const std::string& err) {
  if (err.empty()) return ::testing::AssertionFailure() << "no error printed";
  std::istringstream in(err);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("unislam: error: ", 0) != 0) return ::testing::AssertionFailure() << "line: " << line;
  return ::testing::AssertionSuccess();
}

struct UsageCase {
  std::string args;
  std::string token;  // what stderr must name
};

TEST(Cli, UsageErrorsExitTwoNamingTheToken) {
  TempDir dir;
  const std::string gt = dir.file("gt.txt");
  const std::vector<UsageCase> cases = {
      {"synth --frames 3", "--out"},
      {"eval traj --gt " + gt + " --est " + gt + " --align foo", "--align: expected se3|sim3|none, got foo"},
      {"demo --size 16x16 --out " + dir.file("demo"), "--size: expected WxH with both >= 32, got '16x16'"},
      {"frobnicate", "unknown subcommand 'frobnicate'"},
      {"--bogus", "unknown option '--bogus'"},
      {"--bogus synth --list", "unknown option '--bogus'"},
      {"eval traj --bogus", "eval traj: unknown option '--bogus'"},
      {"eval frobnicate", "eval: unknown subcommand 'frobnicate' (expected one of: traj, mesh, depth-l1, render)"},
      {"synth --list --frames abc", "--frames"},
      {"synth --list extra", "unexpected argument 'extra'"},
      {"", "a subcommand is required"},
      {"eval", "eval: a subcommand is required"},
      {"--log-level loud synth --list", "--log-level: unknown level 'loud'"},
      {"synth --list --threads -1", "--threads must be >= 0 (0 = all cores), got -1"},
      {"eval traj --est " + gt, "--gt"},
  };
  for (const auto& c : cases) {
    const ToolRun r = run_unislam(c.args);
    EXPECT_EQ(r.rc, 2) << c.args << "\n" << r.err;
    EXPECT_TRUE(Contains(r.err, c.token)) << c.args;
    EXPECT_TRUE(AllErrorLines(r.err)) << c.args;
    EXPECT_EQ(r.out, "") << c.args;
  }
  EXPECT_FALSE(fs::exists(dir.file("demo")));
}

TEST(Cli, BadInputExitsOneWithTheSamePrefix) {
  TempDir dir;
  const ToolRun r = run_unislam("dataset info --data " + dir.file("nowhere"));
  EXPECT_EQ(r.rc, 1);
  EXPECT_TRUE(Contains(r.err, dir.file("nowhere")));
  EXPECT_TRUE(AllErrorLines(r.err)) << r.err;
}

TEST(Cli, GlobalOptionsWorkAfterTheSubcommand) {
  TempDir dir;
  // --log-level warning after the subcommand silences the info lines as before it does.
  const ToolRun before = run_unislam("--threads 1 --log-level warning synth --frames 4 --size 32x24 --no-unseen --out " +
                                     dir.file("a"));
  ASSERT_EQ(before.rc, 0) << before.err;
  const ToolRun after = run_unislam("synth --threads 1 --frames 4 --size 32x24 --no-unseen --out " + dir.file("b") +
                                    " --log-level warning");
  ASSERT_EQ(after.rc, 0) << after.err;
  EXPECT_EQ(after.err, before.err);
  EXPECT_EQ(test::read_text_file(dir.file("b") + "/traj.txt"), test::read_text_file(dir.file("a") + "/traj.txt"));
  // A nested subcommand takes them too; `run` has its own --threads, which still works.
  const ToolRun nested = run_unislam("eval traj --log-level warning --gt " + dir.file("a") + "/traj.txt --est " +
                                     dir.file("a") + "/traj.txt --gt-format replica --est-format replica");
  EXPECT_EQ(nested.rc, 0) << nested.err;
  const ToolRun run_help = run_unislam("run --threads 1 --help");
  EXPECT_EQ(run_help.rc, 0) << run_help.err;
}

// The former option names (README "One name for one thing") still work for a release: the same
// result as the new name, and one warning on stderr naming the new flag; --help shows only the new.
TEST(Cli, FormerOptionNamesStillWorkWithAWarning) {
  TempDir dir;
  const std::string data = dir.file("data");
  ASSERT_EQ(run_unislam("--log-level warning synth --frames 4 --size 32x24 --no-unseen --out " + data).rc, 0);
  const std::string mesh = data + "/mesh.ply", frames = data + "/results";
  struct Alias {
    std::string command, old_name, new_name, rest;
  };
  const std::vector<Alias> aliases = {
      {"dataset info --json", "--path", "--data", data},
      {"eval mesh --json --gt " + mesh + " --samples 2000 --no-icp", "--rec", "--est", mesh},
      {"eval depth-l1 --json --gt " + mesh + " --views 2 --no-icp", "--rec", "--est", mesh},
      {"eval render --json --gt " + frames, "--est-dir", "--est", frames},
      {"eval render --json --est " + frames, "--gt-dir", "--gt", frames},
  };
  for (const auto& a : aliases) {
    const ToolRun now = run_unislam(a.command + " " + a.new_name + " " + a.rest);
    const ToolRun before = run_unislam(a.command + " " + a.old_name + " " + a.rest);
    ASSERT_EQ(now.rc, 0) << a.command << "\n" << now.err;
    EXPECT_EQ(before.rc, 0) << a.command << " " << a.old_name << "\n" << before.err;
    EXPECT_EQ(before.out, now.out) << a.command << " " << a.old_name;
    EXPECT_FALSE(Contains(now.err, "deprecated")) << a.command;
    EXPECT_TRUE(Contains(before.err, "[warning] " + a.old_name + " is deprecated")) << before.err;
    EXPECT_TRUE(Contains(before.err, "use " + a.new_name)) << before.err;
    const std::string help = run_unislam(a.command.substr(0, a.command.find(" --json")) + " --help").out;
    EXPECT_TRUE(Contains(help, a.new_name)) << a.command;
    EXPECT_FALSE(Contains(help, a.old_name + " ")) << a.command << "\n" << help;
  }
  // dataset init's folder: both names write the same cam.json.
  const std::string init = " --fx 30 --fy 30 --cx 15.5 --cy 11.5 --depth-scale 1000 --force";
  ASSERT_EQ(run_unislam("--log-level warning synth --frames 2 --size 32x24 --no-unseen --format tum --out " +
                        dir.file("tum")).rc, 0);
  const ToolRun now = run_unislam("dataset init --data " + dir.file("tum") + init);
  ASSERT_EQ(now.rc, 0) << now.err;
  const std::string cam = test::read_text_file(dir.file("tum") + "/cam.json");
  const ToolRun before = run_unislam("dataset init --path " + dir.file("tum") + init);
  EXPECT_EQ(before.rc, 0) << before.err;
  EXPECT_TRUE(Contains(before.err, "--path is deprecated and will be removed in the next release: use --data"));
  EXPECT_EQ(test::read_text_file(dir.file("tum") + "/cam.json"), cam);
  // The warning is a log line: --log-level error silences it.
  const ToolRun quiet = run_unislam("--log-level error dataset info --path " + data);
  EXPECT_EQ(quiet.rc, 0);
  EXPECT_EQ(quiet.err, "");
  // Both names at once are two values of one option: a usage error.
  EXPECT_EQ(run_unislam("dataset info --data " + data + " --path " + data).rc, 2);
}

// The two --max-dt defaults differ because they are two tolerances; each --help says so.
TEST(Cli, MaxDtHelpSaysWhyTheDefaultsDiffer) {
  const ToolRun info = run_unislam("dataset info --help");
  EXPECT_TRUE(Contains(info.out, "--max-dt FLOAT=0.08"));
  EXPECT_TRUE(Contains(info.out, "Not `eval traj --max-dt`"));
  const ToolRun traj = run_unislam("eval traj --help");
  EXPECT_TRUE(Contains(traj.out, "default tum 0.02"));
  EXPECT_TRUE(Contains(traj.out, "Not `dataset info --max-dt` (0.08)"));
}

TEST(Cli, EveryHelpListsTheGlobalOptions) {
  for (const char* sub : {"", "synth", "run", "demo", "report", "dataset", "dataset info", "eval", "eval traj",
                          "matrix", "matrix plan"}) {
    const ToolRun r = run_unislam(std::string(sub) + " --help");
    EXPECT_EQ(r.rc, 0) << sub;
    EXPECT_TRUE(Contains(r.out, "--log-level")) << sub;
    EXPECT_TRUE(Contains(r.out, "--threads")) << sub;
  }
}

// A tiny fast run's settings: seconds, not minutes.
const std::string kTinyRun =
    " --preset fast --set system.threads=2 --set mesh.voxel_m=0.05 --set field.log2_table_geometry=12 "
    "--set field.log2_table_appearance=12";

// A 4-frame sequence at 32x24 in DIR/data.
std::string tiny_sequence(const TempDir& dir) {
  const std::string data = dir.file("data");
  const ToolRun r = run_unislam("--log-level warning synth --frames 4 --size 32x24 --no-unseen --out " + data);
  EXPECT_EQ(r.rc, 0) << r.err;
  return data;
}

// `run --json` and `report --json`: one JSON object on stdout, the log on stderr, and its fields
// are the files the commands wrote.
TEST(Cli, RunAndReportJsonDescribeTheFilesWritten) {
  TempDir dir;
  const std::string data = tiny_sequence(dir), run = dir.file("run");
  const ToolRun r = run_unislam("run --json --data " + data + " --out " + run + kTinyRun);
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);  // throws (the test fails) unless stdout is one JSON value
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(Contains(r.err, "[info] "));  // the log went to stderr
  EXPECT_EQ(j.at("run_dir"), run);
  const auto stats = nlohmann::json::parse(test::read_text_file(run + "/stats.json"));
  EXPECT_EQ(j.at("stats").at("totals"), stats.at("totals"));
  EXPECT_EQ(j.at("stats").at("preset"), "fast");
  EXPECT_FALSE(j.at("stats").contains("frames"));  // the per-frame records stay in the file
  EXPECT_EQ(j.at("stats").at("totals").at("frames"), 4);
  EXPECT_EQ(j.at("files").at("traj.txt"), run + "/traj.txt");
  const std::string traj = test::read_text_file(j.at("files").at("traj.txt").get<std::string>());
  EXPECT_EQ(std::count(traj.begin(), traj.end(), '\n'), 4);
  EXPECT_TRUE(fs::exists(j.at("files").at("mesh.ply").get<std::string>()));
  EXPECT_EQ(j.at("files").at("stats.json"), run + "/stats.json");

  const std::string out = dir.file("report");
  const ToolRun rep = run_unislam("report --json --formats md,csv,json " + run + " --out " + out);
  ASSERT_EQ(rep.rc, 0) << rep.err;
  const auto k = nlohmann::json::parse(rep.out);
  EXPECT_EQ(k.at("out"), out);
  EXPECT_EQ(k.at("runs"), 1);
  ASSERT_FALSE(k.at("files").empty());
  for (const auto& f : k.at("files")) EXPECT_TRUE(fs::exists(out + "/" + f.get<std::string>())) << f;
  size_t in_dir = 0;
  for (const auto& e : fs::directory_iterator(out)) in_dir += e.is_regular_file();
  EXPECT_EQ(k.at("files").size(), in_dir);
  // The tables listed are those of tables.json.
  const auto tables = nlohmann::json::parse(test::read_text_file(out + "/tables.json"));
  ASSERT_EQ(k.at("tables").size(), tables.size());
  for (size_t i = 0; i < tables.size(); ++i) EXPECT_EQ(k.at("tables").at(i), tables.at(i).at("id"));
  EXPECT_EQ(k.at("tables").size(), k.at("table_count").get<size_t>());
}

// Progress without a terminal (core/progress.h): stderr into a file, and a test clock that moves
// 4 s per reading, so that the lines do not depend on the machine's speed. Lines appear for the
// frame loop, at most 10 plus the end line per step, each another tenth on from the previous
// and at least 10 s after it.
TEST(Cli, ProgressLinesInAPipeAtABoundedRate) {
  TempDir dir;
  const std::string data = dir.file("data");
  ASSERT_EQ(run_unislam("--log-level warning synth --frames 12 --size 32x24 --no-unseen --out " + data).rc, 0);
  setenv("UNISLAM_TEST_PROGRESS_CLOCK", "4", 1);
  const ToolRun r = run_unislam("run --data " + data + " --out " + dir.file("run") + kTinyRun);
  unsetenv("UNISLAM_TEST_PROGRESS_CLOCK");
  ASSERT_EQ(r.rc, 0) << r.err;
  static const std::regex line(R"(\[info\] unislam run: (\d+)/12 \((\d+) %\) after (\d+) s.*)");
  std::istringstream in(r.err);
  std::string l;
  std::vector<int> done, secs;
  bool end_line = false;
  while (std::getline(in, l)) {
    std::smatch m;
    if (!std::regex_match(l, m, line)) continue;
    EXPECT_FALSE(end_line) << "a line after the end line: " << l;
    end_line = Contains(l, "| done");
    done.push_back(std::stoi(m[1]));
    secs.push_back(std::stoi(m[3]));
  }
  ASSERT_GE(done.size(), 2u) << r.err;
  EXPECT_LE(done.size(), 11u);
  EXPECT_EQ(done.back(), 12);  // the loop's last line says it finished
  for (size_t i = 1; i < done.size(); ++i) {
    if (i + 1 == done.size() && end_line) break;  // the end line keeps neither rule
    EXPECT_GT(done[i] * 10 / 12, done[i - 1] * 10 / 12) << "no new tenth at line " << i;
    EXPECT_GE(secs[i] - secs[i - 1], 10) << "two lines within 10 s at line " << i;
  }
  EXPECT_GE(secs.front(), 10);
  // The run's stdout is the result only.
  EXPECT_EQ(r.out, "run directory: " + dir.file("run") + "\n");
}

// A fault on either thread of system.mode=threaded (core/test_hook.h UNISLAM_TEST_FAULT_AT)
// ends `unislam run` with exit 1 and one error line naming the thread, the frame and the fault.
TEST(Cli, ThreadedModeFaultExitsOneWithItsMessage) {
  TempDir dir;
  const std::string data = tiny_sequence(dir);
  struct Fault {
    std::string point, message;
  };
  for (const Fault& f : {Fault{"before-mapping:2", "unislam: error: mapping thread failed on frame 2: test hook: "
                                                   "fault at before-mapping:2\n"},
                         Fault{"before-tracking:2", "unislam: error: internal error: test hook: fault at "
                                                    "before-tracking:2\n"}}) {
    setenv("UNISLAM_TEST_FAULT_AT", f.point.c_str(), 1);
    const ToolRun r = run_unislam("--log-level error run --data " + data + " --out " + dir.file(f.point) + kTinyRun +
                                  " --set system.mode=threaded");
    unsetenv("UNISLAM_TEST_FAULT_AT");
    EXPECT_EQ(r.rc, 1) << f.point << "\n" << r.err;
    EXPECT_EQ(r.err, f.message) << f.point;
    EXPECT_EQ(r.out, "") << f.point;
  }
}

// Whatever a subcommand throws becomes an exit code and one error line; a throw that is not a
// std::exception too, instead of std::terminate.
TEST(TopLevel, EveryThrowBecomesAnExitCodeAndOneErrorLine) {
  struct NotAnException {};
  struct Case {
    std::function<int()> run;
    int rc;
    std::string err;
  };
  const std::vector<Case> cases = {
      {[] { return 0; }, 0, ""},
      {[]() -> int { throw app::UsageError("--x: bad"); }, 2, "unislam: error: --x: bad\n"},
      {[]() -> int { throw InputError("f.txt: missing"); }, 1, "unislam: error: f.txt: missing\n"},
      {[]() -> int { throw std::logic_error("broken"); }, 1, "unislam: error: internal error: broken\n"},
      {[]() -> int { throw 42; }, 1, "unislam: error: internal error: an exception that is not a std::exception\n"},
      {[]() -> int { throw NotAnException{}; }, 1,
       "unislam: error: internal error: an exception that is not a std::exception\n"},
  };
  for (const auto& c : cases) {
    ::testing::internal::CaptureStderr();
    const int rc = app::run_reporting_errors(c.run);
    EXPECT_EQ(::testing::internal::GetCapturedStderr(), c.err);
    EXPECT_EQ(rc, c.rc) << c.err;
  }
}

}  // namespace
}  // namespace unislam
