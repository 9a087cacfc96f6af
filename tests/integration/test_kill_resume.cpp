// Crash safety of a run directory: `unislam run` is killed with SIGKILL at named moments (before
// its first checkpoint, between checkpoints, with a checkpoint's file written but not yet renamed
// (on the background writer's thread, once while the frame loop goes on),
// after the last checkpoint's commit, while the final outputs are written, and a resumed run killed
// again), then resumed with --resume; the final traj.txt, traj_tum.txt and mesh.ply are
// byte-identical to an uninterrupted run's, and no temporary file or stale checkpoint file is
// left. The moments are hit exactly through the test-only pause points of core/test_hook.h: the
// tool stops there and says so on stderr, and this test sends the SIGKILL. Tiny data (14 frames of
// 96x72) and cheap options keep it short.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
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

// 14 frames, checkpoints after frames 3, 7 and 11 (next_frame 4, 8, 12) and the final one (14).
const std::string kOptions =
    " --preset fast --seed 0 --threads 2 --set system.checkpoint_every=4 --set tracking.rays=256 "
    "--set tracking.iterations=4 --set mapping.rays=512 --set mapping.iterations=4 "
    "--set mapping.first_frame_iterations=30 --set mapping.every=3 --set field.log2_table_geometry=12 "
    "--set field.log2_table_appearance=12 --set mesh.voxel_m=0.08 --set system.render_every=5";

// Every file under `dir` whose name holds ".tmp." (what an atomic writer names its temporary).
std::vector<std::string> temp_files(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) out.push_back(e.path().string());
  return out;
}

// Whether a temporary file of `name` (an atomic writer's, not yet renamed) is under `dir`.
bool has_temp_of(const std::string& dir, const std::string& name) {
  const std::vector<std::string> temps = temp_files(dir);
  return std::any_of(temps.begin(), temps.end(), [&](const std::string& t) {
    return fs::path(t).filename().string().rfind(name + ".tmp.", 0) == 0;
  });
}

std::vector<std::string> names_in(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

class KillResume : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = std::make_unique<TempDir>();
    ToolRun r = run_unislam("--log-level warning synth --scene room --frames 14 --size 96x72 --seed 0 --out " +
                            data());
    ASSERT_EQ(r.rc, 0) << r.err;
    r = run_unislam("--log-level warning run --data " + data() + " --out " + reference() + kOptions);
    ASSERT_EQ(r.rc, 0) << r.err;
  }
  static void TearDownTestSuite() { tmp_.reset(); }
  static std::string data() { return tmp_->path() + "/data"; }
  static std::string reference() { return tmp_->path() + "/reference"; }
  static std::string run_args(const std::string& out, const std::string& extra) {
    return "run --data " + data() + " --out " + out + kOptions + " " + extra;
  }

  // Starts `unislam run` into `out` with UNISLAM_TEST_PAUSE_AT=point, waits until it says it
  // paused there, and kills it with SIGKILL. Fails when it ends before reaching the point.
  // `err_text`, when given, receives what the killed run printed to stderr.
  // `then_wait_for`, when given, is a file the run must write after pausing (on another thread)
  // before it is killed.
  static void run_until_killed(const std::string& out, const std::string& point, const std::string& extra = "",
                               std::string* err_text = nullptr, const std::string& then_wait_for = "") {
    const std::string err = out + ".stderr";
    const std::string cmd = "exec '" + std::string(UNISLAM_BIN) + "' " + run_args(out, extra) + " > /dev/null 2> '" +
                            err + "'";
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      setenv("UNISLAM_TEST_PAUSE_AT", point.c_str(), 1);
      execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    const std::string said = "unislam: test hook: paused at " + point.substr(0, point.find('@'));
    bool paused = false, ended = false;
    int status = 0;
    // A bound against a hang only (the run takes seconds); never a result threshold.
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(3);
    while (!paused && !ended && std::chrono::steady_clock::now() < give_up) {
      paused = read_text_file(err).find(said) != std::string::npos;
      ended = !paused && waitpid(pid, &status, WNOHANG) == pid;
      if (!paused && !ended) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    bool written = then_wait_for.empty();
    while (paused && !written && !ended && std::chrono::steady_clock::now() < give_up) {
      written = fs::exists(then_wait_for);
      ended = !written && waitpid(pid, &status, WNOHANG) == pid;
      if (!written && !ended) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (!ended) {
      kill(pid, SIGKILL);
      ASSERT_EQ(waitpid(pid, &status, 0), pid);
      EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    }
    ASSERT_TRUE(paused) << "the run never paused at " << point << "; its stderr:\n" << read_text_file(err);
    ASSERT_TRUE(written) << "paused at " << point << ", the run never wrote " << then_wait_for;
    if (err_text) *err_text = read_text_file(err);
    fs::remove(err);
  }

  static ToolRun resume(const std::string& out) { return run_unislam(run_args(out, "--resume")); }

  // The resumed run's outputs are the uninterrupted run's, byte for byte, and nothing stale or
  // temporary is left.
  static void expect_complete_like_reference(const std::string& out) {
    for (const char* f : {"traj.txt", "traj_kitti.txt", "traj_tum.txt", "mesh.ply"}) {
      ASSERT_TRUE(fs::exists(out + "/" + f)) << f;
      EXPECT_EQ(read_text_file(out + "/" + f), read_text_file(reference() + "/" + f)) << f << " differs";
    }
    EXPECT_TRUE(fs::exists(out + "/stats.json"));
    EXPECT_EQ(temp_files(out), std::vector<std::string>{});
    EXPECT_EQ(names_in(out + "/checkpoint"),
              (std::vector<std::string>{"field_000014.bin", "keyframes_000014.bin", "state.json"}));
    EXPECT_EQ(names_in(out + "/renders/color"), names_in(reference() + "/renders/color"));
  }

  static inline std::unique_ptr<TempDir> tmp_;
};

TEST_F(KillResume, BeforeTheFirstCheckpoint) {
  TempDir dir;
  const std::string out = dir.file("run");
  run_until_killed(out, "frame-done:2");
  EXPECT_FALSE(fs::exists(out + "/checkpoint/state.json"));
  const ToolRun r = resume(out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "holds no checkpoint to resume: starting from the first frame"));
  expect_complete_like_reference(out);
}

TEST_F(KillResume, BetweenCheckpoints) {
  TempDir dir;
  const std::string out = dir.file("run");
  std::string killed_err;
  run_until_killed(out, "frame-done:9", "", &killed_err);
  EXPECT_TRUE(Contains(read_text_file(out + "/checkpoint/state.json"), "\"next_frame\": 8"));
  EXPECT_FALSE(fs::exists(out + "/traj.txt"));
  // run.log holds every line the killed run logged (its stderr less the test hook's notice).
  const std::string hook = "unislam: test hook: paused at frame-done:9\n";
  ASSERT_TRUE(Contains(killed_err, hook));
  killed_err.erase(killed_err.find(hook), hook.size());
  const std::string killed_log = read_text_file(out + "/run.log");
  EXPECT_EQ(test::strip_log_timestamps(killed_log), killed_err);
  const ToolRun r = resume(out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "resuming " + out + " at frame 8"));
  expect_complete_like_reference(out);
  // The resumed run appended its lines.
  const std::string log = read_text_file(out + "/run.log");
  ASSERT_EQ(log.substr(0, killed_log.size()), killed_log);
  EXPECT_EQ(test::strip_log_timestamps(log.substr(killed_log.size())), r.err);
}

// The second checkpoint's state.json is written to its temporary file and synced, not renamed:
// the first checkpoint is still the committed one.
TEST_F(KillResume, WhileTheCommitPointIsWritten) {
  TempDir dir;
  const std::string out = dir.file("run");
  run_until_killed(out, "before-rename:state.json@2");
  // Its temporary file, and any the frame loop (which goes on meanwhile) was writing when killed.
  EXPECT_TRUE(has_temp_of(out, "state.json"));
  EXPECT_TRUE(Contains(read_text_file(out + "/checkpoint/state.json"), "\"next_frame\": 4"));
  const ToolRun r = resume(out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "removed 1 temporary file(s) an interrupted run left in " + out));
  EXPECT_TRUE(Contains(r.err, "resuming " + out + " at frame 4"));
  expect_complete_like_reference(out);
}

// The second checkpoint's field file is committed and its keyframes file is not: data files of a
// checkpoint that state.json does not name yet.
TEST_F(KillResume, WhileACheckpointsDataFilesAreWritten) {
  TempDir dir;
  const std::string out = dir.file("run");
  run_until_killed(out, "before-rename:keyframes_000008.bin");
  EXPECT_TRUE(fs::exists(out + "/checkpoint/field_000008.bin"));
  // Its temporary file, and any the frame loop (which goes on meanwhile) was writing when killed.
  EXPECT_TRUE(has_temp_of(out, "keyframes_000008.bin"));
  const ToolRun r = resume(out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "resuming " + out + " at frame 4"));
  expect_complete_like_reference(out);
}

// Checkpoints are written on a second thread: with the second checkpoint's field file written but
// not renamed there, the frame loop goes on (it renders frame 10, past that checkpoint's frame 8)
// until it is killed; the first checkpoint is still the committed one.
TEST_F(KillResume, WhileABackgroundWriteIsInFlightAndTheLoopGoesOn) {
  TempDir dir;
  const std::string out = dir.file("run");
  run_until_killed(out, "before-rename:field_000008.bin", "", nullptr, out + "/renders/color/frame000010.png");
  EXPECT_TRUE(Contains(read_text_file(out + "/checkpoint/state.json"), "\"next_frame\": 4"));
  EXPECT_FALSE(fs::exists(out + "/checkpoint/field_000008.bin"));
  // The field file's temporary, and any the loop was writing when it was killed.
  EXPECT_TRUE(has_temp_of(out, "field_000008.bin"));
  const ToolRun r = resume(out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "resuming " + out + " at frame 4"));
  expect_complete_like_reference(out);
}

// While the final outputs are written: traj.txt is there, traj_tum.txt only as a temporary file.
TEST_F(KillResume, WhileTheFinalOutputsAreWritten) {
  TempDir dir;
  const std::string out = dir.file("run");
  run_until_killed(out, "before-rename:traj_tum.txt");
  EXPECT_TRUE(fs::exists(out + "/traj.txt"));
  EXPECT_FALSE(fs::exists(out + "/traj_tum.txt"));
  ASSERT_EQ(temp_files(out).size(), 1u);
  const ToolRun r = resume(out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "resuming " + out + " at frame 12"));
  expect_complete_like_reference(out);
}

// After the final checkpoint's commit, before the older data files are removed: a finished run.
TEST_F(KillResume, AfterTheLastCommit) {
  TempDir dir;
  const std::string out = dir.file("run");
  run_until_killed(out, "after-rename:state.json@4");
  EXPECT_TRUE(fs::exists(out + "/checkpoint/field_000012.bin"));
  const ToolRun r = resume(out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "resuming " + out + " at frame 14"));
  expect_complete_like_reference(out);
}

// Killed, resumed, killed again while the resumed run writes its first checkpoint, resumed.
TEST_F(KillResume, AResumedRunKilledAgain) {
  TempDir dir;
  const std::string out = dir.file("run");
  run_until_killed(out, "frame-done:5");
  run_until_killed(out, "before-rename:state.json", "--resume");
  EXPECT_TRUE(Contains(read_text_file(out + "/checkpoint/state.json"), "\"next_frame\": 4"));
  const ToolRun r = resume(out);
  ASSERT_EQ(r.rc, 0) << r.err;
  expect_complete_like_reference(out);
}

}  // namespace
}  // namespace unislam
