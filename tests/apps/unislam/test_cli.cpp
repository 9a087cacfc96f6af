// The command line's conventions (apps/unislam/main.cpp, README "Usage"): a usage error exits 2
// and names the token at fault, an unknown subcommand or option is named as such (before a
// missing required option), the global options work before or after the subcommand and every
// --help lists them, and every error is one line starting with "unislam: error:".
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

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

}  // namespace
}  // namespace unislam
