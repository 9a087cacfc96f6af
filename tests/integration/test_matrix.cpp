// The matrix end to end through the tool (docs/matrix.md). `unislam matrix local` killed mid-way
// and started again: the whole process group gets SIGKILL once the first cell is done; the
// second start finishes the matrix without touching the done cell (same inodes and modification
// times, one attempt in its log) and every cell's metrics equal those of an uninterrupted matrix
// run with another thread split (paths aside: each matrix names its own folder in the result
// files). SIGTERM to `matrix local` alone leaves its cell interrupted. A failed cell's marker and
// exit code. A cell equals `unislam run` plus `unislam eval ... --json` typed by hand, on a
// recipe and on a TUM-layout folder. Tiny data (a few frames of 64x48 or smaller, cheap
// options) keeps it to about a minute.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "tests/support/run_tool.h"

#ifndef UNISLAM_BIN
#error "UNISLAM_BIN must name the unislam executable"
#endif

namespace unislam {
namespace {
namespace fs = std::filesystem;
using test::Contains;
using test::read_text_file;
using test::run_unislam;
using test::TempDir;
using test::ToolRun;

const char* kSpec = R"(datasets:
  - {synth: {scene: room, size: 64x48, frames: 6}}
presets: [fast]
seeds: [0]
variants:
  base: {}
  rw-none: {tracking.reweight.sdf: false, tracking.reweight.depth: false, tracking.reweight.rgb: false}
  ba-none: {mapping.ba: none}
set: {mesh.voxel_m: 0.08, system.checkpoint_every: 2, tracking.rays: 256, mapping.rays: 512}
evaluations: [traj, {mesh: {protocol: co-slam}}]
)";

struct FileId {
  ino_t inode = 0;
  int64_t mtime_ns = 0;
  bool operator==(const FileId& o) const { return inode == o.inode && mtime_ns == o.mtime_ns; }
};

FileId file_id(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return {};
  return {st.st_ino, static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

int count_of(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

TEST(MatrixLocal, KilledMidwayThenRestartedFinishesWithoutRedoingDoneCells) {
  const TempDir tmp;
  const std::string spec = tmp.file("spec.yaml");
  std::ofstream(spec) << kSpec;
  const std::string a = tmp.file("interrupted"), b = tmp.file("uninterrupted");
  for (const auto& dir : {a, b}) {
    const ToolRun plan = run_unislam("--log-level warning matrix plan '" + spec + "' --out '" + dir + "'");
    ASSERT_EQ(plan.rc, 0) << plan.err;
    EXPECT_TRUE(Contains(plan.out, "planned 3 cells"));
  }
  // The reference: uninterrupted, two cells at once with one thread each.
  const ToolRun ref = run_unislam("--threads 2 matrix local '" + b + "' --jobs 2");
  ASSERT_EQ(ref.rc, 0) << ref.err;

  // One cell at a time with two threads, in a process group of its own, killed whole with
  // SIGKILL as soon as cell 0 is done.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    setpgid(0, 0);
    const std::string log = tmp.file("first.log");
    freopen(log.c_str(), "w", stderr);
    freopen("/dev/null", "w", stdout);
    execl(UNISLAM_BIN, UNISLAM_BIN, "--threads", "2", "matrix", "local", a.c_str(), "--jobs", "1",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  setpgid(pid, pid);
  const std::string done0 = a + "/cells/0/done";
  bool saw_done = false;
  int status = 0;
  for (int i = 0; i < 3000 && !saw_done; ++i) {  // up to 5 minutes
    if (fs::exists(done0)) saw_done = true;
    else if (waitpid(pid, &status, WNOHANG) == pid) break;
    else std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(saw_done) << read_text_file(tmp.file("first.log"));
  ASSERT_EQ(kill(-pid, SIGKILL), 0);
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_FALSE(fs::exists(a + "/cells/2/done")) << "the kill came too late to interrupt the matrix";

  // What the done cell consists of, before the second start.
  const std::string run0 = a + "/runs/room/base/s0";
  const std::vector<std::string> kept = {done0, a + "/cells/0/log", run0 + "/traj.txt", run0 + "/stats.json",
                                         run0 + "/mesh.ply", run0 + "/metrics/traj.json", run0 + "/metrics/mesh.json"};
  std::vector<FileId> before;
  for (const auto& f : kept) {
    before.push_back(file_id(f));
    ASSERT_NE(before.back().inode, 0u) << f;
  }
  const ToolRun st = run_unislam("matrix status '" + a + "'");
  ASSERT_EQ(st.rc, 0) << st.err;
  EXPECT_TRUE(Contains(st.out, "3 cells: 1 done, 0 running, 0 failed")) << st.out;

  const ToolRun second = run_unislam("--threads 2 matrix local '" + a + "' --jobs 1");
  ASSERT_EQ(second.rc, 0) << second.err;
  EXPECT_TRUE(Contains(second.err, "start: 1 of 3 cells done before, 2 to run")) << second.err;
  EXPECT_TRUE(Contains(second.out, "all 3 cells done"));
  for (size_t i = 0; i < kept.size(); ++i) EXPECT_TRUE(file_id(kept[i]) == before[i]) << kept[i] << " was rewritten";
  EXPECT_EQ(count_of(read_text_file(a + "/cells/0/log"), "attempt "), 1);
  EXPECT_EQ(read_text_file(a + "/cells/0/attempts"), "1\n");

  // Every cell's metrics equal the uninterrupted matrix's, once each folder's own path is
  // replaced (the result files record their inputs' paths; their SHA-256 must agree too).
  for (const char* cell : {"room/base/s0", "room/rw-none/s0", "room/ba-none/s0"})
    for (const char* m : {"metrics/traj.json", "metrics/mesh.json", "traj.txt"}) {
      const std::string got = read_text_file(a + "/runs/" + cell + "/" + m);
      const std::string want = read_text_file(b + "/runs/" + cell + "/" + m);
      ASSERT_FALSE(want.empty()) << cell << "/" << m;
      EXPECT_EQ(replace_all(got, a, b), want) << cell << "/" << m;
    }

  const ToolRun rep = run_unislam("matrix report '" + a + "'");
  ASSERT_EQ(rep.rc, 0) << rep.err;
  EXPECT_TRUE(Contains(rep.out, "3 of 3 cells reported"));
  const std::string tables = read_text_file(a + "/report/tables.md");
  for (const char* row : {"| base |", "| rw-none |", "| ba-none |"}) EXPECT_TRUE(Contains(tables, row));
  EXPECT_TRUE(Contains(read_text_file(a + "/report/cells.md"), "No cell is missing."));

  // The same cells with an ablation table added to the report: planned again into the folder
  // (only the report changed), its table comes first, rows in the listed order, the paper's
  // BA rows after ours.
  std::ofstream(spec) << kSpec << "report: {ablations: [{name: ba, caption: BA rows, paper: ba,\n"
                      << "  rows: {ba-none: 'no BA', base: 'the method'}}]}\n";
  const ToolRun replan = run_unislam("--log-level warning matrix plan '" + spec + "' --out '" + a + "'");
  ASSERT_EQ(replan.rc, 0) << replan.err;
  ASSERT_EQ(run_unislam("matrix report '" + a + "'").rc, 0);
  const std::string ablation = read_text_file(a + "/report/tables.md");
  EXPECT_EQ(ablation.rfind("**BA rows: room (median over seeds", 0), 0u) << ablation.substr(0, 200);
  const size_t none = ablation.find("| no BA |"), method = ablation.find("| the method |"),
               paper = ablation.find("| *w/o BA* (paper) |");
  EXPECT_LT(none, method);
  EXPECT_LT(method, paper);
  EXPECT_NE(paper, std::string::npos);
  EXPECT_EQ(ablation.find("| rw-none |"), ablation.find("| rw-none |", ablation.find("**Tracking:")));
}

// A cell whose evaluation fails (no renders to score: system.render_every=0) leaves the `failed`
// marker naming the step and its log, exits 1, and shows as failed; the next attempt does not
// run the finished run again, only the evaluations.
TEST(MatrixLocal, FailedCellLeavesMarkerWithLogAndExitsOne) {
  const TempDir tmp;
  const std::string spec = tmp.file("spec.yaml");
  std::ofstream(spec) << "datasets: [{synth: {size: 32x32, frames: 4}}]\npresets: [fast]\nseeds: [0]\n"
                         "set: {system.render_every: 0, mesh.voxel_m: 0.1}\nevaluations: [traj, render]\n";
  const std::string dir = tmp.file("m");
  ASSERT_EQ(run_unislam("--log-level warning matrix plan '" + spec + "' --out '" + dir + "'").rc, 0);
  const ToolRun first = run_unislam("--threads 1 matrix run '" + dir + "' --cell 0");
  EXPECT_EQ(first.rc, 1);
  const std::string log = dir + "/cells/0/log";
  EXPECT_TRUE(Contains(first.err, "unislam: error: cell 0 (room/base/s0) failed in eval render: ")) << first.err;
  EXPECT_TRUE(Contains(first.err, "(log: " + log + ")"));
  const std::string failed = read_text_file(dir + "/cells/0/failed");
  EXPECT_TRUE(Contains(failed, "cell 0 (room/base/s0) failed in eval render: "));
  EXPECT_TRUE(Contains(failed, "\nlog: " + log + "\n"));
  EXPECT_FALSE(fs::exists(dir + "/cells/0/done"));
  EXPECT_FALSE(fs::exists(dir + "/cells/0/running"));
  EXPECT_TRUE(fs::exists(dir + "/runs/room/base/s0/metrics/traj.json"));  // the steps before it stay
  const ToolRun st = run_unislam("matrix status '" + dir + "'");
  EXPECT_TRUE(Contains(st.out, "1 cells: 0 done, 0 running, 1 failed")) << st.out;
  EXPECT_TRUE(Contains(st.out, "   0  failed      room/base/s0  cell 0 (room/base/s0) failed in eval render"));

  const ToolRun again = run_unislam("--threads 1 matrix local '" + dir + "'");
  EXPECT_EQ(again.rc, 1);
  EXPECT_TRUE(Contains(again.err, "unislam: error: 1 cell(s) failed:\n  cell 0 (room/base/s0): " + log)) << again.err;
  const std::string text = read_text_file(log);
  EXPECT_EQ(count_of(text, "attempt "), 2);
  EXPECT_EQ(count_of(text, "the run finished in an earlier attempt; evaluating it"), 1);
}

// SIGTERM to `matrix local` alone (not its group): it stops its running cell and exits non-zero
// naming the signal; the cell shows as interrupted (not running), to resume next time.
TEST(MatrixLocal, SigtermStopsTheRunningCellsAsInterrupted) {
  const TempDir tmp;
  const std::string spec = tmp.file("spec.yaml");
  std::ofstream(spec) << "datasets: [{synth: {size: 32x32, frames: 40}}]\npresets: [fast]\nseeds: [0]\n"
                         "set: {mesh.voxel_m: 0.1}\nevaluations: [traj]\n";
  const std::string dir = tmp.file("m");
  ASSERT_EQ(run_unislam("--log-level warning matrix plan '" + spec + "' --out '" + dir + "'").rc, 0);
  const std::string log = tmp.file("local.log");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    freopen(log.c_str(), "w", stderr);
    freopen("/dev/null", "w", stdout);
    execl(UNISLAM_BIN, UNISLAM_BIN, "--threads", "1", "matrix", "local", dir.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  bool running = false;
  for (int i = 0; i < 600 && !running; ++i) {
    running = fs::exists(dir + "/cells/0/running");
    if (!running) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(running) << read_text_file(log);
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_TRUE(Contains(read_text_file(log), "unislam: error: stopped by Terminated with 1 cell(s) running "
                                            "(interrupted: start `unislam matrix local` again to resume them)"));
  const ToolRun st = run_unislam("matrix status '" + dir + "'");
  EXPECT_TRUE(Contains(st.out, "1 cells: 0 done, 0 running, 0 failed, 1 interrupted, 0 pending")) << st.out;
}

// A cell is the commands a user (or the serial ci/ablation.sh before the matrix) types:
// `unislam run --resume --seed S --set system.label=V ...` and `unislam eval traj|mesh|render
// --json`, with the eval subcommands' defaults. The metrics files are byte-identical to those
// commands' output, once the run folders' paths are swapped (the files record their inputs).
TEST(MatrixCell, EqualsTheCommandsByHand) {
  const TempDir tmp;
  const std::string spec = tmp.file("spec.yaml");
  std::ofstream(spec) << "datasets: [{synth: {variant: degraded, size: 48x36, frames: 6}}]\npresets: [fast]\n"
                         "seeds: [3]\nvariants: {ba-none: {mapping.ba: none}}\n"
                         "set: {mesh.voxel_m: 0.08, system.render_every: 2}\n"
                         "evaluations: [traj, {mesh: {protocol: co-slam}}, render]\n";
  const std::string dir = tmp.file("m");
  ASSERT_EQ(run_unislam("--log-level warning matrix plan '" + spec + "' --out '" + dir + "'").rc, 0);
  const ToolRun cell = run_unislam("--threads 2 matrix run '" + dir + "' --cell 0");
  ASSERT_EQ(cell.rc, 0) << cell.err;
  const std::string data = dir + "/data/room", mine = dir + "/runs/room/ba-none/s3", hand = tmp.file("hand");
  const ToolRun run = run_unislam("--threads 1 --log-level warning run --data '" + data + "' --preset fast --out '" +
                                  hand + "' --seed 3 --resume --set system.label=ba-none --set mesh.voxel_m=0.08 "
                                  "--set system.render_every=2 --set mapping.ba=none");
  ASSERT_EQ(run.rc, 0) << run.err;
  const ToolRun traj = run_unislam("eval traj --gt '" + data + "/traj.txt' --est '" + hand + "/traj.txt' --json");
  const ToolRun mesh = run_unislam("--log-level warning eval mesh --gt '" + data + "/mesh.ply' --est '" + hand +
                                   "/mesh.ply' --protocol co-slam --data '" + data + "' --json");
  const ToolRun render = run_unislam("eval render --gt '" + data + "/results' --est '" + hand +
                                     "/renders/color' --json");
  for (const ToolRun* r : {&traj, &mesh, &render}) ASSERT_EQ(r->rc, 0) << r->err;
  EXPECT_EQ(replace_all(read_text_file(mine + "/metrics/traj.json"), mine, hand), traj.out);
  EXPECT_EQ(replace_all(read_text_file(mine + "/metrics/mesh.json"), mine, hand), mesh.out);
  EXPECT_EQ(replace_all(read_text_file(mine + "/metrics/render.json"), mine, hand), render.out);
  EXPECT_EQ(read_text_file(mine + "/traj.txt"), read_text_file(hand + "/traj.txt"));
  EXPECT_TRUE(Contains(read_text_file(mine + "/config.resolved.yaml"), "label: ba-none"));
}

// A dataset folder (not a recipe) in the TUM layout: the scene is the folder's name, and the
// trajectory is scored as docs/own-data.md scores it, the run's traj_tum.txt against
// groundtruth.txt with timestamps.
TEST(MatrixCell, FolderDatasetInTheTumLayout) {
  const TempDir tmp;
  const std::string data = tmp.file("desk");
  ASSERT_EQ(run_unislam("--log-level warning synth --scene room --size 32x32 --frames 6 --format tum --out '" + data +
                        "'").rc,
            0);
  const std::string spec = tmp.file("spec.yaml");
  std::ofstream(spec) << "datasets: [" << data << "]\npresets: [fast]\nseeds: [0]\nset: {mesh.voxel_m: 0.1}\n"
                         "evaluations: [traj]\n";
  const std::string dir = tmp.file("m");
  ASSERT_EQ(run_unislam("--log-level warning matrix plan '" + spec + "' --out '" + dir + "'").rc, 0);
  EXPECT_TRUE(Contains(read_text_file(dir + "/cells.tsv"), "0\tdesk/base/s0\tdesk\t0\tbase\tfast\t"));
  const ToolRun cell = run_unislam("--threads 1 matrix run '" + dir + "' --cell 0");
  ASSERT_EQ(cell.rc, 0) << cell.err;
  const std::string run = dir + "/runs/desk/base/s0";
  const ToolRun hand =
      run_unislam("eval traj --gt '" + data + "/groundtruth.txt' --est '" + run + "/traj_tum.txt' --json");
  ASSERT_EQ(hand.rc, 0) << hand.err;
  EXPECT_EQ(read_text_file(run + "/metrics/traj.json"), hand.out);
  EXPECT_TRUE(Contains(hand.out, "\"association\": \"tum\""));
}

}  // namespace
}  // namespace unislam
