// Threads cannot change a result: a `fast` run of 10 frames in the synchronous mode gives
// byte-identical traj.txt and mesh.ply at 1 and at 2 threads, with the preset's weight threshold
// (samples skipped by their compositing weight) and the grids' sparse Adam on. Every parallel loop
// chunks its range by the grain alone and reduces per-chunk results in chunk order
// (core/parallel.h), so the thread count only decides which thread runs a chunk. A reduction made
// order-dependent (a shared sum in completion order) breaks this test.
#include <gtest/gtest.h>

#include <string>

#include "tests/support/run_tool.h"

#ifndef UNISLAM_BIN
#error "UNISLAM_BIN must name the unislam executable"
#endif

namespace unislam {
namespace {
using test::read_text_file;
using test::run_unislam;
using test::TempDir;
using test::ToolRun;

TEST(Threads, OneAndTwoThreadsGiveByteIdenticalTrajectoryAndMesh) {
  TempDir dir;
  const std::string data = dir.file("data");
  ToolRun r = run_unislam("--log-level warning synth --scene room --frames 10 --size 160x120 --seed 0 --out " + data);
  ASSERT_EQ(r.rc, 0) << r.err;
  // The preset's weight threshold stated explicitly: the skipped-sample path is part of the run.
  const std::string options = " --preset fast --seed 0 --set system.mode=sync --set render.weight_threshold=0.001"
                              " --set mesh.voxel_m=0.04 --set system.checkpoint_every=4";
  std::string traj[2], mesh[2], stats[2];
  for (int threads : {1, 2}) {
    const std::string out = dir.file("run-" + std::to_string(threads));
    r = run_unislam("--log-level warning run --data " + data + " --out " + out + " --threads " +
                    std::to_string(threads) + options);
    ASSERT_EQ(r.rc, 0) << r.err;
    traj[threads - 1] = read_text_file(out + "/traj.txt");
    mesh[threads - 1] = read_text_file(out + "/mesh.ply");
    stats[threads - 1] = read_text_file(out + "/stats.json");
  }
  ASSERT_FALSE(traj[0].empty());
  ASSERT_GT(mesh[0].size(), 1000u);  // a mesh with faces, not an empty file
  EXPECT_EQ(traj[0], traj[1]) << "traj.txt differs between 1 and 2 threads";
  EXPECT_EQ(mesh[0], mesh[1]) << "mesh.ply differs between 1 and 2 threads";
  // The runs really used their thread counts.
  EXPECT_NE(stats[0].find("\"threads\": 1"), std::string::npos);
  EXPECT_NE(stats[1].find("\"threads\": 2"), std::string::npos);
}

}  // namespace
}  // namespace unislam
