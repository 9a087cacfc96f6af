// Trajectory I/O: write -> read round trips in TUM, Replica and KITTI formats, comments and blank
// lines, malformed lines (named by file and line), and non-finite poses kept as flagged data.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/fileutil.h"
#include "core/rng.h"
#include "core/trajectory.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {

using test::Contains;
using test::TempDir;

SE3d random_pose(Rng& rng) {
  const Quatd q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  return se3_from_quat_trans(q, Vec3d(rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-5, 5)));
}

Trajectory random_trajectory(uint64_t seed, size_t n) {
  Rng rng(seed);
  Trajectory t;
  t.has_timestamps = true;
  double stamp = 1305031102.175304;  // a TUM-like Unix time with microseconds
  for (size_t i = 0; i < n; ++i) {
    t.push_back(stamp, random_pose(rng));
    stamp += rng.uniform(0.02, 0.05);
  }
  return t;
}

void expect_same_poses(const Trajectory& a, const Trajectory& b, double tol) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    EXPECT_LT((a.world_from_cam[i].matrix() - b.world_from_cam[i].matrix()).cwiseAbs().maxCoeff(), tol)
        << "pose " << i;
}

TEST(Trajectory, FormatNames) {
  TrajectoryFormat f;
  for (auto want : {TrajectoryFormat::kTum, TrajectoryFormat::kReplica, TrajectoryFormat::kKitti}) {
    ASSERT_TRUE(parse_trajectory_format(to_string(want), &f));
    EXPECT_EQ(f, want);
  }
  EXPECT_FALSE(parse_trajectory_format("euroc", &f));
}

TEST(Trajectory, TumRoundTripKeepsPosesAndTimestamps) {
  TempDir dir;
  const Trajectory t = random_trajectory(21, 200);
  const std::string path = dir.file("sub/groundtruth.txt");
  ASSERT_TRUE(write_trajectory(path, t, TrajectoryFormat::kTum).ok());
  auto r = read_trajectory(path, TrajectoryFormat::kTum);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->has_timestamps);
  expect_same_poses(t, *r, 1e-9);
  for (size_t i = 0; i < t.size(); ++i) EXPECT_EQ(r->timestamps[i], t.timestamps[i]) << i;
  EXPECT_EQ(r->count_non_finite(), 0u);
}

TEST(Trajectory, ReplicaAndKittiRoundTrips) {
  TempDir dir;
  const Trajectory t = random_trajectory(22, 100);
  for (auto fmt : {TrajectoryFormat::kReplica, TrajectoryFormat::kKitti}) {
    const std::string path = dir.file("traj_" + to_string(fmt) + ".txt");
    ASSERT_TRUE(write_trajectory(path, t, fmt).ok());
    auto r = read_trajectory(path, fmt);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_FALSE(r->has_timestamps);
    expect_same_poses(t, *r, 1e-9);
    // Formats without timestamps number the frames.
    for (size_t i = 0; i < r->size(); ++i) EXPECT_EQ(r->timestamps[i], static_cast<double>(i));
  }
}

TEST(Trajectory, ReplicaLineIsTheRowMajorCameraToWorldMatrix) {
  // A 90 degree yaw about z with translation (1, 2, 3), written by hand.
  const std::string text =
      "0 -1 0 1 1 0 0 2 0 0 1 3 0 0 0 1\n"
      "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n";
  auto r = parse_trajectory(text, TrajectoryFormat::kReplica, "traj.txt");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->size(), 2u);
  const Vec3d p_in_world = r->world_from_cam[0] * Vec3d(1, 0, 0);
  EXPECT_LT((p_in_world - Vec3d(1, 3, 3)).norm(), 1e-12);
  // The same pose in TUM order: q = (0, 0, sin 45, cos 45).
  auto tum = parse_trajectory("0.5 1 2 3 0 0 0.7071067811865476 0.7071067811865476\n", TrajectoryFormat::kTum,
                              "gt.txt");
  ASSERT_TRUE(tum.ok());
  EXPECT_LT((tum->world_from_cam[0].matrix() - r->world_from_cam[0].matrix()).norm(), 1e-12);
  EXPECT_EQ(tum->timestamps[0], 0.5);
}

// A matrix that is not rigid is an error naming the line: the 90 degree yaw above written
// column-major (translation in the last row), scaled by 2, mirrored, or as a KITTI row with
// a scaled rotation. Round-off of 6 significant digits is accepted.
TEST(Trajectory, NonRigidMatricesAreErrorsNamingTheLine) {
  const std::string good = "0 -1 0 1 1 0 0 2 0 0 1 3 0 0 0 1\n";
  auto replica = [&](const std::string& second) {
    auto r = parse_trajectory(good + second, TrajectoryFormat::kReplica, "traj.txt");
    return r.ok() ? std::string("ok") : r.status().message();
  };
  EXPECT_EQ(replica("0 1 0 0 -1 0 0 0 0 0 1 0 1 2 3 1\n"),
            "traj.txt:2: the last row is '1 2 3 1', expected '0 0 0 1' (a row-major camera-to-world matrix; "
            "is the file column-major?) (replica format)");
  EXPECT_EQ(replica("0 -2 0 1 2 0 0 2 0 0 2 3 0 0 0 1\n"),
            "traj.txt:2: the rotation block is not a rotation (max |R^T R - I| = 3, det R = 8; expected R^T R = I "
            "within 0.001 and det R = 1: is the matrix scaled, mirrored or column-major?) (replica format)");
  EXPECT_EQ(replica("0 -1 0 1 1 0 0 2 0 0 -1 3 0 0 0 1\n"),
            "traj.txt:2: the rotation block is not a rotation (max |R^T R - I| = 0, det R = -1; expected R^T R = I "
            "within 0.001 and det R = 1: is the matrix scaled, mirrored or column-major?) (replica format)");
  // A 30 degree rotation about x, written with 6 significant digits.
  EXPECT_EQ(replica("1 0 0 0 0 0.866025 -0.5 0 0 0.5 0.866025 0 0 0 0 1\n"), "ok");
  auto kitti = parse_trajectory("1 0 0 0 0 1 0 0 0 0 1 0\n1.01 0 0 0 0 1.01 0 0 0 0 1.01 0\n",
                                TrajectoryFormat::kKitti, "k.txt");
  ASSERT_FALSE(kitti.ok());
  EXPECT_EQ(kitti.status().message(),
            "k.txt:2: the rotation block is not a rotation (max |R^T R - I| = 0.0201, det R = 1.0303; expected "
            "R^T R = I within 0.001 and det R = 1: is the matrix scaled, mirrored or column-major?) (kitti format)");
}

TEST(Trajectory, CommentsBlankLinesAndCrlfAreSkipped) {
  const std::string text =
      "# timestamp tx ty tz qx qy qz qw\r\n"
      "\r\n"
      "   \t \n"
      "  # indented comment\n"
      "1.0 0 0 0 0 0 0 1\r\n"
      "\n"
      "2.0,1,2,3,0,0,0,1\n";  // commas, as some tools write
  auto r = parse_trajectory(text, TrajectoryFormat::kTum, "gt.txt");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ(r->timestamps[1], 2.0);
  EXPECT_LT((r->world_from_cam[1].translation() - Vec3d(1, 2, 3)).norm(), 1e-15);
}

TEST(Trajectory, WrongNumberCountNamesFileAndLine) {
  TempDir dir;
  const std::string path = dir.file("groundtruth.txt");
  ASSERT_TRUE(write_file_atomic(path, "# header\n1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n").ok());
  auto r = read_trajectory(path, TrajectoryFormat::kTum);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), path + ":3:"));
  EXPECT_TRUE(Contains(r.status().message(), "expected 8 numbers"));
  EXPECT_TRUE(Contains(r.status().message(), "got 7"));

  ASSERT_TRUE(write_file_atomic(path, "1 0 0 0 0 1 0 0 0 0 1 0\n").ok());
  auto k = read_trajectory(path, TrajectoryFormat::kReplica);
  ASSERT_FALSE(k.ok());
  EXPECT_TRUE(Contains(k.status().message(), path + ":1:"));
  EXPECT_TRUE(Contains(k.status().message(), "expected 16"));
}

TEST(Trajectory, NonNumberNamesFileLineAndToken) {
  TempDir dir;
  const std::string path = dir.file("poses.txt");
  ASSERT_TRUE(write_file_atomic(path, "1 0 0 0 0 1 0 0 0 0 1 0\n\n1 0 0 0 0 1 0 0 0 0 1 x7\n").ok());
  auto r = read_trajectory(path, TrajectoryFormat::kKitti);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), path + ":3:"));
  EXPECT_TRUE(Contains(r.status().message(), "'x7'"));
  // A number glued to garbage is not a number either.
  auto g = parse_trajectory("1.0 0 0 0 0 0 0 1abc\n", TrajectoryFormat::kTum, "g.txt");
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(Contains(g.status().message(), "g.txt:1:"));
}

TEST(Trajectory, ZeroQuaternionAndNonFiniteTimestampAreErrors) {
  auto q = parse_trajectory("1.0 0 0 0 0 0 0 0\n", TrajectoryFormat::kTum, "gt.txt");
  ASSERT_FALSE(q.ok());
  EXPECT_TRUE(Contains(q.status().message(), "gt.txt:1:"));
  auto t = parse_trajectory("nan 0 0 0 0 0 0 1\n", TrajectoryFormat::kTum, "gt.txt");
  ASSERT_FALSE(t.ok());
  EXPECT_TRUE(Contains(t.status().message(), "timestamp"));
}

TEST(Trajectory, NonFinitePosesAreDataAndCounted) {
  // ScanNet marks a lost pose with -inf in every entry; such rows load and are counted.
  std::string text;
  text += "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n";
  for (int i = 0; i < 16; ++i) text += i ? " -inf" : "-inf";
  text += "\n";
  text += "1 0 0 0.5 0 1 0 0 0 0 1 0 0 0 0 1\n";
  text += "1 0 0 nan 0 1 0 0 0 0 1 0 0 0 0 1\n";
  auto r = parse_trajectory(text, TrajectoryFormat::kReplica, "scannet_poses");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->size(), 4u);
  EXPECT_EQ(r->count_non_finite(), 2u);
  EXPECT_TRUE(is_finite(r->world_from_cam[0]));
  EXPECT_FALSE(is_finite(r->world_from_cam[1]));
  EXPECT_TRUE(is_finite(r->world_from_cam[2]));
  EXPECT_FALSE(is_finite(r->world_from_cam[3]));

  auto tum = parse_trajectory("1 0 0 0 0 0 0 1\n2 -inf -inf -inf -inf -inf -inf -inf\n3 inf 0 0 0 0 0 1\n",
                              TrajectoryFormat::kTum, "gt.txt");
  ASSERT_TRUE(tum.ok()) << tum.status().message();
  EXPECT_EQ(tum->size(), 3u);
  EXPECT_EQ(tum->count_non_finite(), 2u);
  EXPECT_EQ(tum->timestamps[1], 2.0);

  auto kitti = parse_trajectory("-inf 0 0 0 0 1 0 0 0 0 1 0\n", TrajectoryFormat::kKitti, "k.txt");
  ASSERT_TRUE(kitti.ok());
  EXPECT_EQ(kitti->count_non_finite(), 1u);
}

TEST(Trajectory, NonFinitePosesSurviveAWriteReadCycle) {
  TempDir dir;
  Trajectory t = random_trajectory(23, 5);
  t.world_from_cam[2].matrix().setConstant(-std::numeric_limits<double>::infinity());
  t.world_from_cam[2].matrix().row(3) << 0, 0, 0, 1;
  for (auto fmt : {TrajectoryFormat::kReplica, TrajectoryFormat::kKitti, TrajectoryFormat::kTum}) {
    const std::string path = dir.file("t_" + to_string(fmt) + ".txt");
    ASSERT_TRUE(write_trajectory(path, t, fmt).ok());
    auto r = read_trajectory(path, fmt);
    ASSERT_TRUE(r.ok()) << to_string(fmt) << ": " << r.status().message();
    ASSERT_EQ(r->size(), 5u);
    EXPECT_EQ(r->count_non_finite(), 1u) << to_string(fmt);
    EXPECT_FALSE(is_finite(r->world_from_cam[2]));
  }
}

TEST(Trajectory, MissingFileIsNamed) {
  auto r = read_trajectory("/nonexistent/dir/traj.txt", TrajectoryFormat::kReplica);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "/nonexistent/dir/traj.txt"));
}

TEST(Trajectory, FolderInsteadOfFileIsAnError) {
  TempDir dir;
  auto r = read_trajectory(dir.path(), TrajectoryFormat::kTum);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), dir.path()));
}

TEST(Trajectory, EmptyFileIsAnEmptyTrajectory) {
  auto r = parse_trajectory("# only a comment\n", TrajectoryFormat::kTum, "gt.txt");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->empty());
}

}  // namespace
}  // namespace unislam
