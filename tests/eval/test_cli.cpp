// End-to-end checks of `unislam eval ...`: fixtures written to a temp folder (a small room mesh, a
// Replica-layout dataset rendered from it, trajectories, images), the binary run, its exit code
// and JSON checked. Includes the acceptance case: a ground-truth mesh against itself scores 0
// and 100 % completion ratio under every protocol.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/raycaster.h"
#include "core/rng.h"
#include "core/trajectory.h"
#include "eval/unseen_points.h"
#include "tests/eval/fixtures.h"
#include "tests/support/run_tool.h"
#include "tests/support/temp_dir.h"

namespace unislam::eval {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int rc;
  std::string out;
};

class EvalCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = std::make_unique<test::TempDir>();
    dir_ = tmp_->path();
    fs::create_directories(dir_ / "data" / "results");
    room_ = testing::box(Vec3f(0, 0, 0), Vec3f(4, 3, 2.5f), 16);
    room_.append(testing::uv_sphere(0.4f, 10, 20, Vec3f(2.8f, 1.5f, 1.0f)));
    ASSERT_TRUE(write_ply(path("gt.ply"), room_).ok());
    TriangleMesh shifted = room_;
    SE3d t = SE3d::Identity();
    t.translation() = Vec3d(0.01, 0, 0);
    shifted.transform(t);
    ASSERT_TRUE(write_ply(path("rec.ply"), shifted).ok());
    // A Replica-layout dataset: camera moving around the room centre, depth rendered from the mesh.
    PinholeCamera k;
    k.width = 80;
    k.height = 60;
    k.fx = k.fy = 50;
    k.cx = 39.5;
    k.cy = 29.5;
    std::ofstream(path("data/cam.json")) << R"({"width": 80, "height": 60, "fx": 50, "fy": 50, "cx": 39.5, "cy": 29.5, "depth_scale": 1000})";
    fs::copy_file(path("data/cam.json"), path("cam.json"));
    Trajectory traj;
    const RayCaster rc(room_);
    for (int i = 0; i < 12; ++i) {
      const double th = 2 * M_PI * i / 12;
      const Vec3d z(std::cos(th), std::sin(th), -0.1);
      const Vec3d x = Vec3d(0, 0, -1).cross(z).normalized(), y = z.normalized().cross(x);
      SE3d p = SE3d::Identity();
      p.linear() << x, y, z.normalized();
      p.translation() = Vec3d(1.5 + 0.05 * i, 1.4, 1.2);
      traj.push_back(i, p);
      char name[64];
      std::snprintf(name, sizeof(name), "data/results/depth%06d.png", i);
      ASSERT_TRUE(write_depth_png(path(name), rc.render(k, p).depth_m, 1000.0).ok());
      std::snprintf(name, sizeof(name), "data/results/frame%06d.png", i);
      ASSERT_TRUE(write_rgb8(path(name), ImageU8(80, 60, 3, 128)).ok());
    }
    ASSERT_TRUE(write_trajectory(path("data/traj.txt"), traj, TrajectoryFormat::kReplica).ok());
    ASSERT_TRUE(write_trajectory(path("traj.txt"), traj, TrajectoryFormat::kReplica).ok());
  }
  static void TearDownTestSuite() { tmp_.reset(); }

  static std::string path(const std::string& name) { return (dir_ / name).string(); }

  static CliRun run(const std::string& args) {
    const test::ToolRun r = test::run_unislam("--log-level quiet " + args);
    return {r.rc, r.out};
  }
  static nlohmann::json run_json(const std::string& args) {
    const CliRun r = run(args + " --json");
    EXPECT_EQ(r.rc, 0) << args;
    return nlohmann::json::parse(r.out, nullptr, false);
  }

  static inline std::unique_ptr<test::TempDir> tmp_;
  static inline fs::path dir_;
  static inline TriangleMesh room_;
};

TEST_F(EvalCli, MeshAgainstItselfIsPerfectUnderEveryProtocol) {
  for (const std::string protocol : {"nice-slam", "co-slam", "uni-slam"}) {
    const auto j = run_json("eval mesh --gt " + path("gt.ply") + " --est " + path("gt.ply") + " --data " +
                            path("data") + " --protocol " + protocol + " --samples 20000");
    ASSERT_FALSE(j.is_discarded()) << protocol;
    for (const char* variant : {"sample_to_sample", "point_to_mesh"}) {
      const auto& m = j["result"][variant];
      EXPECT_LT(m["accuracy_m"].get<double>(), 1e-6) << protocol << " " << variant;
      EXPECT_LT(m["completion_m"].get<double>(), 1e-6) << protocol << " " << variant;
      for (const auto& cr : m["completion_ratio"]) EXPECT_EQ(cr["ratio"].get<double>(), 1.0) << protocol;
    }
    EXPECT_EQ(j["protocol"]["name"], protocol);
    EXPECT_EQ(j["inputs"][0]["sha256"].get<std::string>().size(), 64u);
    EXPECT_LT(j["culling"]["gt"]["faces_kept"].get<int>(), j["culling"]["gt"]["faces_in"].get<int>());
  }
}

TEST_F(EvalCli, ShiftedMeshReportsTheShiftWithoutIcp) {
  const auto j = run_json("eval mesh --gt " + path("gt.ply") + " --est " + path("rec.ply") + " --traj " +
                          path("traj.txt") + " --cam " + path("cam.json") + " --no-icp --samples 20000 --set " +
                          "completion_ratio_thresholds_m=[0.005,0.05]");
  ASSERT_FALSE(j.is_discarded());
  const auto& m = j["result"]["point_to_mesh"];
  // Walls normal to x move by 1 cm, the others slide within their plane: mean well below 1 cm.
  EXPECT_GT(m["accuracy_m"].get<double>(), 0.0005);
  EXPECT_LT(m["accuracy_m"].get<double>(), 0.0101);
  EXPECT_EQ(j["protocol"]["completion_ratio_thresholds_m"].size(), 2u);
  EXPECT_TRUE(j["icp"].is_null());
}

// A trajectory in any format eval traj reads culls with the same poses: EuRoC CSV too.
TEST_F(EvalCli, MeshCullingTrajectoryMayBeEuroc) {
  const Trajectory traj = read_trajectory(path("traj.txt"), TrajectoryFormat::kReplica).value();
  ASSERT_TRUE(write_trajectory(path("traj_euroc.csv"), traj, TrajectoryFormat::kEuroc).ok());
  const std::string base = "eval mesh --gt " + path("gt.ply") + " --est " + path("rec.ply") + " --cam " +
                           path("cam.json") + " --no-icp --samples 5000";
  const auto replica = run_json(base + " --traj " + path("traj.txt") + " --traj-format replica");
  const auto euroc = run_json(base + " --traj " + path("traj_euroc.csv") + " --traj-format euroc");
  ASSERT_FALSE(replica.is_discarded());
  ASSERT_FALSE(euroc.is_discarded());
  EXPECT_EQ(euroc["culling"], replica["culling"]);
  EXPECT_EQ(euroc["result"], replica["result"]);
  EXPECT_LT(euroc["culling"]["gt"]["faces_kept"].get<int>(), euroc["culling"]["gt"]["faces_in"].get<int>());
  EXPECT_TRUE(test::Contains(test::run_unislam("eval mesh --help").out, "tum|replica|kitti|euroc|auto"));
}

TEST_F(EvalCli, DepthL1PosesRoundTrip) {
  const std::string base = "eval depth-l1 --gt " + path("gt.ply") + " --est " + path("rec.ply") + " --no-icp --views 10";
  const auto a = run_json(base + " --poses-out " + path("views.txt"));
  const auto b = run_json(base + " --poses-in " + path("views.txt"));
  ASSERT_FALSE(a.is_discarded() || b.is_discarded());
  EXPECT_GT(a["result"]["depth_l1_m"].get<double>(), 0.0);
  EXPECT_NEAR(a["result"]["depth_l1_m"].get<double>(), b["result"]["depth_l1_m"].get<double>(), 1e-6);
  const auto self = run_json("eval depth-l1 --gt " + path("gt.ply") + " --est " + path("gt.ply") + " --views 5");
  EXPECT_LT(self["result"]["depth_l1_m"].get<double>(), 1e-9);
}

// `synth` writes unseen.ply beside mesh.ply; `dataset unseen` derives the same bytes from the
// written frames; `eval depth-l1` uses it by default (recorded with its digest), not with
// --no-unseen; a redraw limit it cannot meet and a corrupt file are errors (exit 1) that say so.
TEST_F(EvalCli, SynthUnseenPointsAreUsedByDepthL1ByDefault) {
  const std::string d = path("synth_room");
  ASSERT_EQ(run("synth --scene room --out " + d + " --frames 100 --size 64x48").rc, 0);
  auto u = read_unseen_points(d + "/unseen.ply");
  ASSERT_TRUE(u.ok()) << u.status().message();
  EXPECT_TRUE(u->recorded);
  EXPECT_EQ(u->options.samples, 200000u);
  EXPECT_EQ(u->options.frame_stride, 5);
  EXPECT_EQ(u->options.seen_radius_m, 0.05);
  EXPECT_EQ(u->frames_total, 100u);
  EXPECT_EQ(u->frames_used, 20u);
  // 100 frames of a room see some of it, not all.
  EXPECT_GT(u->points.size(), 20000u);
  EXPECT_LT(u->points.size(), 200000u);
  ASSERT_EQ(run("dataset unseen --data " + d + " --out " + d + "/again.ply").rc, 0);
  EXPECT_EQ(read_file(d + "/again.ply").value(), read_file(d + "/unseen.ply").value());

  const std::string base = "eval depth-l1 --gt " + d + "/mesh.ply --est " + d + "/mesh.ply --no-icp --views 3";
  const auto used = run_json(base);
  ASSERT_FALSE(used.is_discarded());
  EXPECT_TRUE(used["unseen_points"]["used"].get<bool>());
  EXPECT_EQ(used["unseen_points"]["points"].get<size_t>(), u->points.size());
  EXPECT_EQ(used["unseen_points"]["sha256"], used["inputs"][2]["sha256"]);
  EXPECT_EQ(used["inputs"][2]["role"], "unseen_points");
  EXPECT_GT(used["unseen_points"]["views_redrawn"].get<int>(), 0);
  EXPECT_EQ(used["protocol"]["depth_l1"]["use_unseen"], true);
  const auto off = run_json(base + " --no-unseen");
  ASSERT_FALSE(off.is_discarded());
  EXPECT_FALSE(off["unseen_points"]["used"].get<bool>());
  EXPECT_TRUE(test::Contains(off["unseen_points"]["reason"].get<std::string>(), "use_unseen=false"));
  EXPECT_EQ(off["protocol"]["depth_l1"]["use_unseen"], false);

  const test::ToolRun limit = test::run_unislam("--log-level quiet " + base + " --set depth_l1.max_rejections=0");
  EXPECT_EQ(limit.rc, 1);
  EXPECT_TRUE(test::Contains(limit.err, "found only 0 of the 3 views"));
  std::ofstream(d + "/unseen.ply", std::ios::trunc) << "ply\nformat ascii 1.0\nelement vertex 2\n";
  const test::ToolRun bad = test::run_unislam("--log-level quiet " + base);
  EXPECT_EQ(bad.rc, 1);
  EXPECT_TRUE(test::Contains(bad.err, d + "/unseen.ply"));
  const test::ToolRun no_mesh = test::run_unislam("--log-level quiet dataset unseen --data " + path("data"));
  EXPECT_EQ(no_mesh.rc, 1);
  EXPECT_TRUE(test::Contains(no_mesh.err, "mesh.ply"));
}

// Progress bars on a terminal only: through `script` (a pseudo-terminal) the bars of depth-l1
// (per view) and mesh (per stage) are drawn on stderr; with stderr in a file there is none.
TEST_F(EvalCli, ProgressOnATerminalOnly) {
  const std::string depth = "eval depth-l1 --gt " + path("gt.ply") + " --est " + path("gt.ply") + " --views 5";
  const std::string mesh = "eval mesh --gt " + path("gt.ply") + " --est " + path("gt.ply") + " --samples 2000";
  for (const std::string& args : {depth, mesh}) {
    const test::ToolRun file = test::run_unislam(args);
    EXPECT_EQ(file.rc, 0) << file.err;
    EXPECT_EQ(file.err.find('\r'), std::string::npos) << file.err;
  }
  if (test::run_command("script", "--version").rc != 0) GTEST_SKIP() << "no script(1) for a pseudo-terminal";
  auto on_tty = [](const std::string& args) {
    return test::run_command("script", "-qec \"'" + std::string(UNISLAM_BIN) + "' " + args + "\" /dev/null");
  };
  const test::ToolRun d = on_tty(depth);
  EXPECT_EQ(d.rc, 0) << d.out;
  EXPECT_TRUE(test::Contains(d.out, "\reval depth-l1 views ["));
  EXPECT_TRUE(test::Contains(d.out, "] 5/5 "));
  const test::ToolRun m = on_tty(mesh);
  EXPECT_EQ(m.rc, 0) << m.out;
  EXPECT_TRUE(test::Contains(m.out, "\reval mesh [##############################] 6/6 "));
}

TEST_F(EvalCli, TrajectoryRigidMotionAndPartialInput) {
  Rng rng(3);
  Trajectory gt, est;
  SE3d pose = SE3d::Identity();
  Eigen::Matrix<double, 6, 1> tw;
  tw << 0.5, 0.2, -0.3, 0.1, 0.2, 0.3;
  const SE3d move = se3_exp(tw);
  for (int i = 0; i < 30; ++i) {
    Eigen::Matrix<double, 6, 1> step;
    for (int k = 0; k < 6; ++k) step[k] = 0.05 * rng.normal();
    pose = pose * se3_exp(step);
    gt.push_back(10.0 + i * 0.1, pose);
    est.push_back(10.0 + i * 0.1 + 0.003, move * pose);
  }
  gt.has_timestamps = est.has_timestamps = true;
  ASSERT_TRUE(write_trajectory(path("gt_tum.txt"), gt, TrajectoryFormat::kTum).ok());
  ASSERT_TRUE(write_trajectory(path("est_tum.txt"), est, TrajectoryFormat::kTum).ok());
  const auto j = run_json("eval traj --gt " + path("gt_tum.txt") + " --est " + path("est_tum.txt"));
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["options"]["association"], "tum");
  EXPECT_EQ(j["result"]["association"]["pairs"], 30);
  EXPECT_LT(j["result"]["ate_m"]["rmse"].get<double>(), 1e-5);
  est.world_from_cam.resize(12);
  est.timestamps.resize(12);
  ASSERT_TRUE(write_trajectory(path("est_short.txt"), est, TrajectoryFormat::kTum).ok());
  const CliRun partial = run("eval traj --gt " + path("gt_tum.txt") + " --est " + path("est_short.txt"));
  EXPECT_EQ(partial.rc, 0);
  EXPECT_NE(partial.out.find("12 pairs"), std::string::npos);
  EXPECT_NE(partial.out.find("partial"), std::string::npos);
  EXPECT_EQ(partial.out.find("nan"), std::string::npos);
  std::ofstream(path("empty.txt")) << "# nothing\n";
  EXPECT_EQ(run("eval traj --gt " + path("gt_tum.txt") + " --est " + path("empty.txt")).rc, 1);
  EXPECT_EQ(run("eval traj --gt " + path("gt_tum.txt") + " --est " + path("missing.txt")).rc, 1);
}

TEST_F(EvalCli, RenderPairsByFrameNumber) {
  fs::create_directories(path("gt_img"));
  fs::create_directories(path("est_img"));
  Rng rng(5);
  for (int i = 0; i < 10; ++i) {
    ImageU8 img(170, 168, 3);
    for (auto& v : img.data) v = static_cast<uint8_t>(rng.uniform_int(256));
    char name[64];
    std::snprintf(name, sizeof(name), "gt_img/frame%06d.png", i);
    ASSERT_TRUE(write_rgb8(path(name), img).ok());
    std::snprintf(name, sizeof(name), "est_img/render_%04d.png", i);
    ASSERT_TRUE(write_rgb8(path(name), img).ok());
  }
  const auto j = run_json("eval render --gt " + path("gt_img") + " --est " + path("est_img") + " --every 5");
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["result"]["frames"], 2);
  EXPECT_EQ(j["result"]["psnr_db"].get<double>(), 100.0);
  EXPECT_NEAR(j["result"]["ssim"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(j["result"]["ms_ssim"].get<double>(), 1.0, 1e-6);
  EXPECT_TRUE(j["result"]["lpips"].is_null());
  // A different size is an error; so is having no pairs.
  ASSERT_TRUE(write_rgb8(path("est_img/render_0005.png"), ImageU8(20, 20, 3, 0)).ok());
  EXPECT_EQ(run("eval render --gt " + path("gt_img") + " --est " + path("est_img") + " --every 5").rc, 1);
  fs::create_directories(path("none_img"));
  EXPECT_EQ(run("eval render --gt " + path("gt_img") + " --est " + path("none_img")).rc, 1);
}

TEST_F(EvalCli, BadMeshesAreErrors) {
  // A face index out of range, and a mesh without faces.
  std::ofstream out(path("bad.ply"));
  out << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
         "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
  out.close();
  std::ofstream(path("empty.ply")) << "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                                      "property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n";
  for (const char* m : {"bad.ply", "empty.ply", "missing.ply"}) {
    EXPECT_EQ(run("eval mesh --gt " + path("gt.ply") + " --est " + path(m)).rc, 1) << m;
    EXPECT_EQ(run("eval depth-l1 --gt " + path(m) + " --est " + path("gt.ply")).rc, 1) << m;
  }
  // uni-slam culling without the dataset's depth is a clear error, not a silent other protocol.
  const CliRun r = run("eval mesh --gt " + path("gt.ply") + " --est " + path("gt.ply") + " --protocol uni-slam --traj " +
                    path("traj.txt") + " --cam " + path("cam.json"));
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(run("eval mesh --gt " + path("gt.ply") + " --est " + path("gt.ply") + " --protocol eslam").rc, 1);
}

}  // namespace
}  // namespace unislam::eval
