// ScanNet loader: integer file ordering, colour resized to the depth size, -inf poses flagged,
// intrinsics from intrinsic_depth.txt, edge crop.
#include <gtest/gtest.h>

#include "datasets/dataset.h"
#include "datasets/scannet.h"
#include "tests/datasets/fixtures.h"

namespace unislam {
namespace {
using test::Contains;
using test::TempDir;


using test::kDh;
using test::kDw;
using test::write_scannet;

TEST(DatasetsScanNet, LoadsWithInvalidPoseFlagged) {
  TempDir dir("scene0000_00");
  const auto poses = write_scannet(dir.path(), 12, 5);
  auto src = open_dataset(dir.path(), "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_EQ((*src)->type_name(), "scannet");
  ASSERT_EQ((*src)->size(), 12u);
  const PinholeCamera& c = (*src)->camera();
  EXPECT_EQ(c.width, kDw);
  EXPECT_EQ(c.height, kDh);
  EXPECT_EQ(c.fx, 28.5);
  EXPECT_EQ(c.fy, 29.5);
  EXPECT_EQ(c.cx, 15.75);
  EXPECT_EQ(c.cy, 11.25);
  EXPECT_EQ((*src)->depth_scale(), 1000.0);
  EXPECT_EQ((*src)->summary().invalid_pose_count, 1u);
  EXPECT_EQ((*src)->summary().gt_pose_count, 12u);
  EXPECT_TRUE((*src)->gt_pose(5).present);
  EXPECT_FALSE((*src)->gt_pose(5).valid);
  for (size_t i : {0u, 5u, 9u, 10u, 11u}) {
    auto f = (*src)->frame(i);
    ASSERT_TRUE(f.ok()) << f.status().message();
    // Integer order: frame i is i.png, not the i-th name in lexicographic order.
    EXPECT_TRUE(Contains(f->depth_path, "/depth/" + std::to_string(i) + ".png"));
    EXPECT_FLOAT_EQ(f->depth_m.at(4, 3), test::raw_depth_value(4, 3, i) / 1000.0f);
    ASSERT_EQ(f->color.width, kDw);
    ASSERT_EQ(f->color.height, kDh);
    const auto rgb = test::frame_rgb(i);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(f->color.at(16, 12, k), rgb[k] / 255.0f, 3.0f / 255.0f);
    EXPECT_EQ(f->gt_pose_valid, i != 5);
    if (i != 5) {
      EXPECT_LT((f->world_from_cam_gt.matrix() - poses[i].matrix()).cwiseAbs().maxCoeff(), 1e-9);
    } else {
      EXPECT_FALSE(is_finite(f->world_from_cam_gt));
    }
  }
}

TEST(DatasetsScanNet, EdgeCropShiftsPrincipalPointAndPixels) {
  TempDir dir;
  write_scannet(dir.path(), 2, -1);
  DatasetOptions opt;
  opt.crop_edge = 3;
  auto src = open_dataset(dir.path(), "scannet", opt);
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_EQ((*src)->camera().width, kDw - 6);
  EXPECT_EQ((*src)->camera().cx, 15.75 - 3);
  EXPECT_EQ((*src)->summary().invalid_pose_count, 0u);
  auto f = (*src)->frame(1);
  ASSERT_TRUE(f.ok());
  EXPECT_FLOAT_EQ(f->depth_m.at(0, 0), test::raw_depth_value(3, 3, 1) / 1000.0f);
  EXPECT_FLOAT_EQ(f->depth_m.at(25, 17), test::raw_depth_value(28, 20, 1) / 1000.0f);
}

TEST(DatasetsScanNet, FramesSubfolderAsNiceSlamKeepsIt) {
  TempDir dir("scene0001_00");
  write_scannet(dir.file("frames"), 3, 1);
  auto type = detect_dataset_type(dir.path());
  ASSERT_TRUE(type.ok()) << type.status().message();
  EXPECT_EQ(*type, DatasetType::kScanNet);
  auto src = open_dataset(dir.path(), "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_EQ((*src)->size(), 3u);
  EXPECT_EQ((*src)->summary().invalid_pose_count, 1u);
  EXPECT_EQ((*src)->camera().fx, 28.5);
  auto f = (*src)->frame(2);
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_TRUE(Contains(f->depth_path, "/frames/depth/2.png"));
}

TEST(DatasetsScanNet, MatrixReaderErrors) {
  TempDir dir;
  test::write_text(dir.file("a.txt"), "1 0 0 0\n0 1 0 0\n0 0 1 x\n0 0 0 1\n");
  auto m = read_matrix4(dir.file("a.txt"));
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.status().message(), dir.file("a.txt") + ":3"));
  test::write_text(dir.file("b.txt"), "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  m = read_matrix4(dir.file("b.txt"));
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.status().message(), "4 rows"));
  test::write_text(dir.file("c.txt"), "1 0 0\n");
  m = read_matrix4(dir.file("c.txt"));
  ASSERT_FALSE(m.ok());
  EXPECT_TRUE(Contains(m.status().message(), "c.txt:1"));
}

// A finite pose that is not rigid (here a rotation scaled by 2) is an error naming the file;
// -inf poses stay data (LoadsWithInvalidPoseFlagged).
TEST(DatasetsScanNet, NonRigidPoseIsAnError) {
  TempDir dir("scene0001_00");
  test::write_scannet(dir.path(), 3, -1);
  test::write_text(dir.file("pose/1.txt"), "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n");
  auto src = open_dataset(dir.path(), "scannet");
  ASSERT_FALSE(src.ok());
  EXPECT_EQ(src.status().message(),
            dir.file("pose/1.txt") + ": the rotation block is not a rotation (max |R^T R - I| = 3, det R = 8; "
                                     "expected R^T R = I within 0.001 and det R = 1: is the matrix scaled, mirrored "
                                     "or column-major?)");
}

}  // namespace
}  // namespace unislam
