// Replica and synthetic loaders: default and cam.json intrinsics, depth scaling, poses, resize
// and crop against independently computed expectations, type detection.
#include <gtest/gtest.h>

#include "datasets/dataset.h"
#include "datasets/replica.h"
#include "tests/datasets/fixtures.h"

namespace unislam {
namespace {
using test::Contains;
using test::TempDir;

void expect_pose_near(const SE3d& a, const SE3d& b, double tol = 1e-9) {
  EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), tol) << a.matrix() << "\nvs\n" << b.matrix();
}

TEST(DatasetsReplica, DefaultIntrinsicsAndDepthScale) {
  TempDir dir;
  // The NICE-SLAM defaults are for 1200x680 images; write two such frames.
  const auto poses = test::write_replica(dir.path(), 2, 1200, 680);
  auto src = open_dataset(dir.path(), "replica");
  ASSERT_TRUE(src.ok()) << src.status().message();
  const PinholeCamera& c = (*src)->camera();
  EXPECT_EQ(c.width, 1200);
  EXPECT_EQ(c.height, 680);
  EXPECT_EQ(c.fx, 600.0);
  EXPECT_EQ(c.fy, 600.0);
  EXPECT_EQ(c.cx, 599.5);
  EXPECT_EQ(c.cy, 339.5);
  EXPECT_EQ((*src)->depth_scale(), 6553.5);
  auto f = (*src)->frame(1);
  ASSERT_TRUE(f.ok()) << f.status().message();
  // Raw value at (x, y) is 1 + x + 100 y + 5000: metres = raw / 6553.5.
  EXPECT_FLOAT_EQ(f->depth_m.at(7, 3), (1 + 7 + 300 + 5000) / 6553.5f);
  EXPECT_EQ(f->depth_m.width, 1200);
  expect_pose_near(f->world_from_cam_gt, poses[1], 1e-9);
}

TEST(DatasetsReplica, CamJsonOverridesDefaults) {
  TempDir dir;
  const int w = 32, h = 24;
  const auto poses = test::write_replica(dir.path(), 3, w, h, 7);
  test::write_text(dir.file("cam.json"), test::cam_json(w, h, 30, 31, 15.5, 11.5, 1000.0));
  auto src = open_dataset(dir.path(), "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_EQ((*src)->type_name(), "replica");  // no mesh.ply: plain Replica
  EXPECT_EQ((*src)->size(), 3u);
  EXPECT_EQ((*src)->camera().width, w);
  EXPECT_EQ((*src)->camera().fy, 31.0);
  EXPECT_EQ((*src)->depth_scale(), 1000.0);
  EXPECT_TRUE((*src)->has_ground_truth());
  for (size_t i = 0; i < 3; ++i) {
    auto f = (*src)->frame(i);
    ASSERT_TRUE(f.ok()) << f.status().message();
    EXPECT_EQ(f->index, static_cast<int>(i));
    EXPECT_DOUBLE_EQ(f->timestamp, i / 30.0);
    EXPECT_DOUBLE_EQ((*src)->timestamp(i), i / 30.0);
    EXPECT_TRUE(f->has_gt_pose && f->gt_pose_valid);
    expect_pose_near(f->world_from_cam_gt, poses[i], 1e-9);
    expect_pose_near((*src)->gt_pose(i).world_from_cam, poses[i], 1e-9);
    for (int y = 0; y < h; y += 5)
      for (int x = 0; x < w; x += 7)
        EXPECT_FLOAT_EQ(f->depth_m.at(x, y), test::raw_depth_value(x, y, i) / 1000.0f);
    const auto rgb = test::frame_rgb(i);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(f->color.at(10, 10, k), rgb[k] / 255.0f, 3.0f / 255.0f);
  }
  const Trajectory gt = ground_truth_trajectory(**src);
  ASSERT_EQ(gt.size(), 3u);
  expect_pose_near(gt.world_from_cam[2], poses[2], 1e-9);
}

TEST(DatasetsReplica, OptionsOverrideCamJson) {
  TempDir dir;
  test::write_replica(dir.path(), 2, 32, 24);
  test::write_text(dir.file("cam.json"), test::cam_json(32, 24, 30, 30, 15.5, 11.5, 1000.0));
  DatasetOptions opt;
  PinholeCamera cam;
  cam.width = 32;
  cam.height = 24;
  cam.fx = cam.fy = 50;
  cam.cx = 16;
  cam.cy = 12;
  opt.intrinsics = cam;
  opt.depth_scale = 2000.0;
  auto src = open_dataset(dir.path(), "replica", opt);
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_EQ((*src)->camera().fx, 50.0);
  EXPECT_EQ((*src)->depth_scale(), 2000.0);
  auto f = (*src)->frame(0);
  ASSERT_TRUE(f.ok());
  EXPECT_FLOAT_EQ(f->depth_m.at(3, 4), test::raw_depth_value(3, 4, 0) / 2000.0f);
}

TEST(DatasetsReplica, ResizeThenCropMatchesIndependentResampling) {
  TempDir dir;
  const int w = 32, h = 24, edge = 2;
  test::write_replica(dir.path(), 1, w, h);
  const double fx = 30, fy = 28, cx = 15.5, cy = 11.5;
  test::write_text(dir.file("cam.json"), test::cam_json(w, h, fx, fy, cx, cy, 1000.0));
  DatasetOptions opt;
  opt.resize_width = 16;
  opt.resize_height = 12;
  opt.crop_edge = edge;
  auto src = open_dataset(dir.path(), "replica", opt);
  ASSERT_TRUE(src.ok()) << src.status().message();
  const PinholeCamera& c = (*src)->camera();
  // Halving keeps pixel centres consistent: c' = (c + 0.5) / 2 - 0.5; the crop shifts by edge.
  EXPECT_EQ(c.width, 16 - 2 * edge);
  EXPECT_EQ(c.height, 12 - 2 * edge);
  EXPECT_DOUBLE_EQ(c.fx, fx / 2);
  EXPECT_DOUBLE_EQ(c.fy, fy / 2);
  EXPECT_DOUBLE_EQ(c.cx, (cx + 0.5) / 2 - 0.5 - edge);
  EXPECT_DOUBLE_EQ(c.cy, (cy + 0.5) / 2 - 0.5 - edge);
  auto f = (*src)->frame(0);
  ASSERT_TRUE(f.ok()) << f.status().message();
  ASSERT_EQ(f->depth_m.width, c.width);
  ASSERT_EQ(f->color.height, c.height);
  // Nearest-neighbour halving takes source pixel (2x, 2y); then the crop offsets by edge.
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x)
      ASSERT_FLOAT_EQ(f->depth_m.at(x, y), test::raw_depth_value(2 * (x + edge), 2 * (y + edge), 0) / 1000.0f)
          << x << "," << y;
}

TEST(DatasetsReplica, NonFinitePoseIsFlaggedAndCounted) {
  TempDir dir;
  test::write_replica(dir.path(), 3, 32, 24);
  test::write_text(dir.file("cam.json"), test::cam_json(32, 24, 30, 30, 15.5, 11.5, 1000.0));
  // Replace the second pose with -inf entries (lost tracking).
  auto poses = test::make_poses(3, 1);
  Trajectory t;
  for (int i = 0; i < 3; ++i) t.push_back(i, poses[i]);
  t.world_from_cam[1].matrix().setConstant(-std::numeric_limits<double>::infinity());
  ASSERT_TRUE(write_trajectory(dir.file("traj.txt"), t, TrajectoryFormat::kReplica).ok());
  auto src = open_dataset(dir.path(), "replica");
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_EQ((*src)->size(), 3u);
  EXPECT_EQ((*src)->summary().invalid_pose_count, 1u);
  EXPECT_TRUE((*src)->gt_pose(1).present);
  EXPECT_FALSE((*src)->gt_pose(1).valid);
  EXPECT_TRUE((*src)->gt_pose(2).valid);
  auto f = (*src)->frame(1);
  ASSERT_TRUE(f.ok());
  EXPECT_TRUE(f->has_gt_pose);
  EXPECT_FALSE(f->gt_pose_valid);
}

TEST(DatasetsReplica, MaxFramesTruncates) {
  TempDir dir;
  test::write_replica(dir.path(), 4, 32, 24);
  test::write_text(dir.file("cam.json"), test::cam_json(32, 24, 30, 30, 15.5, 11.5, 1000.0));
  DatasetOptions opt;
  opt.max_frames = 2;
  auto src = open_dataset(dir.path(), "replica", opt);
  ASSERT_TRUE(src.ok());
  EXPECT_EQ((*src)->size(), 2u);
  EXPECT_EQ((*src)->summary().truncated_frames, 2u);
  EXPECT_FALSE((*src)->frame(2).ok());
  EXPECT_TRUE(Contains((*src)->frame(2).status().message(), "out of range"));
}

TEST(DatasetsSynthetic, DetectedWithMeshAndBounds) {
  TempDir dir;
  test::write_replica(dir.path(), 2, 32, 24);
  test::write_text(dir.file("cam.json"), test::cam_json(32, 24, 30, 30, 15.5, 11.5, 5000.0));
  test::write_text(dir.file("mesh.ply"), "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n");
  test::write_text(dir.file("bounds.json"), "{\"min\": [0, 0, 0], \"max\": [1, 1, 1]}\n");
  auto type = detect_dataset_type(dir.path());
  ASSERT_TRUE(type.ok());
  EXPECT_EQ(*type, DatasetType::kSynthetic);
  auto src = open_dataset(dir.path(), "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_EQ((*src)->type_name(), "synthetic");
  EXPECT_EQ((*src)->depth_scale(), 5000.0);
  EXPECT_EQ((*src)->summary().mesh_path, dir.file("mesh.ply"));
  EXPECT_EQ((*src)->summary().bounds_path, dir.file("bounds.json"));
  auto f = (*src)->frame(1);
  ASSERT_TRUE(f.ok());
  EXPECT_FLOAT_EQ(f->depth_m.at(5, 6), test::raw_depth_value(5, 6, 1) / 5000.0f);
}

TEST(DatasetsSynthetic, RequiresCamJson) {
  TempDir dir;
  test::write_replica(dir.path(), 2, 32, 24);
  auto src = open_dataset(dir.path(), "synthetic");
  ASSERT_FALSE(src.ok());
  EXPECT_TRUE(Contains(src.status().message(), "cam.json"));
}

TEST(DatasetsReplica, CamJsonUnknownKeyIsWarnedAndDistortionRead) {
  TempDir dir;
  test::write_text(dir.file("cam.json"),
                   "{\"width\": 32, \"height\": 24, \"fx\": 30, \"fy\": 30, \"cx\": 15.5, \"cy\": 11.5, "
                   "\"k1\": 0.1, \"p2\": -0.01, \"scene\": \"room\"}");
  auto cam = read_cam_json(dir.file("cam.json"));
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  EXPECT_EQ(cam->camera.distortion.k1, 0.1);
  EXPECT_EQ(cam->camera.distortion.p2, -0.01);
  EXPECT_FALSE(cam->depth_scale.has_value());
  ASSERT_EQ(cam->unknown_keys.size(), 1u);
  EXPECT_EQ(cam->unknown_keys[0], "scene");
}

// Found by fuzz_cam_json: a size beyond int was cast (undefined behaviour) before any check.
TEST(DatasetsReplica, CamJsonSizeOutOfRangeIsAnError) {
  TempDir dir;
  const std::string rest = ", \"fx\": 525, \"fy\": 525, \"cx\": 319.5, \"cy\": 239.5}";
  test::write_text(dir.file("huge.json"), "{\"width\": 1e10, \"height\": 480" + rest);
  auto huge = read_cam_json(dir.file("huge.json"));
  ASSERT_FALSE(huge.ok());
  EXPECT_EQ(huge.status().message(),
            dir.file("huge.json") + ": width and height must be in [1, 100000] pixels, got 1e+10 x 480");
  test::write_text(dir.file("zero.json"), "{\"width\": 640, \"height\": -3" + rest);
  auto zero = read_cam_json(dir.file("zero.json"));
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.status().message(),
            dir.file("zero.json") + ": width and height must be in [1, 100000] pixels, got 640 x -3");
}

// Found by fuzz_cam_json: a number beyond double threw json's out_of_range, which nothing caught
// (std::terminate).
TEST(DatasetsReplica, CamJsonNumberOverflowIsAnError) {
  TempDir dir;
  test::write_text(dir.file("cam.json"), "{\"width\": 640, \"height\": 480, \"fx\": 1e400}");
  auto cam = read_cam_json(dir.file("cam.json"));
  ASSERT_FALSE(cam.ok());
  // The key is named (issue 16: a non-finite value names the file and the key).
  EXPECT_EQ(cam.status().message(), dir.file("cam.json") +
                                        ": key 'fx': number out of range (expected a finite number): "
                                        "[json.exception.out_of_range.406] number overflow parsing '1e400'");
}

TEST(DatasetsDetect, EachLayout) {
  TempDir tum, scannet, replica, none;
  test::write_text(tum.file("rgb.txt"), "# empty\n");
  std::filesystem::create_directories(scannet.file("color"));
  std::filesystem::create_directories(scannet.file("pose"));
  std::filesystem::create_directories(replica.file("results"));
  test::write_text(replica.file("traj.txt"), "");
  EXPECT_EQ(*detect_dataset_type(tum.path()), DatasetType::kTum);
  EXPECT_EQ(*detect_dataset_type(scannet.path()), DatasetType::kScanNet);
  EXPECT_EQ(*detect_dataset_type(replica.path()), DatasetType::kReplica);
  auto bad = detect_dataset_type(none.path());
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(Contains(bad.status().message(), none.path()));
  EXPECT_TRUE(Contains(bad.status().message(), "rgb.txt"));
  DatasetType t;
  EXPECT_FALSE(parse_dataset_type("kitti", &t));
  for (auto k : {DatasetType::kReplica, DatasetType::kTum, DatasetType::kScanNet, DatasetType::kSynthetic}) {
    ASSERT_TRUE(parse_dataset_type(to_string(k), &t));
    EXPECT_EQ(t, k);
  }
}

}  // namespace
}  // namespace unislam
