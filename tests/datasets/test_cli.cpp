// `unislam dataset info --json` on generated fixtures: the built binary's JSON against what the
// fixtures hold, and exit code 1 with a message naming the file on bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "tests/datasets/fixtures.h"
#include "tests/support/run_tool.h"

#ifndef UNISLAM_BIN
#error "UNISLAM_BIN must name the unislam executable"
#endif

namespace unislam {
namespace {
using test::Contains;
using test::run_unislam;
using test::TempDir;
using test::ToolRun;

TEST(DatasetsCli, InfoJsonOnReplicaWithInvalidPose) {
  TempDir dir;
  test::write_replica(dir.path(), 4, 32, 24);
  test::write_text(dir.file("cam.json"), test::cam_json(32, 24, 30, 29, 15.5, 11.5, 1000.0));
  auto poses = test::make_poses(4, 1);
  poses[3].matrix().setConstant(-std::numeric_limits<double>::infinity());
  test::write_replica_traj(dir.file("traj.txt"), poses);
  const ToolRun r = run_unislam("dataset info --json --data " + dir.path());
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["type"], "replica");
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["width"], 32);
  EXPECT_EQ(j["height"], 24);
  EXPECT_EQ(j["intrinsics"]["fy"], 29.0);
  EXPECT_EQ(j["depth_scale"], 1000.0);
  EXPECT_EQ(j["invalid_poses"], 1);
  EXPECT_EQ(j["missing_files"].size(), 0u);
  // First and last *valid* poses: frames 0 and 2.
  EXPECT_EQ(j["first_pose"]["frame"], 0);
  EXPECT_EQ(j["last_pose"]["frame"], 2);
  const Vec3d t = poses[2].translation();
  EXPECT_NEAR(j["last_pose"]["t"][0].get<double>(), t.x(), 1e-9);
  EXPECT_NEAR(j["last_pose"]["t"][2].get<double>(), t.z(), 1e-9);
  // The human table names the same things.
  const ToolRun table = run_unislam("dataset info --data " + dir.path());
  ASSERT_EQ(table.rc, 0) << table.err;
  EXPECT_TRUE(Contains(table.out, "invalid poses        1"));
  EXPECT_TRUE(Contains(table.out, "replica"));
}

TEST(DatasetsCli, InfoJsonOnTumCountsDrops) {
  TempDir dir("rgbd_dataset_freiburg3_cli");
  std::filesystem::create_directories(dir.file("rgb"));
  std::filesystem::create_directories(dir.file("depth"));
  // Three frames; the middle RGB frame has no depth within 0.08 s.
  test::write_text(dir.file("rgb.txt"), "1.00 rgb/a.png\n1.50 rgb/b.png\n2.00 rgb/c.png\n");
  test::write_text(dir.file("depth.txt"), "1.01 depth/a.png\n2.02 depth/c.png\n");
  test::write_text(dir.file("groundtruth.txt"), "0.99 0 0 0 0 0 0 1\n1.5 1 0 0 0 0 0 1\n2.01 2 0 0 0 0 0 1\n");
  for (const char* n : {"a", "b", "c"}) {
    ASSERT_TRUE(write_rgb8(dir.file(std::string("rgb/") + n + ".png"), test::uniform_rgb(640, 480, 0)).ok());
    if (std::string(n) != "b") {
      ASSERT_TRUE(write_u16(dir.file(std::string("depth/") + n + ".png"), ImageU16(640, 480, 1, 5000)).ok());
    }
  }
  const ToolRun r = run_unislam("dataset info --json --data " + dir.path());
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["type"], "tum");
  EXPECT_EQ(j["frames"], 2);
  EXPECT_EQ(j["dropped_frames"], 1);
  EXPECT_EQ(j["dropped_no_depth"], 1);
  EXPECT_EQ(j["intrinsics"]["fx"], 535.4);  // fr3 from the folder name
  EXPECT_EQ(j["depth_scale"], 5000.0);
  // Ground truth relative to the first frame: the last is 2 m along x.
  EXPECT_NEAR(j["last_pose"]["t"][0].get<double>(), 2.0, 1e-9);
  EXPECT_NEAR(j["first_pose"]["t"][0].get<double>(), 0.0, 1e-9);
}

TEST(DatasetsCli, InfoOnScanNetAndSynthetic) {
  TempDir scannet("scene0000_00"), synth;
  test::write_scannet(scannet.path(), 4, 2);
  ToolRun r = run_unislam("dataset info --json --check-all --data " + scannet.path());
  ASSERT_EQ(r.rc, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["type"], "scannet");
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["frames_read"], 4);
  EXPECT_EQ(j["width"], test::kDw);
  EXPECT_EQ(j["intrinsics"]["fx"], 28.5);
  EXPECT_EQ(j["depth_scale"], 1000.0);
  EXPECT_EQ(j["invalid_poses"], 1);
  EXPECT_EQ(j["last_pose"]["frame"], 3);

  test::write_replica(synth.path(), 2, 32, 24);
  test::write_text(synth.file("cam.json"), test::cam_json(32, 24, 30, 30, 15.5, 11.5, 5000.0));
  test::write_text(synth.file("mesh.ply"), "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n");
  r = run_unislam("dataset info --json --data " + synth.path());
  ASSERT_EQ(r.rc, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["type"], "synthetic");
  EXPECT_EQ(j["mesh"], synth.file("mesh.ply"));
  EXPECT_FALSE(j.contains("bounds"));
  EXPECT_EQ(j["depth_scale"], 5000.0);
  // --dataset forces the type: the same folder read as plain Replica.
  r = run_unislam("dataset info --json --dataset replica --data " + synth.path());
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["type"], "replica");
}

TEST(DatasetsCli, InfoReportsMissingFilesAndExitsOne) {
  TempDir dir;
  test::write_replica(dir.path(), 3, 32, 24);
  test::write_text(dir.file("cam.json"), test::cam_json(32, 24, 30, 30, 15.5, 11.5, 1000.0));
  std::filesystem::remove(dir.file("results/frame000001.jpg"));
  const ToolRun r = run_unislam("dataset info --json --data " + dir.path());
  EXPECT_EQ(r.rc, 1);
  EXPECT_TRUE(Contains(r.err, "frame000001.jpg"));
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["missing_files"].size(), 1u);
  EXPECT_TRUE(Contains(j["missing_files"][0].get<std::string>(), "frame000001.jpg"));
}

// Every listed file's size is checked whatever the dataset's size: a zero-byte colour JPEG is
// an error (it used to pass as "0 errors" when it was not the first or last frame).
TEST(DatasetsCli, InfoReportsEmptyFilesAndExitsOne) {
  TempDir dir;
  test::write_replica(dir.path(), 3, 32, 24);
  test::write_text(dir.file("cam.json"), test::cam_json(32, 24, 30, 30, 15.5, 11.5, 1000.0));
  const std::string empty = dir.file("results/frame000001.jpg");
  test::write_text(empty, "");
  const ToolRun r = run_unislam("dataset info --json --data " + dir.path());
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err, "unislam: error: " + empty + ": empty file (expected an image; 1 empty file(s) in all)\n");
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["empty_files"], nlohmann::json::array({empty}));
  EXPECT_EQ(j["frames_read"], 3);  // a small dataset: every frame decoded
  ASSERT_EQ(j["frame_errors"].size(), 1u);
  EXPECT_TRUE(Contains(j["frame_errors"][0].get<std::string>(), empty + ": empty file"));
  const ToolRun table = run_unislam("dataset info --data " + dir.path());
  EXPECT_EQ(table.rc, 1);
  EXPECT_TRUE(Contains(table.out, "empty files          1\n"));
  EXPECT_TRUE(Contains(table.out, "frames read          3 (all), 1 errors\n"));
}

// Up to 300 frames every frame is decoded by default; beyond, the first and last, unless
// --check-all. A corrupt (non-empty) middle frame shows which.
TEST(DatasetsCli, InfoDecodesSmallDatasetsFullyAndLargeOnesWithCheckAll) {
  TempDir small, large;
  for (auto [d, n] : {std::pair<const TempDir*, int>{&small, 300}, {&large, 301}}) {
    test::write_replica(d->path(), n, 8, 6);
    test::write_text(d->file("cam.json"), test::cam_json(8, 6, 8, 8, 3.5, 2.5, 1000.0));
    test::write_text(d->file("results/depth000150.png"), "not a PNG");
  }
  ToolRun r = run_unislam("dataset info --json --data " + small.path());
  EXPECT_EQ(r.rc, 1);
  EXPECT_TRUE(Contains(r.err, small.file("results/depth000150.png")));
  EXPECT_EQ(nlohmann::json::parse(r.out)["frames_read"], 300);
  r = run_unislam("dataset info --json --data " + large.path());
  EXPECT_EQ(r.rc, 0) << r.err;  // only frames 0 and 300 decoded
  EXPECT_EQ(nlohmann::json::parse(r.out)["frames_read"], 2);
  const ToolRun table = run_unislam("dataset info --data " + large.path());
  EXPECT_TRUE(Contains(table.out, "frames read          2 (the first and last; --check-all reads all 301), 0 errors\n"));
  r = run_unislam("dataset info --json --check-all --data " + large.path());
  EXPECT_EQ(r.rc, 1);
  EXPECT_TRUE(Contains(r.err, large.file("results/depth000150.png")));
  EXPECT_EQ(nlohmann::json::parse(r.out)["frames_read"], 301);
}

// Inputs that used to be misread are exit 1 with the loader's message: a TUM folder whose name
// says no sequence (no cam.json), and a column-major traj.txt.
TEST(DatasetsCli, UnknownTumSequenceAndColumnMajorPosesExitOne) {
  TempDir tum("my_recording");
  test::write_text(tum.file("rgb.txt"), "1.0 rgb/a.png\n");
  test::write_text(tum.file("depth.txt"), "1.0 depth/a.png\n");
  ToolRun r = run_unislam("dataset info --data " + tum.path());
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err, "unislam: error: " + tum.path() +
                       ": the folder name says none of freiburg1, freiburg2, freiburg3 (or fr1, fr2, fr3), so the TUM "
                       "calibration is unknown; expected a cam.json beside rgb.txt (width, height, fx, fy, cx, cy) or "
                       "explicit intrinsics\n");
  TempDir replica;
  test::write_replica(replica.path(), 2, 32, 24);
  test::write_text(replica.file("cam.json"), test::cam_json(32, 24, 30, 30, 15.5, 11.5, 1000.0));
  test::write_text(replica.file("traj.txt"), "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n1 0 0 0 0 1 0 0 0 0 1 0 0.5 0 0 1\n");
  r = run_unislam("dataset info --data " + replica.path());
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err, "unislam: error: " + replica.file("traj.txt") +
                       ":2: the last row is '0.5 0 0 1', expected '0 0 0 1' (a row-major camera-to-world matrix; is "
                       "the file column-major?) (replica format)\n");
}

TEST(DatasetsCli, BadInputExitsOneNamingTheFolder) {
  TempDir scratch;
  const std::string missing = scratch.file("nope");
  const ToolRun r = run_unislam("dataset info --data " + missing);
  EXPECT_EQ(r.rc, 1);
  EXPECT_TRUE(Contains(r.err, missing));
  EXPECT_TRUE(r.out.empty());
  EXPECT_EQ(run_unislam("dataset info").rc, 2);  // --data is required
}

// `unislam synth`: the sensor variant's options are listed, checked and warned about.
// A TUM-style folder named without "freiburg" (docs/own-data.md): colour and depth PNGs of the
// coded fixture, rgb.txt / depth.txt, no cam.json.
void write_own_folder(const std::string& root, int w, int h) {
  std::filesystem::create_directories(root + "/rgb");
  std::filesystem::create_directories(root + "/depth");
  std::string rgb, depth;
  for (int i = 0; i < 3; ++i) {
    const std::string name = std::to_string(i) + ".png", t = std::to_string(i / 30.0);
    ASSERT_TRUE(write_rgb8(root + "/rgb/" + name, test::uniform_rgb(w, h, i)).ok());
    ASSERT_TRUE(write_u16(root + "/depth/" + name, test::coded_depth(w, h, i)).ok());
    rgb += t + " rgb/" + name + "\n";
    depth += t + " depth/" + name + "\n";
  }
  test::write_text(root + "/rgb.txt", rgb);
  test::write_text(root + "/depth.txt", depth);
}

TEST(DatasetsCli, InitWritesCamJsonAndRefusesToOverwrite) {
  TempDir dir("my_recording");
  write_own_folder(dir.path(), 32, 24);
  const std::string init = "dataset init --data " + dir.path() + " --fx 30 --fy 31 --cx 15.5 --cy 11.5 --depth-scale 1000";
  ToolRun r = run_unislam(init + " --k1 0.05 --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["cam_json"], dir.file("cam.json"));
  EXPECT_EQ(j["camera"]["width"], 32);
  EXPECT_EQ(j["camera"]["k1"], 0.05);
  EXPECT_EQ(j["frames"], 3);
  r = run_unislam(init);
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err, "unislam: error: " + dir.file("cam.json") + ": already exists (pass --force to overwrite it)\n");
  EXPECT_EQ(run_unislam(init + " --force").rc, 0);
  // A required value missing is a usage error; a bad one, bad input.
  EXPECT_EQ(run_unislam("dataset init --data " + dir.path() + " --fx 30 --fy 31 --cx 15.5 --cy 11.5").rc, 2);
  r = run_unislam("dataset init --data " + dir.path() + " --fx 30 --fy -3 --cx 15.5 --cy 11.5 --depth-scale 1000 --force");
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err, "unislam: error: option --fy: expected a positive finite number, got -3\n");
  // dataset info sees the folder through cam.json: type tum, its intrinsics and depth scale.
  r = run_unislam("dataset info --json --data " + dir.path());
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto info = nlohmann::json::parse(r.out);
  EXPECT_EQ(info["type"], "tum");
  EXPECT_EQ(info["intrinsics_source"], dir.file("cam.json"));
  EXPECT_EQ(info["intrinsics"]["fy"], 31.0);
  EXPECT_EQ(info["depth_scale"], 1000.0);
}

TEST(DatasetsCli, InfoAppliesDatasetKeysFromSetAndConfig) {
  TempDir dir("my_recording");
  write_own_folder(dir.path(), 32, 24);
  test::write_text(dir.file("cam.json"),
                   "{\"width\": 32, \"height\": 24, \"fx\": 30, \"fy\": 30, \"cx\": 15.5, \"cy\": 11.5, "
                   "\"k1\": 0.1, \"depth_scale\": 1000}\n");
  test::write_text(dir.file("run.yaml"), "tracking:\n  iterations: 3\ndataset:\n  stride: 2\n");
  ToolRun r = run_unislam("dataset info --json --data " + dir.path() + " --config " + dir.file("run.yaml") +
                          " --set dataset.undistort=true --set dataset.resize_width=16 --set dataset.resize_height=12"
                          " --set dataset.crop_edge=1 --set dataset.depth_scale=2000");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 2);  // 0 and 2 of 3
  EXPECT_EQ(j["strided_frames"], 1);
  EXPECT_EQ(j["native_intrinsics"]["k1"], 0.1);
  EXPECT_EQ(j["intrinsics"]["k1"], 0.0);  // undistorted
  EXPECT_EQ(j["width"], 14);               // 16 - 2 x 1
  EXPECT_EQ(j["intrinsics"]["fx"], 15.0);
  EXPECT_EQ(j["intrinsics"]["cx"], (15.5 + 0.5) / 2 - 0.5 - 1);
  EXPECT_EQ(j["depth_scale"], 2000.0);
  r = run_unislam("dataset info --data " + dir.path() + " --set tracking.iterations=3");
  EXPECT_EQ(r.rc, 2);  // a usage error: a bad option value
  EXPECT_EQ(r.err, "unislam: error: --set tracking.iterations=3: dataset info takes dataset.* keys only (e.g. --set "
                   "dataset.stride=2)\n");
  r = run_unislam("dataset info --data " + dir.path() + " --set dataset.stride=-1");
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err, "unislam: error: --set: key 'dataset.stride' expected an integer >= 1 (1 = every frame), got '-1'\n");
  // run reads the same keys: a typo stops it before any work.
  r = run_unislam("run --data " + dir.path() + " --out " + dir.file("run") + " --set dataset.strde=2");
  EXPECT_EQ(r.rc, 1);
  EXPECT_TRUE(Contains(r.err, "--set: unknown key 'dataset.strde' (expected one of dataset.width,")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("run")));
}

TEST(DatasetsCli, OwnFolderBadCamJsonOrDepthSizeExitsOneNamingFileAndKey) {
  TempDir dir("my_recording");
  write_own_folder(dir.path(), 32, 24);
  test::write_text(dir.file("cam.json"), "{\"width\": 32, \"height\": 24, \"fx\": 30, \"fy\": 30, \"cx\": 15.5}\n");
  ToolRun r = run_unislam("--log-level warning dataset info --data " + dir.path());
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err, "unislam: error: " + dir.file("cam.json") + ": missing key 'cy' (expected a number)\n");
  test::write_text(dir.file("cam.json"),
                   "{\"width\": 32, \"height\": 24, \"fx\": 30, \"fy\": 1e999, \"cx\": 15.5, \"cy\": 11.5}\n");
  r = run_unislam("--log-level warning dataset info --data " + dir.path());
  EXPECT_EQ(r.rc, 1);
  EXPECT_TRUE(Contains(r.err, dir.file("cam.json") + ": key 'fy': number out of range (expected a finite number)"))
      << r.err;
  test::write_text(dir.file("cam.json"), test::cam_json(40, 24, 30, 30, 15.5, 11.5, 1000));
  r = run_unislam("--log-level warning dataset info --data " + dir.path());
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err, "unislam: error: " + dir.file("depth/0.png") + ": depth image is 32x24, expected 40x24 (width "
                   "and height of " + dir.file("cam.json") + ")\n");
}

TEST(SynthCli, SensorVariantOptions) {
  const ToolRun help = run_unislam("synth --help");
  ASSERT_EQ(help.rc, 0);
  for (const char* o : {"--dark-fraction", "--glossy-fraction", "--max-range", "--max-incidence", "--opening",
                        "--edge-shift", "--edge-jump", "--flying-prob", "--mover", "--mover-start", "--mover-duration",
                        "--mover-speed", "--exposure-drift", "--wb-drift", "--color-offset-ms"})
    EXPECT_NE(help.out.find(o), std::string::npos) << o;
  TempDir dir;
  ToolRun r = run_unislam("synth --out " + dir.path() + " --variant bogus");
  EXPECT_EQ(r.rc, 2);  // a usage error: a bad option value
  EXPECT_EQ(r.err, "unislam: error: synth: --variant 'bogus': expected clean, degraded or sensor\n");
  r = run_unislam("synth --out " + dir.path() + " --variant sensor --max-range 0");
  EXPECT_EQ(r.rc, 2);  // a usage error: a bad option value
  EXPECT_EQ(r.err, "unislam: error: synth: sensor: max_range_m must be in (0.1, 20] m\n");
  r = run_unislam("synth --out " + dir.path() + " --frames 2 --size 32x24 --variant degraded --max-range 3");
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.err.find("synth: --max-range has no effect on the degraded variant"), std::string::npos) << r.err;
}

// synth writes only into a new or empty folder, or replaces a sequence of its own with
// --overwrite (its files removed first, so no frame or pose of the old one is left); a folder
// holding anything else is never written into or cleared.
TEST(SynthCli, OutHoldingAnotherSequenceIsRefusedUnlessOverwrite) {
  TempDir dir;
  const std::string out = dir.file("seq");
  ToolRun r = run_unislam("--log-level warning synth --frames 6 --size 32x24 --no-unseen --out " + out);
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string traj6 = test::read_text_file(out + "/traj.txt");
  const std::string synth6 = test::read_text_file(out + "/synth.json");
  r = run_unislam("--log-level warning synth --frames 3 --size 32x24 --no-unseen --out " + out);
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err, "unislam: error: " + out + ": the folder already holds a synthetic sequence (synth.json): pass "
                   "--overwrite to replace it, or choose another --out\n");
  EXPECT_EQ(test::read_text_file(out + "/traj.txt"), traj6);
  EXPECT_EQ(test::read_text_file(out + "/synth.json"), synth6);
  EXPECT_TRUE(std::filesystem::exists(out + "/results/frame000005.jpg"));
  // --overwrite: only the new sequence, which `dataset info` reads without complaint.
  r = run_unislam("--log-level warning synth --frames 3 --size 32x24 --no-unseen --overwrite --out " + out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out + "/results/frame000005.jpg"));
  EXPECT_FALSE(std::filesystem::exists(out + "/results/depth000003.png"));
  EXPECT_TRUE(std::filesystem::exists(out + "/results/frame000002.jpg"));
  r = run_unislam("dataset info --json --data " + out);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["frames"], 3);
  // A folder that holds no sequence of synth's: refused, --overwrite or not, and left as it was.
  const std::string other = dir.file("other");
  test::write_text(other + "/notes.txt", "mine");
  for (const char* flag : {"", " --overwrite"}) {
    r = run_unislam("--log-level warning synth --frames 2 --size 32x24 --no-unseen --out " + other + flag);
    EXPECT_EQ(r.rc, 1) << flag;
    EXPECT_EQ(r.err, "unislam: error: " + other + ": the folder is not empty and holds no synthetic sequence (no "
                     "synth.json in it): choose an empty or new --out (--overwrite empties only a folder that holds "
                     "a synthetic sequence)\n")
        << flag;
    EXPECT_EQ(test::read_text_file(other + "/notes.txt"), "mine");
    EXPECT_FALSE(std::filesystem::exists(other + "/traj.txt")) << flag;
  }
  // A file is no folder.
  r = run_unislam("synth --frames 2 --size 32x24 --out " + other + "/notes.txt");
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(r.err, "unislam: error: " + other + "/notes.txt: the output is a file, expected a folder\n");
}

}  // namespace
}  // namespace unislam
