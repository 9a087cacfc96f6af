// Test fixtures for the dataset loaders: tiny Replica / TUM / ScanNet / synthetic folders written
// into a fresh temporary directory, with depth values that encode the pixel so tests can check
// resampling against an independent expectation.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/rng.h"
#include "core/se3.h"
#include "core/trajectory.h"
#include "tests/support/temp_dir.h"

namespace unislam::test {

inline void write_text(const std::string& path, const std::string& text) {
  ASSERT_TRUE(write_file_atomic(path, text).ok()) << path;
}

// Raw depth that encodes its pixel: 1 + x + 100 * y + 5000 * frame (decodable after resampling).
inline uint16_t raw_depth_value(int x, int y, int frame) {
  return static_cast<uint16_t>(1 + x + 100 * y + 5000 * frame);
}
inline ImageU16 coded_depth(int w, int h, int frame) {
  ImageU16 d(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) d.at(x, y) = raw_depth_value(x, y, frame);
  return d;
}
// Uniform colour per frame (survives JPEG and resizing nearly exactly).
inline std::array<uint8_t, 3> frame_rgb(int frame) {
  return {static_cast<uint8_t>(40 + 20 * (frame % 10)), static_cast<uint8_t>(200 - 15 * (frame % 10)),
          static_cast<uint8_t>(90 + 7 * frame % 100)};
}
inline ImageU8 uniform_rgb(int w, int h, int frame) {
  ImageU8 c(w, h, 3);
  const auto rgb = frame_rgb(frame);
  for (size_t i = 0; i < c.pixel_count(); ++i)
    for (int k = 0; k < 3; ++k) c.data[i * 3 + k] = rgb[k];
  return c;
}

// A smooth random-ish trajectory, seeded.
inline std::vector<SE3d> make_poses(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<SE3d> poses;
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix<double, 6, 1> xi;
    for (int k = 0; k < 6; ++k) xi[k] = rng.uniform(-0.5, 0.5);
    xi.head<3>() += Vec3d(0.1 * i, 0.02 * i, 1.0);
    poses.push_back(se3_exp(xi));
  }
  return poses;
}

inline void write_replica_traj(const std::string& path, const std::vector<SE3d>& poses) {
  Trajectory t;
  for (size_t i = 0; i < poses.size(); ++i) t.push_back(static_cast<double>(i), poses[i]);
  ASSERT_TRUE(write_trajectory(path, t, TrajectoryFormat::kReplica).ok());
}

inline std::string cam_json(int w, int h, double fx, double fy, double cx, double cy, double scale) {
  char buf[256];
  std::snprintf(buf, sizeof(buf),
                "{\"width\": %d, \"height\": %d, \"fx\": %.17g, \"fy\": %.17g, \"cx\": %.17g, "
                "\"cy\": %.17g, \"depth_scale\": %.17g}\n",
                w, h, fx, fy, cx, cy, scale);
  return buf;
}

// Replica layout: results/frame%06d.jpg, results/depth%06d.png, traj.txt.
inline std::vector<SE3d> write_replica(const std::string& root, int n, int w, int h, uint64_t seed = 1) {
  std::filesystem::create_directories(root + "/results");
  char name[64];
  for (int i = 0; i < n; ++i) {
    std::snprintf(name, sizeof(name), "/results/frame%06d.jpg", i);
    EXPECT_TRUE(write_rgb8(root + name, uniform_rgb(w, h, i)).ok());
    std::snprintf(name, sizeof(name), "/results/depth%06d.png", i);
    EXPECT_TRUE(write_u16(root + name, coded_depth(w, h, i)).ok());
  }
  auto poses = make_poses(n, seed);
  write_replica_traj(root + "/traj.txt", poses);
  return poses;
}

// Truncates a file to `fraction` of its size (a half-written download).
inline void truncate_file(const std::string& path, double fraction) {
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, static_cast<uintmax_t>(size * fraction));
}

inline std::string tum_line(double t, const SE3d& p) {
  const Quatd q = quat_of(p);
  const Vec3d x = p.translation();
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", t, x.x(), x.y(), x.z(),
                q.x(), q.y(), q.z(), q.w());
  return buf;
}

// ScanNet layout: color/N.jpg (twice the depth size), depth/N.png, pose/N.txt, intrinsic/.
constexpr int kDw = 32, kDh = 24;  // ScanNet fixture depth size
inline std::string matrix_text(const Mat4d& m) {
  std::string s;
  char buf[64];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buf, sizeof(buf), "%s%.17g", c ? " " : "", m(r, c));
      s += buf;
    }
    s += "\n";
  }
  return s;
}

// Frames 0..n-1 (n > 10 so that "10" must sort after "9"); pose `invalid` is all -inf.
inline std::vector<SE3d> write_scannet(const std::string& root, int n, int invalid) {
  for (const char* d : {"color", "depth", "pose", "intrinsic"}) std::filesystem::create_directories(root + "/" + d);
  const auto poses = make_poses(n, 5);
  for (int i = 0; i < n; ++i) {
    const std::string s = std::to_string(i);
    EXPECT_TRUE(write_rgb8(root + "/color/" + s + ".jpg", uniform_rgb(2 * kDw, 2 * kDh, i)).ok());
    EXPECT_TRUE(write_u16(root + "/depth/" + s + ".png", coded_depth(kDw, kDh, i)).ok());
    Mat4d m = poses[i].matrix();
    if (i == invalid) m.setConstant(-std::numeric_limits<double>::infinity());
    // ScanNet writes a lost pose as 16 "-inf" entries.
    write_text(root + "/pose/" + s + ".txt", matrix_text(m));
  }
  Mat4d k = Mat4d::Identity();
  k(0, 0) = 28.5;
  k(1, 1) = 29.5;
  k(0, 2) = 15.75;
  k(1, 2) = 11.25;
  write_text(root + "/intrinsic/intrinsic_depth.txt", matrix_text(k));
  return poses;
}

}  // namespace unislam::test
