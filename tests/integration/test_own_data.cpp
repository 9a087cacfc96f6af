// docs/own-data.md, step by step, on a TUM-style folder whose name holds no "freiburg": a
// synthetic scene's images and ground truth copied into it (no cam.json, no lists), then the
// documented commands `dataset init`, `dataset info`, `run`, `eval traj`, `eval mesh` and
// `report`, each exiting 0 and writing its outputs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/support/run_tool.h"
#include "tests/support/temp_dir.h"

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

// A tiny fast run (seconds): the point is the chain of commands, not the accuracy.
const std::string kRunOptions =
    " --preset fast --seed 0 --threads 2 --frames 6 --set tracking.rays=256 --set tracking.iterations=4"
    " --set mapping.rays=512 --set mapping.iterations=4 --set mapping.first_frame_iterations=30"
    " --set mapping.every=3 --set field.log2_table_geometry=12 --set field.log2_table_appearance=12"
    " --set mesh.voxel_m=0.08";

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

std::string num(const nlohmann::json& j, const char* key) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", j.at(key).get<double>());
  return buf;
}

TEST(OwnData, DocumentedCommandsFromRecordingToReport) {
  TempDir tmp;
  const std::string synth = tmp.file("synth"), rec = tmp.file("my_recording"), run = tmp.file("run");
  ToolRun r = run_unislam("--log-level warning synth --scene room --frames 8 --size 96x72 --seed 0 --format tum --out " +
                          synth);
  ASSERT_EQ(r.rc, 0) << r.err;
  // What a recorder leaves: colour and depth folders and (here) ground truth; nothing else.
  fs::create_directories(rec);
  for (const char* d : {"rgb", "depth"}) fs::copy(synth + "/" + d, rec + "/" + d, fs::copy_options::recursive);
  fs::copy_file(synth + "/groundtruth.txt", rec + "/groundtruth.txt");
  // The scene box in groundtruth.txt's frame (docs/own-data.md, "Scene bounds"): without it the
  // box is estimated from the first frame only, too small a part of the room for a six-frame
  // run to leave a mesh.
  fs::copy_file(synth + "/bounds.json", rec + "/bounds.json");
  const auto cam = nlohmann::json::parse(read_text_file(synth + "/cam.json"));

  // 1. dataset init: cam.json, and rgb.txt / depth.txt at the scene's 30 Hz.
  r = run_unislam("dataset init --data " + rec + " --fx " + num(cam, "fx") + " --fy " + num(cam, "fy") + " --cx " +
                  num(cam, "cx") + " --cy " + num(cam, "cy") + " --depth-scale " + num(cam, "depth_scale"));
  ASSERT_EQ(r.rc, 0) << r.err;
  for (const char* f : {"cam.json", "rgb.txt", "depth.txt"}) EXPECT_TRUE(fs::is_regular_file(rec + "/" + f)) << f;

  // 2. dataset info: a TUM folder with the camera of cam.json, every frame associated.
  r = run_unislam("--log-level warning dataset info --json --data " + rec);
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto info = nlohmann::json::parse(r.out);
  EXPECT_EQ(info["type"], "tum");
  EXPECT_EQ(info["frames"], 8);
  EXPECT_EQ(info["dropped_frames"], 0);
  EXPECT_EQ(info["gt_poses"], 8);
  EXPECT_EQ(info["intrinsics_source"], rec + "/cam.json");
  EXPECT_EQ(info["intrinsics"]["fx"], cam["fx"]);
  EXPECT_EQ(info["width"], 96);
  EXPECT_EQ(info["frame_errors"].size(), 0u);
  EXPECT_EQ(info["bounds"], rec + "/bounds.json");

  // 3. run, in groundtruth.txt's frame so that the ground-truth mesh lines up (docs/own-data.md).
  r = run_unislam("--log-level warning run --data " + rec + " --out " + run + kRunOptions +
                  " --set dataset.tum_first_pose_identity=false");
  ASSERT_EQ(r.rc, 0) << r.err;
  // The bounds came from bounds.json, not from the first frame's estimate.
  EXPECT_FALSE(Contains(r.err, "estimated from the first frame")) << r.err;
  for (const char* f : {"traj_tum.txt", "traj.txt", "mesh.ply", "stats.json", "config.resolved.yaml"})
    EXPECT_TRUE(fs::is_regular_file(run + "/" + f)) << f;

  // 4. eval traj against groundtruth.txt (TUM association by timestamp).
  fs::create_directories(run + "/metrics");
  r = run_unislam("eval traj --gt " + rec + "/groundtruth.txt --est " + run + "/traj_tum.txt --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  write_text(run + "/metrics/traj.json", r.out);
  const auto traj = nlohmann::json::parse(r.out);
  EXPECT_EQ(traj["options"]["association"], "tum");
  EXPECT_EQ(traj["result"]["association"]["pairs"], 6);
  EXPECT_TRUE(std::isfinite(traj["result"]["ate_m"]["rmse"].get<double>()));

  // 5. eval mesh against the scene's mesh, culled by the ground-truth cameras of cam.json.
  r = run_unislam("--log-level warning eval mesh --gt " + synth + "/mesh.ply --est " + run + "/mesh.ply --traj " + rec +
                  "/groundtruth.txt --cam " + rec + "/cam.json --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  write_text(run + "/metrics/mesh.json", r.out);
  EXPECT_TRUE(nlohmann::json::parse(r.out).contains("result"));

  // 6. report: the tables read the run and its metrics.
  r = run_unislam("--log-level warning report " + run + " --out " + tmp.file("report"));
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string tables = read_text_file(tmp.file("report/tables.md"));
  EXPECT_TRUE(Contains(tables, "Tracking: ATE RMSE")) << tables;
  EXPECT_TRUE(Contains(tables, "Reconstruction: accuracy")) << tables;
  EXPECT_TRUE(Contains(tables, "| my_recording")) << tables;
  EXPECT_TRUE(fs::is_regular_file(tmp.file("report/tables.json")));
}

}  // namespace
}  // namespace unislam
