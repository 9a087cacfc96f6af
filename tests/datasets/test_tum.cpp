// TUM RGB-D loader: association with jittered timestamps against a brute-force nearest search,
// dropped frames, missing ground truth, calibration from the folder name, undistortion.
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "datasets/dataset.h"
#include "datasets/tum.h"
#include "tests/datasets/fixtures.h"

namespace unislam {
namespace {
using test::Contains;
using test::TempDir;

constexpr int kW = 32, kH = 24;

PinholeCamera small_camera() {
  PinholeCamera c;
  c.width = kW;
  c.height = kH;
  c.fx = c.fy = 20;
  c.cx = 15.5;
  c.cy = 11.5;
  return c;
}

struct TumFixture {
  std::vector<double> rgb_t, depth_t, gt_t;
  std::vector<std::string> rgb_files, depth_files;
  std::vector<SE3d> gt_poses;
};

std::string stamp_name(const std::string& dir, double t) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%s/%.6f.png", dir.c_str(), t);
  return buf;
}

// Six frames at ~30 Hz with jittered timestamps (depth listed in reverse order), then one RGB
// frame with no depth nearby and one RGB+depth frame after the ground truth ends.
TumFixture write_tum(const std::string& root, bool with_gt, uint64_t seed = 3) {
  TumFixture fx;
  Rng rng(seed);
  std::filesystem::create_directories(root + "/rgb");
  std::filesystem::create_directories(root + "/depth");
  for (int i = 0; i < 6; ++i) {
    const double t = 10.0 + i / 30.0 + rng.uniform(-0.003, 0.003);
    fx.rgb_t.push_back(t);
    fx.depth_t.push_back(t + rng.uniform(-0.008, 0.008));
  }
  fx.rgb_t.push_back(12.0);  // no depth within 0.08 s
  fx.rgb_t.push_back(13.0);  // depth at 13.01, but ground truth ends at 10.5
  fx.depth_t.push_back(13.01);
  for (size_t i = 0; i < fx.rgb_t.size(); ++i) fx.rgb_files.push_back(stamp_name("rgb", fx.rgb_t[i]));
  for (size_t i = 0; i < fx.depth_t.size(); ++i) fx.depth_files.push_back(stamp_name("depth", fx.depth_t[i]));
  std::string rgb_txt = "# color images\n# file: 'test'\n# timestamp filename\n", depth_txt = "# depth\n";
  for (size_t i = 0; i < fx.rgb_t.size(); ++i) {
    char line[128];
    std::snprintf(line, sizeof(line), "%.6f %s\n", fx.rgb_t[i], fx.rgb_files[i].c_str());
    rgb_txt += line;
    EXPECT_TRUE(write_rgb8(root + "/" + fx.rgb_files[i], test::uniform_rgb(kW, kH, i)).ok());
  }
  for (size_t k = fx.depth_t.size(); k-- > 0;) {  // reverse order: the loader must sort
    char line[128];
    std::snprintf(line, sizeof(line), "%.6f %s\n", fx.depth_t[k], fx.depth_files[k].c_str());
    depth_txt += line;
    EXPECT_TRUE(write_u16(root + "/" + fx.depth_files[k], test::coded_depth(kW, kH, k)).ok());
  }
  test::write_text(root + "/rgb.txt", rgb_txt);
  test::write_text(root + "/depth.txt", depth_txt);
  if (with_gt) {
    const auto poses = test::make_poses(61, seed + 1);
    std::string gt = "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
    for (int k = 0; k <= 60; ++k) {
      const double t = 9.9 + 0.01 * k + rng.uniform(-0.002, 0.002);
      fx.gt_t.push_back(t);
      fx.gt_poses.push_back(poses[k]);
      gt += test::tum_line(t, poses[k]);
    }
    test::write_text(root + "/groundtruth.txt", gt);
  }
  return fx;
}

// Brute-force nearest index in `times`, or -1 when none is within max_dt.
long nearest(const std::vector<double>& times, double t, double max_dt) {
  long best = -1;
  for (size_t k = 0; k < times.size(); ++k)
    if (best < 0 || std::abs(times[k] - t) < std::abs(times[best] - t)) best = static_cast<long>(k);
  return best >= 0 && std::abs(times[best] - t) < max_dt ? best : -1;
}

void expect_pose_near(const SE3d& a, const SE3d& b, double tol) {
  EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), tol) << a.matrix() << "\nvs\n" << b.matrix();
}

TEST(DatasetsTum, JitteredAssociationMatchesBruteForce) {
  TempDir dir("rgbd_dataset_freiburg2_test");
  const TumFixture fx = write_tum(dir.path(), true);
  DatasetOptions opt;
  opt.intrinsics = small_camera();
  opt.tum_first_pose_identity = false;
  auto src = open_dataset(dir.path(), "auto", opt);
  ASSERT_TRUE(src.ok()) << src.status().message();
  const auto& s = (*src)->summary();
  EXPECT_EQ(s.type, "tum");
  EXPECT_EQ(s.listed_frames, 8u);
  EXPECT_EQ((*src)->size(), 6u);
  EXPECT_EQ(s.dropped_frames, 2u);
  EXPECT_EQ(s.dropped_no_depth, 1u);
  EXPECT_EQ(s.dropped_no_pose, 1u);
  EXPECT_EQ((*src)->depth_scale(), 5000.0);
  EXPECT_TRUE((*src)->has_ground_truth());
  for (size_t i = 0; i < 6; ++i) {
    auto f = (*src)->frame(i);
    ASSERT_TRUE(f.ok()) << f.status().message();
    EXPECT_DOUBLE_EQ(f->timestamp, std::stod(fx.rgb_files[i].substr(4)));
    EXPECT_EQ(f->color_path, dir.path() + "/" + fx.rgb_files[i]);
    // Each frame's own depth image (written with its index encoded in the values).
    EXPECT_EQ(f->depth_path, dir.path() + "/" + fx.depth_files[i]);
    EXPECT_FLOAT_EQ(f->depth_m.at(3, 2), test::raw_depth_value(3, 2, i) / 5000.0f);
    const long k = nearest(fx.gt_t, f->timestamp, 0.08);
    ASSERT_GE(k, 0);
    ASSERT_TRUE(f->has_gt_pose && f->gt_pose_valid);
    expect_pose_near(f->world_from_cam_gt, fx.gt_poses[k], 1e-6);  // file has 9 decimals
  }
}

TEST(DatasetsTum, FirstPoseIdentityByDefault) {
  TempDir dir("rgbd_dataset_freiburg1_x");
  const TumFixture fx = write_tum(dir.path(), true);
  DatasetOptions opt;
  opt.intrinsics = small_camera();
  auto src = open_dataset(dir.path(), "tum", opt);
  ASSERT_TRUE(src.ok()) << src.status().message();
  const SE3d first = fx.gt_poses[nearest(fx.gt_t, (*src)->timestamp(0), 0.08)];
  expect_pose_near((*src)->gt_pose(0).world_from_cam, SE3d::Identity(), 1e-6);
  for (size_t i = 1; i < (*src)->size(); ++i) {
    const SE3d raw = fx.gt_poses[nearest(fx.gt_t, (*src)->timestamp(i), 0.08)];
    expect_pose_near((*src)->gt_pose(i).world_from_cam, inverse(first) * raw, 1e-6);
  }
}

TEST(DatasetsTum, ToleranceOptionDropsAsBruteForce) {
  TempDir dir("fr3_office");
  const TumFixture fx = write_tum(dir.path(), true, 11);
  for (double tol : {0.004, 0.002, 0.5}) {
    DatasetOptions opt;
    opt.intrinsics = small_camera();
    opt.tum_max_time_diff_s = tol;
    size_t kept = 0;
    for (double t : fx.rgb_t) kept += nearest(fx.depth_t, t, tol) >= 0 && nearest(fx.gt_t, t, tol) >= 0;
    auto src = open_dataset(dir.path(), "tum", opt);
    if (kept == 0) {
      EXPECT_FALSE(src.ok());
      continue;
    }
    ASSERT_TRUE(src.ok()) << src.status().message();
    EXPECT_EQ((*src)->size(), kept) << tol;
    EXPECT_EQ((*src)->summary().dropped_frames, fx.rgb_t.size() - kept) << tol;
  }
}

TEST(DatasetsTum, MissingGroundTruthStillLoads) {
  TempDir dir("rgbd_dataset_freiburg3_nogt");
  write_tum(dir.path(), false);
  DatasetOptions opt;
  opt.intrinsics = small_camera();
  auto src = open_dataset(dir.path(), "tum", opt);
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_FALSE((*src)->has_ground_truth());
  EXPECT_EQ((*src)->size(), 7u);  // the frame after 10.5 s has depth and needs no pose now
  EXPECT_EQ((*src)->summary().dropped_no_depth, 1u);
  EXPECT_EQ((*src)->summary().dropped_no_pose, 0u);
  EXPECT_EQ((*src)->summary().gt_pose_count, 0u);
  EXPECT_FALSE((*src)->gt_pose(0).present);
  EXPECT_TRUE(ground_truth_trajectory(**src).empty());
  auto f = (*src)->frame(6);
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_FALSE(f->has_gt_pose);
}

TEST(DatasetsTum, CamJsonOverridesTheBuiltInCalibration) {
  TempDir dir("rgbd_dataset_freiburg2_cam");
  write_tum(dir.path(), true);
  test::write_text(dir.file("cam.json"), test::cam_json(kW, kH, 21, 22, 15.5, 11.5, 1000.0));
  auto src = open_dataset(dir.path(), "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_EQ((*src)->type_name(), "tum");  // no mesh.ply: a TUM sequence with its own camera
  EXPECT_EQ((*src)->camera().fy, 22.0);
  EXPECT_TRUE((*src)->camera().distortion.is_zero());
  EXPECT_EQ((*src)->depth_scale(), 1000.0);
  auto f = (*src)->frame(0);
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_FLOAT_EQ(f->depth_m.at(1, 1), test::raw_depth_value(1, 1, 0) / 1000.0f);
}

TEST(DatasetsSynthetic, TumLayoutKeepsTheMeshWorldFrame) {
  TempDir dir("synthetic_room");
  const TumFixture fx = write_tum(dir.path(), true);
  test::write_text(dir.file("cam.json"), test::cam_json(kW, kH, 20, 20, 15.5, 11.5, 5000.0));
  test::write_text(dir.file("mesh.ply"), "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n");
  auto type = detect_dataset_type(dir.path());
  ASSERT_TRUE(type.ok());
  EXPECT_EQ(*type, DatasetType::kSynthetic);
  auto src = open_dataset(dir.path(), "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_EQ((*src)->type_name(), "synthetic");
  EXPECT_EQ((*src)->summary().mesh_path, dir.file("mesh.ply"));
  EXPECT_TRUE((*src)->summary().warnings.empty());
  EXPECT_EQ((*src)->camera().fx, 20.0);
  ASSERT_EQ((*src)->size(), 6u);
  // Poses as written (the mesh's world frame), even with tum_first_pose_identity on.
  for (size_t i = 0; i < (*src)->size(); ++i) {
    const long k = nearest(fx.gt_t, (*src)->timestamp(i), 0.08);
    ASSERT_GE(k, 0);
    expect_pose_near((*src)->gt_pose(i).world_from_cam, fx.gt_poses[k], 1e-6);
  }
  std::filesystem::remove(dir.file("cam.json"));
  auto missing = open_dataset(dir.path(), "synthetic");
  ASSERT_FALSE(missing.ok());
  EXPECT_TRUE(Contains(missing.status().message(), dir.file("cam.json")));
}

TEST(DatasetsTum, CalibrationFromFolderName) {
  int seq = 0;
  bool known = false;
  PinholeCamera c = tum_camera_for_folder("/data/rgbd_dataset_freiburg2_xyz", &seq, &known);
  EXPECT_TRUE(known);
  EXPECT_EQ(seq, 2);
  EXPECT_EQ(c.fx, 520.9);
  EXPECT_EQ(c.distortion.k3, 0.9172);
  c = tum_camera_for_folder("/data/fr3_office/", &seq, &known);
  EXPECT_TRUE(known);
  EXPECT_EQ(seq, 3);
  EXPECT_EQ(c.cy, 247.6);
  EXPECT_TRUE(c.distortion.is_zero());
  c = tum_camera_for_folder("/data/rgbd_dataset_freiburg1_desk", &seq, &known);
  EXPECT_EQ(seq, 1);
  EXPECT_EQ(c.distortion.k1, 0.2624);
  c = tum_camera_for_folder("/data/frame_dump", &seq, &known);
  EXPECT_FALSE(known);
  EXPECT_EQ(seq, 1);
  EXPECT_EQ(c.fx, 517.3);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
}

// A folder name that says no freiburg1/2/3 used to get fr1 intrinsics with only a warning;
// now it needs cam.json or explicit intrinsics, and the error says so.
TEST(DatasetsTum, UnknownSequenceNeedsCamJsonOrIntrinsics) {
  TempDir dir("mysequence");
  write_tum(dir.path(), true);
  auto src = open_dataset(dir.path(), "tum");
  ASSERT_FALSE(src.ok());
  EXPECT_EQ(src.status().message(),
            dir.path() + ": the folder name says none of freiburg1, freiburg2, freiburg3 (or fr1, fr2, fr3), so "
                         "the TUM calibration is unknown; expected a cam.json beside rgb.txt (width, height, fx, "
                         "fy, cx, cy) or explicit intrinsics");
  DatasetOptions opt;
  opt.intrinsics = small_camera();
  auto with_option = open_dataset(dir.path(), "tum", opt);
  ASSERT_TRUE(with_option.ok()) << with_option.status().message();
  EXPECT_EQ((*with_option)->camera().fx, 20.0);
  EXPECT_TRUE((*with_option)->frame(0).ok());
  test::write_text(dir.file("cam.json"), test::cam_json(kW, kH, 21, 22, 15.5, 11.5, 5000.0));
  auto with_cam = open_dataset(dir.path(), "tum");
  ASSERT_TRUE(with_cam.ok()) << with_cam.status().message();
  EXPECT_EQ((*with_cam)->camera().fy, 22.0);
  EXPECT_EQ((*with_cam)->summary().intrinsics_source, dir.file("cam.json"));
}

// rgb.txt need not be sorted (the docs promise it): the frames come in time order, the same
// frames as from the sorted list; and file names may hold spaces.
TEST(DatasetsTum, UnsortedListsAndNamesWithSpaces) {
  TempDir dir("rgbd_dataset_freiburg1_order");
  write_tum(dir.path(), true);
  DatasetOptions opt;
  opt.intrinsics = small_camera();
  auto sorted = open_dataset(dir.path(), "tum", opt);
  ASSERT_TRUE(sorted.ok()) << sorted.status().message();
  std::vector<RgbdFrame> expected;
  for (size_t i = 0; i < (*sorted)->size(); ++i) {
    auto f = (*sorted)->frame(i);
    ASSERT_TRUE(f.ok()) << f.status().message();
    expected.push_back(std::move(f).value());
  }
  // Rewrite rgb.txt with the lines rotated by three (so neither sorted nor reversed), and
  // rename every RGB file to a name with spaces.
  auto text = read_file(dir.file("rgb.txt"));
  ASSERT_TRUE(text.ok());
  std::vector<std::string> lines;
  std::istringstream in(*text);
  for (std::string l; std::getline(in, l);)
    if (!l.empty() && l[0] != '#') lines.push_back(l);
  ASSERT_EQ(lines.size(), 8u);
  std::rotate(lines.begin(), lines.begin() + 3, lines.end());
  std::string rotated = "# rotated\n";
  for (const std::string& l : lines) {
    const size_t sp = l.find(' ');
    const std::string name = l.substr(sp + 1), spaced = "rgb/my frame " + name.substr(4);
    std::filesystem::rename(dir.file(name), dir.file(spaced));
    rotated += l.substr(0, sp) + "  " + spaced + " \t\n";  // extra blanks around the name
  }
  test::write_text(dir.file("rgb.txt"), rotated);
  auto src = open_dataset(dir.path(), "tum", opt);
  ASSERT_TRUE(src.ok()) << src.status().message();
  ASSERT_EQ((*src)->size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ((*src)->timestamp(i), expected[i].timestamp) << i;
    if (i > 0) {
      EXPECT_LT((*src)->timestamp(i - 1), (*src)->timestamp(i));
    }
    auto a = (*src)->frame(i);
    ASSERT_TRUE(a.ok()) << a.status().message();
    EXPECT_TRUE(Contains(a->color_path, "my frame "));
    EXPECT_EQ(a->color.data, expected[i].color.data) << i;
    EXPECT_EQ(a->depth_path, expected[i].depth_path) << i;
    EXPECT_EQ(a->world_from_cam_gt.matrix(), expected[i].world_from_cam_gt.matrix()) << i;
  }
}

TEST(DatasetsTum, UndistortResamplesThroughTheDistortionModel) {
  TempDir dir("rgbd_dataset_freiburg1_undist");
  write_tum(dir.path(), true);
  DatasetOptions opt;
  PinholeCamera cam = small_camera();
  cam.distortion = {0.2, -0.1, 0.01, -0.005, 0.0};
  opt.intrinsics = cam;
  opt.undistort = true;
  auto src = open_dataset(dir.path(), "tum", opt);
  ASSERT_TRUE(src.ok()) << src.status().message();
  EXPECT_TRUE((*src)->camera().distortion.is_zero());
  EXPECT_EQ((*src)->camera().fx, cam.fx);
  auto f = (*src)->frame(2);
  ASSERT_TRUE(f.ok()) << f.status().message();
  // Output pixel (u, v) samples the distorted image at K distort(K^-1 (u, v)) (nearest for depth).
  int checked = 0;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const Eigen::Vector2d xd = cam.distort({(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy});
      const double su = cam.fx * xd.x() + cam.cx, sv = cam.fy * xd.y() + cam.cy;
      if (su < 1 || sv < 1 || su > kW - 2 || sv > kH - 2) continue;
      const float raw = f->depth_m.at(u, v) * 5000.0f;
      const int code = static_cast<int>(std::lround(raw)) - 1 - 5000 * 2;
      const int x = code % 100, y = code / 100;
      EXPECT_LE(std::abs(x - su), 1.0) << u << "," << v;
      EXPECT_LE(std::abs(y - sv), 1.0) << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, kW * kH / 2);
}

TEST(DatasetsTum, ParseListRejectsMalformedLine) {
  auto ok = parse_tum_list("# c\n1.5 rgb/a.png\n\n2.5\t rgb/b c.png \r\n", "rgb.txt");
  ASSERT_TRUE(ok.ok());
  ASSERT_EQ(ok->size(), 2u);
  EXPECT_EQ((*ok)[0].file, "rgb/a.png");
  EXPECT_EQ((*ok)[1].file, "rgb/b c.png");  // the rest of the line, blanks at the ends dropped
  EXPECT_EQ((*ok)[1].line, 4);
  auto bad = parse_tum_list("1.0 rgb/a.png\nabc rgb/b.png\n", "rgb.txt");
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(Contains(bad.status().message(), "rgb.txt:2"));
  auto no_file = parse_tum_list("1.0\n", "depth.txt");
  ASSERT_FALSE(no_file.ok());
  EXPECT_TRUE(Contains(no_file.status().message(), "depth.txt:1"));
}

TEST(DatasetsTum, AssociateNearestIsNearestWithinTolerance) {
  const std::vector<double> sorted = {0.0, 0.1, 0.2, 0.5};
  const auto m = associate_nearest({-0.02, 0.04, 0.06, 0.31, 0.36, 1.0}, sorted, 0.08);
  EXPECT_EQ(m, (std::vector<long>{0, 0, 1, -1, -1, -1}));
  EXPECT_EQ(associate_nearest({0.45}, sorted, 0.08), (std::vector<long>{3}));
}

}  // namespace
}  // namespace unislam
