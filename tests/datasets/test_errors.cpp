// Bad input: every failure is a Status whose message names the offending file (and line) and
// what was expected; nothing crashes.
#include <gtest/gtest.h>

#include "datasets/dataset.h"
#include "tests/datasets/fixtures.h"

namespace unislam {
namespace {
using test::Contains;
using test::TempDir;

// A valid 32x24 Replica folder with cam.json.
void write_small_replica(const TempDir& dir, int n = 3) {
  test::write_replica(dir.path(), n, 32, 24);
  test::write_text(dir.file("cam.json"), test::cam_json(32, 24, 30, 30, 15.5, 11.5, 1000.0));
}

std::string open_error(const std::string& root, const std::string& type, const DatasetOptions& opt = {}) {
  auto src = open_dataset(root, type, opt);
  EXPECT_FALSE(src.ok()) << "expected an error opening " << root;
  return src.ok() ? "" : src.status().message();
}

TEST(DatasetsErrors, MissingFolder) {
  TempDir dir;
  const std::string root = dir.file("does_not_exist");
  for (const char* type : {"replica", "tum", "scannet", "synthetic", "auto"}) {
    const std::string msg = open_error(root, type);
    EXPECT_TRUE(Contains(msg, root)) << type;
    EXPECT_TRUE(Contains(msg, "not found")) << type;
  }
}

TEST(DatasetsErrors, ReplicaMissingResultsAndTraj) {
  TempDir dir;
  EXPECT_TRUE(Contains(open_error(dir.path(), "replica"), dir.file("results")));
  write_small_replica(dir);
  std::filesystem::remove(dir.file("traj.txt"));
  const std::string msg = open_error(dir.path(), "replica");
  EXPECT_TRUE(Contains(msg, dir.file("traj.txt")));
  EXPECT_TRUE(Contains(msg, "4x4"));
}

TEST(DatasetsErrors, ReplicaPoseCountMismatch) {
  TempDir dir;
  write_small_replica(dir, 3);
  test::write_replica_traj(dir.file("traj.txt"), test::make_poses(2, 1));
  const std::string msg = open_error(dir.path(), "replica");
  EXPECT_TRUE(Contains(msg, dir.file("traj.txt")));
  EXPECT_TRUE(Contains(msg, "has 2 poses"));
  EXPECT_TRUE(Contains(msg, "3 frames"));
}

TEST(DatasetsErrors, ReplicaColourDepthCountMismatchNamesMissingFile) {
  TempDir dir;
  write_small_replica(dir, 3);
  std::filesystem::remove(dir.file("results/depth000001.png"));
  const std::string msg = open_error(dir.path(), "replica");
  EXPECT_TRUE(Contains(msg, dir.file("results/depth000001.png")));
  EXPECT_TRUE(Contains(msg, "depth image of frame 1"));
  // With allow_missing_files the gap is listed and only that frame fails to read.
  DatasetOptions opt;
  opt.allow_missing_files = true;
  auto src = open_dataset(dir.path(), "replica", opt);
  ASSERT_TRUE(src.ok()) << src.status().message();
  ASSERT_EQ((*src)->summary().missing_files.size(), 1u);
  EXPECT_EQ((*src)->summary().missing_files[0], dir.file("results/depth000001.png"));
  EXPECT_TRUE((*src)->frame(0).ok());
  auto f = (*src)->frame(1);
  ASSERT_FALSE(f.ok());
  EXPECT_TRUE(Contains(f.status().message(), "depth000001.png"));
}

TEST(DatasetsErrors, ReplicaMalformedTrajectoryLine) {
  TempDir dir;
  write_small_replica(dir, 2);
  test::write_text(dir.file("traj.txt"), "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n1 0 0 0 0 1 0 0 0 0 1\n");
  const std::string msg = open_error(dir.path(), "replica");
  EXPECT_TRUE(Contains(msg, dir.file("traj.txt") + ":2"));
  EXPECT_TRUE(Contains(msg, "16"));
}

TEST(DatasetsErrors, TruncatedImages) {
  TempDir dir;
  write_small_replica(dir, 3);
  test::truncate_file(dir.file("results/depth000001.png"), 0.5);
  test::truncate_file(dir.file("results/frame000002.jpg"), 0.5);
  test::write_text(dir.file("results/frame000000.jpg"), "");
  auto src = open_dataset(dir.path(), "replica");
  ASSERT_TRUE(src.ok()) << src.status().message();
  for (auto [i, name] : {std::pair<size_t, const char*>{0, "frame000000.jpg"}, {1, "depth000001.png"},
                         {2, "frame000002.jpg"}}) {
    auto f = (*src)->frame(i);
    ASSERT_FALSE(f.ok()) << name;
    EXPECT_TRUE(Contains(f.status().message(), dir.file(std::string("results/") + name)));
  }
}

TEST(DatasetsErrors, SlightlyTruncatedImagesOfRealisticSize) {
  // A file cut near its end (a half-finished copy) must be refused, not decoded into a partly
  // grey image. Noise keeps the files large enough that the cut hits image data.
  TempDir dir;
  const int w = 320, h = 240;
  test::write_replica(dir.path(), 2, w, h);
  test::write_text(dir.file("cam.json"), test::cam_json(w, h, 300, 300, 159.5, 119.5, 1000.0));
  ImageU8 noise(w, h, 3);
  Rng rng(9);
  for (auto& v : noise.data) v = static_cast<uint8_t>(rng.uniform() * 255);
  ASSERT_TRUE(write_rgb8(dir.file("results/frame000000.jpg"), noise).ok());
  ImageU16 depth_noise(w, h, 1);
  for (auto& v : depth_noise.data) v = static_cast<uint16_t>(1 + rng.uniform() * 60000);
  ASSERT_TRUE(write_u16(dir.file("results/depth000001.png"), depth_noise).ok());
  auto src = open_dataset(dir.path(), "replica");
  ASSERT_TRUE(src.ok()) << src.status().message();
  ASSERT_TRUE((*src)->frame(0).ok());
  ASSERT_TRUE((*src)->frame(1).ok());
  test::truncate_file(dir.file("results/frame000000.jpg"), 0.95);
  test::truncate_file(dir.file("results/depth000001.png"), 0.999);
  auto f0 = (*src)->frame(0);
  ASSERT_FALSE(f0.ok());
  EXPECT_TRUE(Contains(f0.status().message(), dir.file("results/frame000000.jpg")));
  auto f1 = (*src)->frame(1);
  ASSERT_FALSE(f1.ok());
  EXPECT_TRUE(Contains(f1.status().message(), dir.file("results/depth000001.png")));
}

TEST(DatasetsErrors, ColourDepthSizeMismatch) {
  TempDir dir;
  write_small_replica(dir, 2);
  ASSERT_TRUE(write_rgb8(dir.file("results/frame000001.jpg"), test::uniform_rgb(30, 24, 1)).ok());
  auto src = open_dataset(dir.path(), "replica");
  ASSERT_TRUE(src.ok());
  auto f = (*src)->frame(1);
  ASSERT_FALSE(f.ok());
  EXPECT_TRUE(Contains(f.status().message(), dir.file("results/frame000001.jpg")));
  EXPECT_TRUE(Contains(f.status().message(), "30x24"));
  // Depth that does not match the intrinsics' size.
  ASSERT_TRUE(write_u16(dir.file("results/depth000000.png"), test::coded_depth(32, 20, 0)).ok());
  f = (*src)->frame(0);
  ASSERT_FALSE(f.ok());
  EXPECT_TRUE(Contains(f.status().message(), dir.file("results/depth000000.png")));
  EXPECT_TRUE(Contains(f.status().message(), "expected 32x24"));
}

TEST(DatasetsErrors, CamJsonProblems) {
  TempDir dir;
  write_small_replica(dir, 2);
  test::write_text(dir.file("cam.json"), "{\"width\": 32, \"height\": 24, \"fx\": 30");
  std::string msg = open_error(dir.path(), "replica");
  EXPECT_TRUE(Contains(msg, dir.file("cam.json")));
  EXPECT_TRUE(Contains(msg, "invalid JSON"));
  test::write_text(dir.file("cam.json"), "{\"width\": 32, \"height\": 24, \"fx\": 30, \"fy\": 30, \"cx\": 15}");
  msg = open_error(dir.path(), "replica");
  EXPECT_TRUE(Contains(msg, dir.file("cam.json")));
  EXPECT_TRUE(Contains(msg, "'cy'"));
  test::write_text(dir.file("cam.json"), "{\"width\": 32, \"height\": 24, \"fx\": \"a\", \"fy\": 30, \"cx\": 15, \"cy\": 1}");
  EXPECT_TRUE(Contains(open_error(dir.path(), "replica"), "'fx' must be a number"));
  test::write_text(dir.file("cam.json"), "{\"width\": 32, \"height\": 24, \"fx\": -3, \"fy\": 30, \"cx\": 15, \"cy\": 1}");
  EXPECT_TRUE(Contains(open_error(dir.path(), "replica"), dir.file("cam.json")));
}

TEST(DatasetsErrors, TumBadLists) {
  TempDir dir("rgbd_dataset_freiburg1_bad");
  test::write_text(dir.file("rgb.txt"), "1.0 rgb/1.png\n");
  std::string msg = open_error(dir.path(), "auto");
  EXPECT_TRUE(Contains(msg, dir.file("depth.txt")));  // depth.txt missing
  test::write_text(dir.file("depth.txt"), "1.0 depth/1.png\n");
  test::write_text(dir.file("rgb.txt"), "# rgb\n1.0 rgb/1.png\n1.1 rgb/2.png\nnot-a-time rgb/3.png\n");
  msg = open_error(dir.path(), "tum");
  EXPECT_TRUE(Contains(msg, dir.file("rgb.txt") + ":4"));
  EXPECT_TRUE(Contains(msg, "timestamp filename"));
  test::write_text(dir.file("rgb.txt"), "1.0 rgb/1.png\n");
  test::write_text(dir.file("groundtruth.txt"), "1.0 0 0 0 0 0 0 1\n1.1 0 0 0 0 0 1\n");
  msg = open_error(dir.path(), "tum");
  EXPECT_TRUE(Contains(msg, dir.file("groundtruth.txt") + ":2"));
  // Listed images that do not exist.
  test::write_text(dir.file("groundtruth.txt"), "1.0 0 0 0 0 0 0 1\n");
  msg = open_error(dir.path(), "tum");
  EXPECT_TRUE(Contains(msg, dir.file("rgb/1.png")));
  // Nothing associates.
  test::write_text(dir.file("depth.txt"), "5.0 depth/1.png\n");
  msg = open_error(dir.path(), "tum");
  EXPECT_TRUE(Contains(msg, dir.file("rgb.txt")));
  EXPECT_TRUE(Contains(msg, "within"));
}

TEST(DatasetsErrors, ScanNetProblems) {
  TempDir dir;
  for (const char* d : {"color", "depth", "pose", "intrinsic"}) std::filesystem::create_directories(dir.file(d));
  for (int i = 0; i < 3; ++i) {
    const std::string s = std::to_string(i);
    ASSERT_TRUE(write_rgb8(dir.file("color/" + s + ".jpg"), test::uniform_rgb(32, 24, i)).ok());
    ASSERT_TRUE(write_u16(dir.file("depth/" + s + ".png"), test::coded_depth(32, 24, i)).ok());
    test::write_text(dir.file("pose/" + s + ".txt"), "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  }
  // intrinsic_depth.txt missing.
  std::string msg = open_error(dir.path(), "scannet");
  EXPECT_TRUE(Contains(msg, dir.file("intrinsic/intrinsic_depth.txt")));
  test::write_text(dir.file("intrinsic/intrinsic_depth.txt"), "30 0 15.5 0\n0 30 11.5 0\n0 0 1 0\n0 0 0 1\n");
  ASSERT_TRUE(open_dataset(dir.path(), "scannet").ok());
  // A malformed pose file names file and line.
  test::write_text(dir.file("pose/1.txt"), "1 0 0 0\n0 1 0 zero\n0 0 1 0\n0 0 0 1\n");
  msg = open_error(dir.path(), "scannet");
  EXPECT_TRUE(Contains(msg, dir.file("pose/1.txt") + ":2"));
  // A missing pose is a count mismatch naming the pose folder.
  std::filesystem::remove(dir.file("pose/1.txt"));
  msg = open_error(dir.path(), "scannet");
  EXPECT_TRUE(Contains(msg, dir.file("pose")));
  EXPECT_TRUE(Contains(msg, "2 pose files"));
  // Missing folder.
  std::filesystem::remove_all(dir.file("depth"));
  msg = open_error(dir.path(), "scannet");
  EXPECT_TRUE(Contains(msg, dir.file("depth")));
}

TEST(DatasetsErrors, OptionValidationNamesTheField) {
  TempDir dir;
  write_small_replica(dir, 1);
  DatasetOptions opt;
  opt.depth_scale = -1.0;
  EXPECT_TRUE(Contains(open_error(dir.path(), "replica", opt), "depth_scale"));
  opt = {};
  opt.resize_width = 10;
  EXPECT_TRUE(Contains(open_error(dir.path(), "replica", opt), "resize"));
  opt = {};
  opt.tum_max_time_diff_s = 0;
  EXPECT_TRUE(Contains(open_error(dir.path(), "replica", opt), "tum_max_time_diff_s"));
  opt = {};
  opt.crop_edge = 12;  // 24 rows - 2 * 12 = nothing left
  EXPECT_TRUE(Contains(open_error(dir.path(), "replica", opt), "crop_edge"));
  opt = {};
  opt.max_frames = -2;
  EXPECT_TRUE(Contains(open_error(dir.path(), "replica", opt), "max_frames"));
  EXPECT_TRUE(Contains(open_error(dir.path(), "kitti"), "unknown dataset type 'kitti'"));
}

}  // namespace
}  // namespace unislam
