// The evaluation pipelines called as library functions (no binary): meshes, trajectories, views
// and images with known answers written to a temp folder, each pipeline's typed result checked
// against them, plus trajectory format detection and the result-file writer.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/mesh.h"
#include "core/trajectory.h"
#include "eval/depth_pipeline.h"
#include "eval/icp.h"
#include "eval/mesh_pipeline.h"
#include "eval/protocol.h"
#include "eval/render_pipeline.h"
#include "eval/result_json.h"
#include "eval/traj_pipeline.h"
#include "tests/eval/fixtures.h"

namespace unislam::eval {
namespace {

namespace fs = std::filesystem;

class Pipeline : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("unislam_eval_pipeline_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
    return path(name);
  }
  std::string write_mesh(const std::string& name, const TriangleMesh& m) const {
    EXPECT_TRUE(write_ply(path(name), m).ok());
    return path(name);
  }
  static SE3d translation(double x, double y, double z) {
    SE3d t = SE3d::Identity();
    t.translation() = Vec3d(x, y, z);
    return t;
  }
  static TriangleMesh room() { return testing::box(Vec3f(0, 0, 0), Vec3f(4, 3, 2.5f), 12); }
  // A protocol without culling cameras; few samples so the tests stay fast.
  static EvalProtocol small_protocol(bool icp) {
    EvalProtocol p = protocol_preset("nice-slam").value();
    p.samples = 20000;
    p.icp = icp;
    return p;
  }

  fs::path dir_;
};

// ---------------------------------------------------------------------------------------------
// Trajectory format detection (core/trajectory.h)

TEST_F(Pipeline, DetectsTrajectoryFormatsFromTheFirstDataLine) {
  const std::string tum = write("tum.txt", "# timestamp tx ty tz qx qy qz qw\n\n1.0 0 0 0 0 0 0 1\n");
  const std::string kitti = write("kitti.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n");
  const std::string replica = write("replica.txt", "  \t\n1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\r\n");
  ASSERT_TRUE(detect_trajectory_format(tum).ok());
  EXPECT_EQ(*detect_trajectory_format(tum), TrajectoryFormat::kTum);
  EXPECT_EQ(*detect_trajectory_format(kitti), TrajectoryFormat::kKitti);
  EXPECT_EQ(*detect_trajectory_format(replica), TrajectoryFormat::kReplica);
  EXPECT_EQ(*detect_trajectory_format_text("0 0 0 0 0 0 0 1", "mem"), TrajectoryFormat::kTum);
}

TEST_F(Pipeline, MalformedTrajectoryNamesFileAndLine) {
  const std::string bad = write("bad.txt", "# comment\n\n1 2 3 4 5\n1 0 0 0 0 0 0 1\n");
  auto r = detect_trajectory_format(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(bad + ":3:"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("5 values"), std::string::npos) << r.status().message();
  auto hinted = detect_trajectory_format(bad, "pass --format");
  ASSERT_FALSE(hinted.ok());
  EXPECT_NE(hinted.status().message().find("; pass --format"), std::string::npos);

  auto empty = detect_trajectory_format(write("empty.txt", "# only a comment\n"));
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find(path("empty.txt")), std::string::npos);
  EXPECT_NE(empty.status().message().find("no poses"), std::string::npos);
  EXPECT_FALSE(detect_trajectory_format(path("missing.txt")).ok());

  auto unknown = load_trajectory(bad, "xyz");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("'xyz'"), std::string::npos);
  // A named format parses strictly: line 3 has the wrong count for TUM.
  auto strict = load_trajectory(bad, "tum");
  ASSERT_FALSE(strict.ok());
  EXPECT_NE(strict.status().message().find(bad + ":3:"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Trajectories

TEST_F(Pipeline, TrajectoryOffsetIsTheAteWithoutAlignmentAndZeroWithIt) {
  Trajectory gt, est;
  for (int i = 0; i < 20; ++i) {
    SE3d p = SE3d::Identity();
    p.linear() = Eigen::AngleAxisd(0.1 * i, Vec3d::UnitZ()).toRotationMatrix();
    p.translation() = Vec3d(std::cos(0.3 * i), std::sin(0.3 * i), 0.05 * i);
    gt.push_back(0.1 * i, p);
    est.push_back(0.1 * i, translation(0.03, 0, -0.04) * p);  // 5 cm off, rigidly
  }
  ASSERT_TRUE(write_trajectory(path("gt.txt"), gt, TrajectoryFormat::kTum).ok());
  ASSERT_TRUE(write_trajectory(path("est.txt"), est, TrajectoryFormat::kTum).ok());
  TrajEvalProtocol p;
  p.options.alignment = Alignment::kNone;
  auto none = evaluate_trajectory_files({path("gt.txt"), path("est.txt")}, p);
  ASSERT_TRUE(none.ok()) << none.status().message();
  EXPECT_EQ(none->options.association.method, AssociationMethod::kTumGreedy);  // both have timestamps
  EXPECT_EQ(none->evaluation.association.pairs.size(), 20u);
  EXPECT_NEAR(none->evaluation.ate_m.rmse, 0.05, 1e-9);
  EXPECT_NEAR(none->evaluation.ate_m.max, 0.05, 1e-9);
  p.options.alignment = Alignment::kSE3;
  auto se3 = evaluate_trajectory_files({path("gt.txt"), path("est.txt")}, p);
  ASSERT_TRUE(se3.ok());
  EXPECT_LT(se3->evaluation.ate_m.rmse, 1e-9);

  const nlohmann::json j = to_json(*se3);
  EXPECT_EQ(j["metric"], "trajectory");
  ASSERT_EQ(j["inputs"].size(), 2u);
  EXPECT_EQ(j["inputs"][1]["role"], "est");
  EXPECT_EQ(j["inputs"][1]["sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(j["options"]["association"], "tum");
  EXPECT_EQ(j["result"]["ate_m"]["count"], 20);
  const std::string text = to_text(*se3);
  EXPECT_EQ(text.rfind("Trajectory: " + path("est.txt") + " vs ground truth " + path("gt.txt") + "\n", 0), 0u);
  EXPECT_NE(text.find("ATE [cm]"), std::string::npos);
  EXPECT_EQ(text.find("partial"), std::string::npos);
}

TEST_F(Pipeline, TrajectoryWithoutTimestampsIsAssociatedByIndexAndPartialInputIsNoted) {
  Trajectory gt, est;
  for (int i = 0; i < 10; ++i) {
    gt.push_back(i, translation(0.1 * i, 0.02 * i * i, 0.01 * i));
    if (i < 6) est.push_back(i, translation(0.1 * i, 0.02 * i * i, 0.01 * i));
  }
  ASSERT_TRUE(write_trajectory(path("gt.txt"), gt, TrajectoryFormat::kReplica).ok());
  ASSERT_TRUE(write_trajectory(path("est.txt"), est, TrajectoryFormat::kKitti).ok());
  auto r = evaluate_trajectory_files({path("gt.txt"), path("est.txt")}, {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->options.association.method, AssociationMethod::kIndex);
  EXPECT_EQ(r->evaluation.association.pairs.size(), 6u);
  EXPECT_LT(r->evaluation.ate_m.rmse, 1e-9);
  EXPECT_NE(to_text(*r).find("note: partial result"), std::string::npos);

  auto missing = evaluate_trajectory_files({path("gt.txt"), path("nothing.txt")}, {});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find(path("nothing.txt")), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Meshes

TEST_F(Pipeline, MeshAgainstItselfIsPerfect) {
  const std::string gt = write_mesh("gt.ply", room());
  auto r = evaluate_mesh({gt, gt}, small_protocol(true));
  ASSERT_TRUE(r.ok()) << r.status().message();
  // No cameras: the protocol's frustum culling is skipped, and the result says so.
  EXPECT_EQ(r->protocol.culling.mode, CullingMode::kNone);
  EXPECT_NE(r->culling_note.find("culling 'frustum' skipped"), std::string::npos);
  EXPECT_EQ(r->gt_culled.faces_kept, r->gt_culled.faces_in);
  for (const ReconMetrics* m : {&r->sample_to_sample, &r->point_to_mesh}) {
    EXPECT_NEAR(m->accuracy_m, 0.0, 1e-6) << m->variant;
    EXPECT_NEAR(m->completion_m, 0.0, 1e-6) << m->variant;
    ASSERT_EQ(m->completion_ratio.size(), 1u);
    EXPECT_EQ(m->completion_ratio[0].second, 1.0) << m->variant;
    EXPECT_EQ(m->fscore, 1.0) << m->variant;
    EXPECT_EQ(m->rec_count, 20000u);
  }
  EXPECT_NEAR(r->icp.target_from_source.translation().norm(), 0.0, 1e-9);
  EXPECT_EQ(r->icp.fitness, 1.0);

  const nlohmann::json j = to_json(*r);
  EXPECT_EQ(j["metric"], "mesh");
  EXPECT_EQ(j["note"], r->culling_note);
  EXPECT_EQ(j["protocol"]["samples"], 20000);
  EXPECT_EQ(j["cameras"]["from"], "none");
  EXPECT_EQ(j["result"]["point_to_mesh"]["completion_ratio"][0]["ratio"], 1.0);
  EXPECT_FALSE(j["icp"].is_null());
  const std::string text = to_text(*r);
  EXPECT_NE(text.find("protocol nice-slam: culling none (0 cameras from none), 20000 samples per mesh"),
            std::string::npos)
      << text;
}

TEST_F(Pipeline, TranslatedPlaneGivesTheKnownDistance) {
  const std::string gt = write_mesh("gt.ply", testing::plane_grid(2, 2, 0.0f, 8));
  const std::string rec = write_mesh("rec.ply", testing::plane_grid(2, 2, 0.02f, 8));
  auto r = evaluate_mesh({gt, rec}, small_protocol(false));
  ASSERT_TRUE(r.ok()) << r.status().message();
  // Same extent, 2 cm along the normal: every point's closest surface point is straight below.
  EXPECT_NEAR(r->point_to_mesh.accuracy_m, 0.02, 1e-6);
  EXPECT_NEAR(r->point_to_mesh.completion_m, 0.02, 1e-6);
  EXPECT_EQ(r->point_to_mesh.completion_ratio[0].second, 1.0);  // 2 cm < 5 cm
  EXPECT_GE(r->sample_to_sample.accuracy_m, 0.02 - 1e-6);
  EXPECT_LT(r->sample_to_sample.accuracy_m, 0.03);
  EXPECT_TRUE(to_json(*r)["icp"].is_null());

  // With a 1 cm threshold nothing is complete.
  EvalProtocol tight = small_protocol(false);
  ASSERT_TRUE(override_protocol(&tight, "completion_ratio_thresholds_m=[0.01]").ok());
  auto t = evaluate_mesh({gt, rec}, tight);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->point_to_mesh.completion_ratio[0].second, 0.0);
}

TEST_F(Pipeline, IcpRecoversAKnownOffset) {
  const TriangleMesh gt = room();
  TriangleMesh rec = gt;
  rec.transform(translation(0.01, -0.02, 0.015));
  TriangleMesh moved = rec;
  const IcpResult icp = align_mesh_icp(&moved, gt, IcpOptions{});
  const Vec3d t = icp.target_from_source.translation();
  EXPECT_NEAR(t.x(), -0.01, 1e-4);
  EXPECT_NEAR(t.y(), 0.02, 1e-4);
  EXPECT_NEAR(t.z(), -0.015, 1e-4);
  EXPECT_NEAR((moved.vertices[0] - gt.vertices[0]).norm(), 0.0f, 1e-4f);

  // Through the pipeline: aligned first, so the offset does not show in the metrics.
  auto r = evaluate_mesh({write_mesh("gt.ply", gt), write_mesh("rec.ply", rec)}, small_protocol(true));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NEAR(r->icp.target_from_source.translation().x(), -0.01, 1e-4);
  EXPECT_LT(r->point_to_mesh.accuracy_m, 1e-3);
  auto off = evaluate_mesh({path("gt.ply"), path("rec.ply")}, small_protocol(false));
  ASSERT_TRUE(off.ok());
  EXPECT_GT(off->point_to_mesh.accuracy_m, 0.005);
}

TEST_F(Pipeline, MeshCullingNeedsTheRightCamerasAndSavesCulledMeshes) {
  const std::string gt = write_mesh("gt.ply", room());
  MeshEvalInputs in{gt, gt};
  in.cameras.cameras.camera.width = 64;
  in.cameras.cameras.camera.height = 48;
  in.cameras.cameras.camera.fx = in.cameras.cameras.camera.fy = 40;
  in.cameras.cameras.camera.cx = 31.5;
  in.cameras.cameras.camera.cy = 23.5;
  SE3d cam = translation(2, 1.5, 1.25);  // looking along +z at the ceiling only
  in.cameras.cameras.world_from_cam = {cam};
  in.cameras.from = "test camera";
  in.save_culled_dir = path("culled");

  EvalProtocol sensor = small_protocol(false);
  sensor.culling.mode = CullingMode::kSensorDepth;
  auto no_depth = evaluate_mesh(in, sensor);
  ASSERT_FALSE(no_depth.ok());
  EXPECT_NE(no_depth.status().message().find("needs the dataset's depth images"), std::string::npos);
  EvalProtocol virt = small_protocol(false);
  virt.culling.mode = CullingMode::kVirtualCams;
  EXPECT_FALSE(evaluate_mesh(in, virt).ok());

  auto r = evaluate_mesh(in, small_protocol(false));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->protocol.culling.mode, CullingMode::kFrustum);
  EXPECT_TRUE(r->culling_note.empty());
  EXPECT_EQ(r->cameras, 1u);
  EXPECT_GT(r->gt_culled.faces_kept, 0u);
  EXPECT_LT(r->gt_culled.faces_kept, r->gt_culled.faces_in);
  auto saved = read_ply(path("culled/gt_culled.ply"));
  ASSERT_TRUE(saved.ok());
  EXPECT_EQ(saved->faces.size(), r->gt_culled.faces_kept);
  EXPECT_TRUE(fs::exists(path("culled/rec_culled.ply")));
  EXPECT_EQ(to_json(*r)["cameras"]["from"], "test camera");
  EXPECT_NEAR(r->point_to_mesh.accuracy_m, 0.0, 1e-6);

  auto missing = evaluate_mesh({gt, path("nothing.ply")}, small_protocol(false));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find(path("nothing.ply")), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Depth L1

TEST_F(Pipeline, DepthL1OfAMeshAgainstItselfIsZeroAndViewsRoundTrip) {
  const std::string gt = write_mesh("gt.ply", room());
  EvalProtocol p = small_protocol(false);
  p.depth_l1.views = 6;
  p.depth_l1.width = p.depth_l1.height = 64;
  p.depth_l1.focal_px = 40;
  p.depth_l1.principal_px = 31.5;
  p.seed = 3;
  DepthEvalInputs in{gt, gt};
  in.poses_out = path("views.txt");
  auto r = evaluate_depth_l1(in, p);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->views.size(), 6u);
  EXPECT_EQ(r->views_from, "sampled (seed 3)");
  EXPECT_EQ(r->depth_l1.depth_l1_m, 0.0);
  EXPECT_EQ(r->depth_l1.views_used, 6u);

  const std::string rec = write_mesh("rec.ply", testing::box(Vec3f(0, 0, 0), Vec3f(4, 3, 2.45f), 12));
  DepthEvalInputs again{gt, rec, path("views.txt")};
  auto a = evaluate_depth_l1(again, p);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->views_from, path("views.txt"));
  ASSERT_EQ(a->views.size(), r->views.size());
  for (size_t i = 0; i < a->views.size(); ++i) EXPECT_TRUE(a->views[i].isApprox(r->views[i], 1e-12));
  EXPECT_GT(a->depth_l1.depth_l1_m, 0.0);
  EXPECT_LE(a->depth_l1.depth_l1_m, 0.05 + 1e-6);  // the ceiling moved 5 cm, nothing else
  const nlohmann::json j = to_json(*a);
  EXPECT_EQ(j["metric"], "depth-l1");
  EXPECT_EQ(j["inputs"][2]["role"], "poses_in");
  EXPECT_NE(to_text(*a).find("Depth L1 [cm]"), std::string::npos);

  auto empty = evaluate_depth_l1({gt, gt, write("none.txt", "")}, p);
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("no poses"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Rendering

TEST_F(Pipeline, RenderScoresPairByFrameNumber) {
  fs::create_directories(path("gt"));
  fs::create_directories(path("est"));
  for (int i = 0; i < 4; ++i) {
    char name[64];
    std::snprintf(name, sizeof(name), "gt/frame%06d.png", i);
    ASSERT_TRUE(write_rgb8(path(name), ImageU8(48, 40, 3, 128)).ok());
    std::snprintf(name, sizeof(name), "est/Render_%d.PNG", i);  // upper-case extension counts
    ASSERT_TRUE(write_rgb8(path(name), ImageU8(48, 40, 3, i == 2 ? 128 : 138)).ok());
  }
  ImageU16 depth(48, 40, 1, 1000);
  for (int x = 0; x < 24; ++x)
    for (int y = 0; y < 40; ++y) depth.at(x, y) = 0;
  ASSERT_TRUE(write_u16(path("gt/DEPTH000000.png"), depth).ok());  // depth by name, any case

  auto r = evaluate_renders({path("gt"), path("est"), 1});
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->frames.size(), 4u);
  const double off = 20 * std::log10(255.0 / 10.0);  // 10 grey levels everywhere
  EXPECT_NEAR(r->frames[0].psnr_db, off, 1e-4);
  EXPECT_NEAR(r->frames[2].psnr_db, 100.0, 1e-9);  // identical: capped
  EXPECT_NEAR(r->frames[2].ssim, 1.0, 1e-12);
  ASSERT_TRUE(r->frames[0].psnr_valid_depth_db.has_value());
  EXPECT_NEAR(*r->frames[0].psnr_valid_depth_db, off, 1e-4);
  EXPECT_FALSE(r->frames[1].psnr_valid_depth_db.has_value());
  EXPECT_FALSE(r->ms_ssim.has_value());  // 48x40 is too small for 5 scales
  EXPECT_EQ(r->psnr_valid_depth_frames, 1u);
  EXPECT_NEAR(r->psnr_db, (3 * off + 100.0) / 4, 1e-4);
  EXPECT_EQ(r->inputs.size(), 9u);  // 4 pairs and one depth map

  auto every = evaluate_renders({path("gt"), path("est"), 2});
  ASSERT_TRUE(every.ok());
  EXPECT_EQ(every->frames.size(), 2u);
  EXPECT_EQ(every->frames[1].frame, 2);
  const nlohmann::json j = to_json(*every);
  EXPECT_EQ(j["result"]["frames"], 2);
  EXPECT_TRUE(j["result"]["ms_ssim"].is_null());
  EXPECT_TRUE(j["result"]["lpips"].is_null());
  EXPECT_NE(to_text(*every).find(", 2 frames (every 2)"), std::string::npos);

  ASSERT_TRUE(write_rgb8(path("est/other_3.jpg"), ImageU8(48, 40, 3, 0)).ok());
  auto twice = evaluate_renders({path("gt"), path("est"), 1});
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("two images for frame 3"), std::string::npos);
  fs::create_directories(path("none"));
  auto none = evaluate_renders({path("gt"), path("none"), 1});
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("no image pairs"), std::string::npos);
  EXPECT_FALSE(evaluate_renders({path("gt"), path("missing"), 1}).ok());
  EXPECT_FALSE(evaluate_renders({path("gt"), path("est"), 0}).ok());
  // A missing LPIPS model is an error naming it (the model itself: tests/eval/test_lpips.py).
  auto no_model = evaluate_renders({path("gt"), path("est"), 1, path("missing.onnx")});
  ASSERT_FALSE(no_model.ok());
  EXPECT_NE(no_model.status().message().find(path("missing.onnx") + ": no such file"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Result files and protocols

TEST_F(Pipeline, ResultFileIsIndentedJsonWithOneNewline) {
  const nlohmann::json j = {{"b", 1}, {"a", {1.5, nullptr}}};
  const std::string text = format_result_json(j);
  EXPECT_EQ(text, j.dump(2) + "\n");
  EXPECT_EQ(nlohmann::json::parse(text), j);
  ASSERT_TRUE(write_result_json(path("sub/r.json"), j).ok());
  auto back = read_file(path("sub/r.json"));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, text);
}

TEST_F(Pipeline, ProtocolOverridesApplyInOrder) {
  auto p = protocol_with_overrides("co-slam", {"samples=1000", "culling.frame_stride=5", "samples=2000"});
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_EQ(p->name, "co-slam");
  EXPECT_EQ(p->samples, 2000u);
  EXPECT_EQ(p->culling.frame_stride, 5);
  auto bad = protocol_with_overrides("co-slam", {"no.such_key=1"});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("no.such_key"), std::string::npos);
  EXPECT_FALSE(protocol_with_overrides("eslam", {}).ok());
}

}  // namespace
}  // namespace unislam::eval
