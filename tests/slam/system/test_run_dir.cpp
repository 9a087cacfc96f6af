// The run directory's rules through the built tool (slam/system/run_dir.h): `unislam run` refuses
// a non-empty --out unless it resumes (--resume) or clears it (--overwrite), and --overwrite
// clears only a folder that holds a run; --resume refuses a checkpoint whose fingerprint differs,
// naming each key, accepts an unchanged rerun, and starts afresh (with a notice) where there is no
// checkpoint; no output of an earlier run survives into the next. Also `unislam demo`'s checks of
// its arguments, made before any work; the model-design encodings end to end. The provenance a
// run records: run.log (the stderr lines with timestamps, appended on --resume) and stats.json's
// build and CPU. Each run is 4 frames of 48x36 with a few iterations.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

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

// The options of every run here: cheap, and deterministic (the synchronous loop).
const std::string kCheap =
    " --preset fast --set system.threads=2 --set tracking.iterations=2 --set tracking.rays=64 --set mapping.iterations=2 "
    "--set mapping.rays=128 --set mapping.first_frame_iterations=5 --set mapping.every=2 "
    "--set field.log2_table_geometry=10 --set field.log2_table_appearance=10 --set mesh.voxel_m=0.1 ";

class RunDir : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = std::make_unique<TempDir>();
    for (const char* seed : {"0", "1"}) {
      const ToolRun r = run_unislam("--log-level warning synth --scene room --frames 4 --size 48x36 --seed " +
                                    std::string(seed) + " --out " + data(seed));
      ASSERT_EQ(r.rc, 0) << r.err;
    }
  }
  static void TearDownTestSuite() { tmp_.reset(); }
  static std::string data(const std::string& seed = "0") { return tmp_->path() + "/data" + seed; }
  // `unislam run` on the seed-0 data into `out` with the cheap options and `extra`.
  static ToolRun run(const std::string& out, const std::string& extra = "") {
    return run_unislam("run --data " + data() + " --out " + out + kCheap + extra);
  }
  static inline std::unique_ptr<TempDir> tmp_;
};

TEST_F(RunDir, ANonEmptyOutHoldingARunIsRefused) {
  TempDir dir;
  const std::string out = dir.file("run");
  ASSERT_EQ(run(out).rc, 0);
  const std::string traj = read_text_file(out + "/traj.txt");
  ASSERT_FALSE(traj.empty());
  const ToolRun again = run(out);
  EXPECT_EQ(again.rc, 1);
  EXPECT_TRUE(Contains(again.err, "unislam: error: " + out +
                                      ": the folder already holds a run (with a checkpoint): pass --resume to "
                                      "continue it, --overwrite to clear it first, or choose another --out\n"));
  EXPECT_EQ(read_text_file(out + "/traj.txt"), traj);  // nothing touched
  // A run killed before its first checkpoint leaves config.resolved.yaml alone.
  fs::remove_all(out + "/checkpoint");
  const ToolRun no_ckpt = run(out);
  EXPECT_EQ(no_ckpt.rc, 1);
  EXPECT_TRUE(Contains(no_ckpt.err, out + ": the folder already holds a run (with no checkpoint): pass --resume"));
}

TEST_F(RunDir, AFolderHoldingNoRunIsNeverCleared) {
  TempDir dir;
  const std::string out = dir.file("mine");
  fs::create_directories(out);
  std::ofstream(out + "/notes.txt") << "keep me\n";
  const std::string expected = "unislam: error: " + out +
                               ": the folder is not empty and holds no unislam run (no config.resolved.yaml or "
                               "checkpoint/ in it): choose an empty or new --out\n";
  for (const char* flag : {"", "--overwrite", "--resume"}) {
    const ToolRun r = run(out, flag);
    EXPECT_EQ(r.rc, 1) << flag;
    EXPECT_TRUE(Contains(r.err, expected)) << flag;
    EXPECT_EQ(read_text_file(out + "/notes.txt"), "keep me\n") << flag;
  }
  std::ofstream(dir.file("file")) << "x";
  const ToolRun file = run(dir.file("file"));
  EXPECT_EQ(file.rc, 1);
  EXPECT_TRUE(Contains(file.err, dir.file("file") + ": the run directory is a file, expected a folder"));
}

TEST_F(RunDir, ResumeRefusesAChangedOptionOrDatasetNamingTheKeys) {
  TempDir dir;
  const std::string out = dir.file("run");
  ASSERT_EQ(run(out).rc, 0);
  const std::string traj = read_text_file(out + "/traj.txt");
  const ToolRun changed = run(out, "--resume --set tracking.iterations=3 --set mapping.every=3");
  EXPECT_EQ(changed.rc, 1);
  const std::string state = out + "/checkpoint/state.json";
  EXPECT_TRUE(Contains(changed.err, "unislam: error: " + state +
                                        ": the checkpoint belongs to a run with other options or data, so --resume "
                                        "would mix two runs: mapping.every: checkpoint 2, now 3; "
                                        "tracking.iterations: checkpoint 2, now 3 (the checkpoint's options are in " +
                                        out + "/config.resolved.yaml; pass --overwrite to start again)\n"));
  // A refused resume leaves the run as it was.
  EXPECT_EQ(read_text_file(out + "/traj.txt"), traj);
  EXPECT_TRUE(Contains(read_text_file(out + "/config.resolved.yaml"), "iterations: 2"));
  // Another dataset: its path and its frames differ.
  const ToolRun other = run_unislam("run --data " + data("1") + " --out " + out + kCheap + "--resume");
  EXPECT_EQ(other.rc, 1);
  EXPECT_TRUE(Contains(other.err, "data.first_frame: checkpoint "));
  EXPECT_TRUE(Contains(other.err, "data.path: checkpoint " + fs::weakly_canonical(data("0")).string() + ", now " +
                                      fs::weakly_canonical(data("1")).string()));
}

// The model-design ablation's fields run end to end (docs/field.md, "Encodings"), and their
// parameter counts keep the layout's relations: with equal table sizes (both 2^10 here) one
// shared grid drops exactly one grid, whichever the geometry encoding (h-h minus shared hash =
// t-h minus shared tri-plane = one hash grid), and h-t and t-h hold the same parts. A checkpoint
// of one kind does not resume as another.
TEST_F(RunDir, EncodingVariantsRunAndKeepTheirParameterCounts) {
  TempDir dir;
  std::map<std::string, int64_t> params;
  for (const auto& [name, extra] : std::vector<std::pair<std::string, std::string>>{
           {"h-h", ""},
           {"h-t", "--set field.appearance_encoding=triplane"},
           {"t-h", "--set field.geometry_encoding=triplane"},
           {"shared-h", "--set field.decoupled=false"},
           {"shared-t", "--set field.decoupled=false --set field.geometry_encoding=triplane "
                        "--set field.appearance_encoding=triplane"}}) {
    const std::string out = dir.file(name);
    const ToolRun r = run(out, extra);
    ASSERT_EQ(r.rc, 0) << name << ": " << r.err;
    EXPECT_FALSE(read_text_file(out + "/traj.txt").empty()) << name;
    const nlohmann::json stats = nlohmann::json::parse(read_text_file(out + "/stats.json"));
    params[name] = stats.at("totals").at("parameter_count").get<int64_t>();
  }
  const int64_t hash_grid = params["h-h"] - params["shared-h"];
  EXPECT_GT(hash_grid, 0);
  EXPECT_EQ(params["t-h"] - params["shared-t"], hash_grid);
  EXPECT_EQ(params["h-t"], params["t-h"]);
  const ToolRun back = run(dir.file("h-t"), "--resume");
  EXPECT_EQ(back.rc, 1);
  EXPECT_TRUE(Contains(back.err, "field.appearance_encoding: checkpoint triplane, now hash")) << back.err;
  const ToolRun bad = run(dir.file("bad"), "--set field.geometry_encoding=planes");
  EXPECT_EQ(bad.rc, 1);
  EXPECT_TRUE(Contains(bad.err, "unislam: error: option 'field.geometry_encoding' must be hash or triplane; got "
                                "'planes'\n")) << bad.err;
}

TEST_F(RunDir, AnUnchangedResumeIsAcceptedAndRewritesTheSameOutputs) {
  TempDir dir;
  const std::string out = dir.file("run");
  ASSERT_EQ(run(out, "--set mesh.write=false").rc, 0);
  const std::string traj = read_text_file(out + "/traj.txt");
  // A stale mesh.ply (this run writes none) must not survive the resumed run.
  std::ofstream(out + "/mesh.ply") << "stale";
  // The thread count and the checkpoint interval are not in the fingerprint (that threads cannot
  // change a result is tests/integration/test_threads.cpp's; this run resumes a finished one).
  const ToolRun r = run(out, "--set mesh.write=false --resume --threads 1 --set system.checkpoint_every=3");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "resuming " + out + " at frame 4"));
  EXPECT_EQ(read_text_file(out + "/traj.txt"), traj);
  EXPECT_FALSE(fs::exists(out + "/mesh.ply"));
  EXPECT_TRUE(fs::exists(out + "/stats.json"));
}

// Every checkpoint file carries a checksum (the field file in its header, the keyframes file and
// state.json in state.json): one byte changed on disk in any of them and --resume refuses, naming
// the file, with exit 1; the intact copy resumes.
TEST_F(RunDir, ResumeRefusesADamagedCheckpointFileNamingIt) {
  TempDir dir;
  const std::string good = dir.file("good");
  ASSERT_EQ(run(good, "--set mesh.write=false").rc, 0);
  const std::string ckpt = good + "/checkpoint/";
  for (const std::string& name : {std::string("field_000004.bin"), std::string("keyframes_000004.bin"),
                                  std::string("state.json")}) {
    const std::string out = dir.file("damaged-" + name);
    fs::copy(good, out, fs::copy_options::recursive);
    const std::string path = out + "/checkpoint/" + name;
    std::string bytes = read_text_file(path);
    ASSERT_GT(bytes.size(), 200u) << name;
    if (name == "state.json") {
      // A value changed, the file still valid JSON with every key: only the checksum can tell.
      const size_t at = bytes.find("\"last_uncertainty\": ");
      ASSERT_NE(at, std::string::npos);
      const size_t digit = bytes.find_first_of("0123456789", at + 20);
      bytes[digit] = bytes[digit] == '7' ? '8' : '7';
    } else {
      bytes[bytes.size() - 17] ^= 0x10;  // inside the payload
    }
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    const ToolRun r = run(out, "--set mesh.write=false --resume");
    EXPECT_EQ(r.rc, 1) << name << ": " << r.err;
    EXPECT_TRUE(Contains(r.err, "unislam: error: " + path + ": ")) << name << ": " << r.err;
    EXPECT_TRUE(Contains(r.err, "checksum mismatch")) << name << ": " << r.err;
  }
  const ToolRun intact = run(good, "--set mesh.write=false --resume");
  EXPECT_EQ(intact.rc, 0) << intact.err;
}

TEST_F(RunDir, ResumeWithoutACheckpointStartsFromTheFirstFrame) {
  TempDir dir;
  const std::string out = dir.file("run");
  ASSERT_EQ(run(out, "--set system.render_every=1").rc, 0);
  const std::string traj = read_text_file(out + "/traj.txt");
  // As a run killed before its first checkpoint leaves it, with renders of other options.
  fs::remove_all(out + "/checkpoint");
  fs::remove(out + "/traj.txt");
  ASSERT_TRUE(fs::exists(out + "/renders/color/frame000003.png"));
  const ToolRun r = run(out, "--resume");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, out + " holds no checkpoint to resume: starting from the first frame (its files are "
                                    "removed)"));
  EXPECT_FALSE(fs::exists(out + "/renders"));
  EXPECT_EQ(read_text_file(out + "/traj.txt"), traj);  // render_every does not change the poses
  // A folder that does not exist yet: the same notice.
  const ToolRun fresh = run(dir.file("new"), "--resume");
  ASSERT_EQ(fresh.rc, 0) << fresh.err;
  EXPECT_TRUE(Contains(fresh.err, dir.file("new") + " holds no checkpoint to resume: starting from the first frame"));
  EXPECT_EQ(read_text_file(dir.file("new/traj.txt")), traj);
}

TEST_F(RunDir, OverwriteClearsEveryStaleFile) {
  TempDir dir;
  const std::string out = dir.file("run");
  ASSERT_EQ(run(out, "--set system.render_every=1").rc, 0);
  ASSERT_TRUE(fs::exists(out + "/renders/color/frame000000.png"));
  // An earlier run's mesh (these cheap runs may reconstruct none) and its evaluation.
  std::ofstream(out + "/mesh.ply") << "ply";
  fs::create_directories(out + "/metrics");
  std::ofstream(out + "/metrics/traj.json") << "{}";
  const ToolRun r = run(out, "--overwrite --set mesh.write=false");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "clearing " + out + " (--overwrite)"));
  EXPECT_FALSE(fs::exists(out + "/renders"));
  EXPECT_FALSE(fs::exists(out + "/mesh.ply"));
  EXPECT_FALSE(fs::exists(out + "/metrics"));
  EXPECT_TRUE(fs::exists(out + "/traj.txt"));
  EXPECT_TRUE(fs::exists(out + "/checkpoint/state.json"));
}

TEST_F(RunDir, ACheckpointPastTheRunsLastFrameIsRefused) {
  TempDir dir;
  const std::string out = dir.file("run");
  ASSERT_EQ(run(out).rc, 0);
  const ToolRun r = run(out, "--resume --frames 2");
  EXPECT_EQ(r.rc, 1);
  EXPECT_TRUE(Contains(r.err, "unislam: error: " + out +
                                  "/checkpoint/state.json: the checkpoint is at frame 4, past the 2 frames of this "
                                  "run (--frames, system.max_frames)\n"));
}

// system.max_frames is not in the fingerprint: a finished run extended with more frames ends
// exactly as a run over all of them.
TEST_F(RunDir, AFinishedRunCanBeExtended) {
  TempDir dir;
  ASSERT_EQ(run(dir.file("all")).rc, 0);
  ASSERT_EQ(run(dir.file("part"), "--frames 2").rc, 0);
  const ToolRun r = run(dir.file("part"), "--resume");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "resuming " + dir.file("part") + " at frame 2"));
  EXPECT_EQ(read_text_file(dir.file("part/traj.txt")), read_text_file(dir.file("all/traj.txt")));
}

// A checkpoint written before fingerprints (version 3) cannot be checked: it resumes, saying so.
TEST_F(RunDir, ACheckpointWithoutFingerprintResumesWithAWarning) {
  TempDir dir;
  const std::string out = dir.file("run");
  ASSERT_EQ(run(out).rc, 0);
  const std::string state = out + "/checkpoint/state.json";
  auto j = nlohmann::json::parse(read_text_file(state));
  j["version"] = 3;  // as a version-3 file: no fingerprint, no checksums
  j.erase("fingerprint");
  j.erase("keyframes_sha256");
  j.erase("state_sha256");
  std::ofstream(state) << j.dump(1);
  const ToolRun r = run(out, "--resume --set tracking.iterations=3");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, state + ": checkpoint version 3 has no checksums for state.json and the keyframes "
                                      "file; resuming without checking them"));
  EXPECT_TRUE(Contains(r.err, state + ": checkpoint version 3 has no fingerprint; resuming without checking that "
                                      "the options and data are the same"));
}

TEST_F(RunDir, BadRunArgumentsAreRefused) {
  TempDir dir;
  const ToolRun both = run(dir.file("a"), "--resume --overwrite");
  EXPECT_EQ(both.rc, 2);  // a usage error (CLI11)
  EXPECT_TRUE(Contains(both.err, "--resume excludes --overwrite"));
  const ToolRun frames = run(dir.file("b"), "--frames -1");
  EXPECT_EQ(frames.rc, 2);  // a usage error: a bad option value
  EXPECT_TRUE(Contains(frames.err, "unislam: error: --frames must be >= 0 (0 = all frames), got -1\n"));
  const ToolRun threads = run(dir.file("c"), "--threads -2");
  EXPECT_EQ(threads.rc, 2);
  EXPECT_TRUE(Contains(threads.err, "unislam: error: --threads must be >= 0 (0 = all cores), got -2\n"));
  for (const char* sub : {"a", "b", "c"}) EXPECT_FALSE(fs::exists(dir.file(sub))) << sub;
}

// Each bad value stops the demo before anything is made, with a message naming the option: a
// usage error (exit 2), except a preset or config key the SLAM options refuse (bad input, exit 1,
// as for `unislam run`).
TEST(DemoArgs, BadValuesAreRejectedBeforeAnyWork) {
  TempDir dir;
  const std::string out = dir.file("demo");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--render-every 0",
       "--render-every must be >= 1 (the demo scores the renders of every k-th frame), got 0"},
      {"--render-every -3",
       "--render-every must be >= 1 (the demo scores the renders of every k-th frame), got -3"},
      {"--frames 0", "--frames must be >= 2, got 0"},
      {"--frames -5", "--frames must be >= 2, got -5"},
      {"--size 320x", "--size: expected WxH with both >= 32, got '320x'"},
      {"--size 16x240", "--size: expected WxH with both >= 32, got '16x240'"},
      {"--size 64x48x2", "--size: expected WxH with both >= 32, got '64x48x2'"},
      {"--depth-views 0", "--depth-views must be > 0 (or negative for the protocol's count), got 0"},
      {"--scene nowhere", "--scene/--frames/--size: unknown scene 'nowhere' (expected one of: "},
      {"--preset quick", "unknown preset 'quick' (expected paper, fast)"},
      {"--set tracking.iteration=3", "--set: unknown config key 'tracking.iteration'"},
  };
  for (const auto& [args, message] : cases) {
    const ToolRun r = run_unislam("demo --out " + out + " " + args);
    EXPECT_EQ(r.rc, args.rfind("--preset", 0) == 0 || args.rfind("--set", 0) == 0 ? 1 : 2) << args;
    EXPECT_TRUE(Contains(r.err, "unislam: error: " + message)) << args;
    EXPECT_FALSE(fs::exists(out)) << args << ": work was done";
  }
}

// The demo writes only into a new or empty folder or one an earlier demo wrote (its data cache is
// reused): a folder holding anything else is refused before any work, --overwrite or not.
TEST(DemoArgs, AFolderHoldingNoDemoIsRefused) {
  TempDir dir;
  const std::string out = dir.file("mine");
  fs::create_directories(out + "/results");
  std::ofstream(out + "/traj.txt") << "mine\n";
  for (const char* flag : {"", " --overwrite"}) {
    const ToolRun r = run_unislam("demo --frames 2 --size 32x32 --out " + out + flag);
    EXPECT_EQ(r.rc, 1) << flag;
    EXPECT_EQ(r.err, "unislam: error: " + out + ": the folder is not empty and holds no earlier demo (no report.md, "
                     "report.html, data, runs, eval.log in it): choose an empty or new --out (--overwrite empties "
                     "only a folder that holds an earlier demo)\n")
        << flag;
    EXPECT_EQ(read_text_file(out + "/traj.txt"), "mine\n");
    EXPECT_TRUE(fs::exists(out + "/results"));
    EXPECT_FALSE(fs::exists(out + "/data")) << flag;
  }
}

TEST_F(RunDir, RunLogHoldsTheStderrLinesAndAResumeAppends) {
  TempDir dir;
  const std::string out = dir.file("run");
  const ToolRun first = run(out, "--frames 2");
  ASSERT_EQ(first.rc, 0) << first.err;
  EXPECT_TRUE(Contains(first.err, "[info] unislam " UNISLAM_VERSION " ("));
  const std::string log1 = read_text_file(out + "/run.log");
  EXPECT_EQ(test::strip_log_timestamps(log1), first.err);
  // --resume appends what the continued run logs.
  const ToolRun second = run(out, "--resume");
  ASSERT_EQ(second.rc, 0) << second.err;
  EXPECT_TRUE(Contains(second.err, "resuming " + out + " at frame 2"));
  const std::string log2 = read_text_file(out + "/run.log");
  ASSERT_EQ(log2.substr(0, log1.size()), log1);
  EXPECT_EQ(test::strip_log_timestamps(log2.substr(log1.size())), second.err);
  // A resume refused after the log opened leaves its reason there (the tool prints it itself).
  const ToolRun refused = run(out, "--resume --frames 1");
  EXPECT_EQ(refused.rc, 1);
  const std::string log3 = read_text_file(out + "/run.log");
  EXPECT_TRUE(Contains(test::strip_log_timestamps(log3.substr(log2.size())),
                       "[error] the run failed: " + out + "/checkpoint/state.json: the checkpoint is at frame 4"));
  // --overwrite starts the log afresh.
  const ToolRun third = run(out, "--overwrite");
  ASSERT_EQ(third.rc, 0) << third.err;
  EXPECT_EQ(test::strip_log_timestamps(read_text_file(out + "/run.log")), third.err);
}

// traj_kitti.txt is traj.txt without its last row: line by line, the first 12 of the 16 numbers
// as written (what evo's KITTI reader takes: the top 3x4 of the camera-to-world matrix).
TEST_F(RunDir, TrajKittiIsTheTopThreeRowsOfTrajTxt) {
  TempDir dir;
  const std::string out = dir.file("run");
  ASSERT_EQ(run(out, "--set mesh.write=false").rc, 0);
  std::istringstream replica(read_text_file(out + "/traj.txt")), kitti(read_text_file(out + "/traj_kitti.txt"));
  std::string r, k;
  int lines = 0;
  while (std::getline(replica, r)) {
    ASSERT_TRUE(std::getline(kitti, k)) << "traj_kitti.txt ends at line " << lines + 1;
    std::istringstream rs(r);
    std::string tok, top;
    for (int i = 0; i < 16 && rs >> tok; ++i)
      if (i < 12) top += (i ? " " : "") + tok;
    EXPECT_EQ(k, top) << "line " << lines + 1;
    ++lines;
  }
  EXPECT_EQ(lines, 4);
  EXPECT_FALSE(std::getline(kitti, k)) << "traj_kitti.txt has more lines than traj.txt";
}

// The first "model name" of /proc/cpuinfo, read here on its own.
std::string cpuinfo_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  const std::regex model(R"(^model name\s*:\s*(.*\S)\s*$)");
  std::smatch m;
  while (std::getline(in, line))
    if (std::regex_match(line, m, model)) return m[1];
  return "unknown";
}

TEST_F(RunDir, StatsJsonRecordsTheBuildAndTheCpu) {
  TempDir dir;
  const std::string out = dir.file("run");
  ASSERT_EQ(run(out, "--set mesh.write=false").rc, 0);
  const auto j = nlohmann::json::parse(read_text_file(out + "/stats.json"), nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["version"], UNISLAM_VERSION);
  ASSERT_TRUE(j.contains("provenance")) << j.dump();
  const auto& p = j["provenance"];
  EXPECT_EQ(p["cpu_model"], cpuinfo_model());
  EXPECT_EQ(p["build_type"], UNISLAM_TEST_BUILD_TYPE);
  EXPECT_TRUE(std::regex_match(p["compiler"].get<std::string>(), std::regex(R"((GNU|Clang|AppleClang) \d+\.\d+.*)")))
      << p["compiler"];
  const std::string flags = p["cxx_flags"];
  EXPECT_EQ(p["native"].get<bool>(), flags.find("-march=native") != std::string::npos) << flags;
#if defined(__AVX512F__)  // this test has the project's flags too
  EXPECT_TRUE(p["avx512"].get<bool>());
#else
  EXPECT_FALSE(p["avx512"].get<bool>());
#endif
  // `git describe --always --dirty`: [tag-N-g]HASH[-dirty], HASH a prefix of HEAD's.
  std::string commit = p["git_commit"];
  const char* src = std::getenv("UNISLAM_SOURCE_DIR");
  ASSERT_NE(src, nullptr);
  const ToolRun head = test::run_command("git", std::string("-C '") + src + "' rev-parse HEAD");
  if (head.rc != 0) {
    EXPECT_EQ(commit, "unknown");
    return;
  }
  if (commit.size() > 6 && commit.substr(commit.size() - 6) == "-dirty") commit.resize(commit.size() - 6);
  if (const size_t g = commit.rfind("-g"); g != std::string::npos) commit = commit.substr(g + 2);
  EXPECT_TRUE(std::regex_match(commit, std::regex("[0-9a-f]{7,40}"))) << commit;
  EXPECT_EQ(head.out.substr(0, commit.size()), commit) << "built from " << p["git_commit"] << ", HEAD " << head.out;
}

}  // namespace
}  // namespace unislam
