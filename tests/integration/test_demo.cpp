// `unislam demo` end to end on tiny data: its cached data is keyed by the options that shape it
// (another --frames makes another dataset; the same options reuse it), each demo reruns the SLAM
// into its run folders, and a step that fails (here the mesh evaluation, with mesh.write=false)
// still leaves the report and makes the demo exit 1, listing the failed steps.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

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

const std::string kDemo =
    " --size 64x48 --render-every 4 --depth-views 4 --set mesh.voxel_m=0.05 --set system.threads=2 "
    "--set field.log2_table_geometry=12 --set field.log2_table_appearance=12 ";

size_t lines(const std::string& path) {
  const std::string t = read_text_file(path);
  return static_cast<size_t>(std::count(t.begin(), t.end(), '\n'));
}

TEST(Demo, DataIsKeyedByItsOptionsAndAFailedStepExitsOne) {
  TempDir dir;
  const std::string out = dir.file("demo");
  const ToolRun first = run_unislam("demo --out " + out + " --frames 8" + kDemo);
  ASSERT_EQ(first.rc, 0) << first.err;
  const std::string clean8 = out + "/data/room-clean-64x48-8f-seed0";
  EXPECT_EQ(lines(clean8 + "/traj.txt"), 8u);
  EXPECT_TRUE(fs::exists(out + "/data/room-degraded-64x48-8f-seed0/synth.json"));
  EXPECT_EQ(read_text_file(out + "/eval.log"), "");
  EXPECT_TRUE(fs::exists(out + "/runs/room-clean/metrics/mesh.json"));

  // Another frame count: another dataset beside the first, and runs over its 9 frames.
  const ToolRun second = run_unislam("demo --out " + out + " --frames 9" + kDemo + "--set mesh.write=false");
  EXPECT_EQ(second.rc, 1);
  const std::string clean9 = out + "/data/room-clean-64x48-9f-seed0";
  EXPECT_TRUE(Contains(second.err, "demo: synthesising room-clean (64x48, 9 frames)"));
  EXPECT_EQ(nlohmann::json::parse(read_text_file(clean9 + "/synth.json")).at("frames"), 9);
  EXPECT_EQ(lines(clean9 + "/traj.txt"), 9u);
  EXPECT_EQ(lines(clean8 + "/traj.txt"), 8u);
  EXPECT_EQ(lines(out + "/runs/room-clean/traj.txt"), 9u);
  // The mesh steps failed: listed, logged, the report written all the same; no stale mesh or
  // mesh metrics of the first demo are left in the rerun folders.
  EXPECT_TRUE(Contains(second.err, "unislam: error: 2 step(s) of the demo failed (details in " + out +
                                       "/eval.log):\n  eval mesh of " + out +
                                       "/runs/room-clean: no mesh.ply (the reconstructed mesh is empty)\n  eval mesh of " +
                                       out + "/runs/room-degraded: no mesh.ply (the reconstructed mesh is empty)\n"));
  EXPECT_TRUE(Contains(read_text_file(out + "/eval.log"), "unislam: error: eval mesh of " + out + "/runs/room-clean"));
  EXPECT_TRUE(fs::exists(out + "/report.md"));
  EXPECT_FALSE(fs::exists(out + "/runs/room-clean/mesh.ply"));
  EXPECT_FALSE(fs::exists(out + "/runs/room-clean/metrics/mesh.json"));

  // The first options again: the cached data is reused, not made again.
  const ToolRun third = run_unislam("demo --out " + out + " --frames 8" + kDemo + "--set mesh.write=false");
  EXPECT_EQ(third.rc, 1);
  EXPECT_TRUE(Contains(third.err, "demo: reusing " + clean8));
  EXPECT_FALSE(Contains(third.err, "demo: synthesising"));
  EXPECT_EQ(lines(out + "/runs/room-clean/traj.txt"), 8u);
}

}  // namespace
}  // namespace unislam
