// Trajectory I/O: write -> read round trips in TUM, Replica, KITTI and EuRoC formats (and TUM
// with commas), each through format detection and with the column layout evo documents checked
// token by token; nanosecond EuRoC stamps kept exactly; comments and blank lines, malformed
// lines (named by file and line), and non-finite poses kept as flagged data.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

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
  for (auto want : {TrajectoryFormat::kTum, TrajectoryFormat::kReplica, TrajectoryFormat::kKitti,
                    TrajectoryFormat::kEuroc}) {
    ASSERT_TRUE(parse_trajectory_format(to_string(want), &f));
    EXPECT_EQ(f, want);
  }
  EXPECT_EQ(to_string(TrajectoryFormat::kEuroc), "euroc");
  EXPECT_FALSE(parse_trajectory_format("csv", &f));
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

// The first data line's fields: split at commas (trimmed) when it has one, else at whitespace.
std::vector<std::string> first_data_fields(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> out;
    std::istringstream ls(line);
    std::string tok;
    const char sep = line.find(',') != std::string::npos ? ',' : ' ';
    while (std::getline(ls, tok, sep)) {
      tok.erase(0, tok.find_first_not_of(' '));
      if (!tok.empty()) out.push_back(tok);
    }
    return out;
  }
  return {};
}

double num(const std::string& s) { return std::strtod(s.c_str(), nullptr); }

// Written, detected and read back through the one parser, for each format evo reads; the
// written columns are checked against the layout evo documents (TUM: `timestamp tx ty tz qx qy
// qz qw` in seconds; KITTI: the 12 row-major entries of the top 3x4; EuRoC: `timestamp [ns],
// p_x, p_y, p_z, q_w, q_x, q_y, q_z`).
TEST(Trajectory, EachEvoFormatIsDetectedAndReadsBack) {
  TempDir dir;
  Trajectory t = random_trajectory(31, 40);
  for (size_t i = 0; i < t.size(); ++i) t.timestamps_ns.push_back(1403636579763555584 + 50000000 * int64_t(i));
  for (size_t i = 0; i < t.size(); ++i) t.timestamps[i] = ns_to_seconds(t.timestamps_ns[i]);
  const SE3d& p0 = t.world_from_cam[0];
  const Quatd q0 = quat_of(p0);
  for (auto fmt : {TrajectoryFormat::kTum, TrajectoryFormat::kKitti, TrajectoryFormat::kEuroc}) {
    SCOPED_TRACE(to_string(fmt));
    const std::string path = dir.file("t_" + to_string(fmt) + ".txt");
    ASSERT_TRUE(write_trajectory(path, t, fmt).ok());
    const std::string text = read_file(path).value();
    const auto f = first_data_fields(text);
    if (fmt == TrajectoryFormat::kTum) {
      ASSERT_EQ(f.size(), 8u);
      EXPECT_EQ(f[0], "1403636579.763555584");
      EXPECT_EQ(num(f[1]), p0.translation().x());
      EXPECT_EQ(num(f[3]), p0.translation().z());
      EXPECT_EQ(num(f[4]), q0.x());
      EXPECT_EQ(num(f[7]), q0.w());
    } else if (fmt == TrajectoryFormat::kKitti) {
      ASSERT_EQ(f.size(), 12u);
      for (int k = 0; k < 12; ++k) EXPECT_EQ(num(f[k]), p0.matrix()(k / 4, k % 4)) << k;
    } else {
      EXPECT_EQ(text.substr(0, 16), "#timestamp [ns],");
      ASSERT_EQ(f.size(), 8u);
      EXPECT_EQ(f[0], "1403636579763555584");
      EXPECT_EQ(num(f[1]), p0.translation().x());
      EXPECT_EQ(num(f[4]), q0.w());
      EXPECT_EQ(num(f[5]), q0.x());
      EXPECT_EQ(num(f[7]), q0.z());
    }
    auto detected = detect_trajectory_format(path);
    ASSERT_TRUE(detected.ok()) << detected.status().message();
    EXPECT_EQ(*detected, fmt);
    auto r = read_trajectory(path, *detected);
    ASSERT_TRUE(r.ok()) << r.status().message();
    expect_same_poses(t, *r, 1e-12);
    EXPECT_EQ(r->has_timestamps, fmt != TrajectoryFormat::kKitti);
    if (fmt != TrajectoryFormat::kKitti) {
      for (size_t i = 0; i < t.size(); ++i) EXPECT_EQ(r->timestamps[i], t.timestamps[i]) << i;
    }
    if (fmt == TrajectoryFormat::kEuroc) {
      EXPECT_EQ(r->timestamps_ns, t.timestamps_ns);
    }
  }
  // TUM with commas (as some tools write it) is still TUM.
  std::string tum = format_trajectory(t, TrajectoryFormat::kTum), commas;
  for (char c : tum) commas += c == ' ' && !commas.empty() && commas.back() != '#' ? std::string(", ") : std::string(1, c);
  auto detected = detect_trajectory_format_text(commas, "commas.txt");
  ASSERT_TRUE(detected.ok()) << detected.status().message();
  EXPECT_EQ(*detected, TrajectoryFormat::kTum);
  auto r = parse_trajectory(commas, *detected, "commas.txt");
  ASSERT_TRUE(r.ok()) << r.status().message();
  expect_same_poses(t, *r, 1e-12);
  EXPECT_EQ(r->timestamps, t.timestamps);
}

// 1403636579763555584 ns (an EuRoC V1_01 stamp) is not a double: the seconds are the double
// nearest the exact decimal (one rounding), and the integer survives a write -> read exactly.
TEST(Trajectory, EurocNanosecondStampsSurviveExactly) {
  const int64_t ns = 1403636579763555584;
  EXPECT_EQ(ns_to_decimal_seconds(ns), "1403636579.763555584");
  EXPECT_EQ(ns_to_decimal_seconds(1403636579000000000), "1403636579");
  EXPECT_EQ(ns_to_decimal_seconds(1500000), "0.0015");
  EXPECT_EQ(ns_to_decimal_seconds(-1500000), "-0.0015");
  EXPECT_EQ(ns_to_seconds(ns), std::strtod("1403636579.763555584", nullptr));
  Trajectory t;
  t.has_timestamps = true;
  for (int64_t k = 0; k < 3; ++k) {
    t.push_back(0, SE3d::Identity());
    t.timestamps_ns.push_back(ns + k);  // 1 ns apart: the seconds cannot tell them apart
  }
  EXPECT_EQ(ns_to_seconds(ns), ns_to_seconds(ns + 1));
  auto r = parse_trajectory(format_trajectory(t, TrajectoryFormat::kEuroc), TrajectoryFormat::kEuroc, "data.csv");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->timestamps_ns, (std::vector<int64_t>{ns, ns + 1, ns + 2}));
  // Without nanoseconds (a TUM source) the EuRoC writer rounds the seconds.
  Trajectory s;
  s.push_back(1305031102.175304, SE3d::Identity());
  EXPECT_EQ(first_data_fields(format_trajectory(s, TrajectoryFormat::kEuroc))[0],
            std::to_string(std::llround(1305031102.175304 * 1e9)));
}

// The ground-truth file of EuRoC (state_groundtruth_estimate0/data.csv): its header line, 17
// columns (pose, velocity, gyro and accelerometer biases), w-first quaternion.
TEST(Trajectory, EurocGroundTruthFileReads) {
  const std::string text =
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
      "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
      "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n"
      "1403636579763555584,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152,-0.027876,"
      "0.033207,0.800006,-0.003172,0.021267,0.078502,-0.025266,0.136696,0.075593\n"
      "1403636579768555520,4.688177,-1.786770,0.787350,0.534640,-0.152939,-0.826976,-0.082863,-0.024761,"
      "0.041050,0.807805,-0.003172,0.021267,0.078502,-0.025266,0.136696,0.075593\n";
  // Detected by its 17 comma-separated values (the header says 'timestamp', not '[ns]').
  auto f = detect_trajectory_format_text(text, "data.csv");
  ASSERT_TRUE(f.ok()) << f.status().message();
  EXPECT_EQ(*f, TrajectoryFormat::kEuroc);
  auto r = parse_trajectory(text, TrajectoryFormat::kEuroc, "data.csv");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_TRUE(r->has_timestamps);
  EXPECT_EQ(r->timestamps_ns[1], 1403636579768555520);
  EXPECT_EQ(r->timestamps[1], std::strtod("1403636579.768555520", nullptr));
  EXPECT_LT((r->world_from_cam[0].translation() - Vec3d(4.688319, -1.786938, 0.783338)).norm(), 1e-15);
  const Quatd q = Quatd(0.534108, -0.153029, -0.827383, -0.082152).normalized();  // Eigen: w first
  EXPECT_LT((r->world_from_cam[0].linear() - q.toRotationMatrix()).cwiseAbs().maxCoeff(), 1e-12);
  // The unused columns must be numbers too.
  std::string garbled = text;
  garbled.replace(garbled.rfind("0.075593"), 8, "0.07x593");
  auto g = parse_trajectory(garbled, TrajectoryFormat::kEuroc, "data.csv");
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().message(), "data.csv:3: expected a number in column 17, got '0.07x593' (euroc format)");
  // Eight columns under a '[ns]' header are EuRoC too (what the writer produces).
  auto eight = detect_trajectory_format_text("#timestamp [ns],x,y,z,qw,qx,qy,qz\n1,0,0,0,1,0,0,0\n", "est.csv");
  ASSERT_TRUE(eight.ok());
  EXPECT_EQ(*eight, TrajectoryFormat::kEuroc);
}

TEST(Trajectory, BadEurocLinesAreErrorsNamingFileAndLine) {
  const std::string ok = "#timestamp [ns],x,y,z,qw,qx,qy,qz\n1403636579763555584,1,2,3,1,0,0,0\n";
  auto err = [&](const std::string& line) {
    auto r = parse_trajectory(ok + line, TrajectoryFormat::kEuroc, "data.csv");
    return r.ok() ? std::string("ok") : r.status().message();
  };
  EXPECT_EQ(err("1403636579768555520,1,2,3,1,0,0,0\n"), "ok");
  EXPECT_EQ(err("1403636579768555520,1,,3,1,0,0,0\n"),
            "data.csv:3: field 3 is empty (a comma-separated line needs a value between every two commas) (euroc "
            "format)");
  EXPECT_EQ(err("1403636579768555520,1,2,3,1,0,0\n"),
            "data.csv:3: expected 8 values as on line 2 (euroc format), got 7");
  EXPECT_EQ(err("1403636579.768,1,2,3,1,0,0,0\n"),
            "data.csv:3: expected an integer timestamp in nanoseconds in column 1, got '1403636579.768' (euroc format)");
  EXPECT_EQ(err("99999999999999999999,1,2,3,1,0,0,0\n"),
            "data.csv:3: timestamp '99999999999999999999' is out of the int64 range (euroc format)");
  EXPECT_EQ(err("1403636579768555520,1,2,nan,1,0,0,0\n"),
            "data.csv:3: expected a finite value in column 4, got 'nan' (euroc format)");
  EXPECT_EQ(err("1403636579768555520,1,2,3,1,0,x,0\n"),
            "data.csv:3: expected a number in column 7, got 'x' (euroc format)");
  EXPECT_EQ(err("1403636579768555520,1,2,3,0,0,0,0\n"), "data.csv:3: quaternion has zero norm (euroc format)");
  auto short_first = parse_trajectory("1,2,3\n", TrajectoryFormat::kEuroc, "data.csv");
  ASSERT_FALSE(short_first.ok());
  EXPECT_EQ(short_first.status().message(),
            "data.csv:1: expected at least 8 comma-separated values (timestamp [ns], p_x, p_y, p_z, q_w, q_x, q_y, "
            "q_z; euroc format), got 3");
  // A comma-separated TUM line with an empty field is an error too, not a shorter line.
  auto tum = parse_trajectory("1.0,0,0,,0,0,0,0,1\n", TrajectoryFormat::kTum, "gt.txt");
  ASSERT_FALSE(tum.ok());
  EXPECT_EQ(tum.status().message(),
            "gt.txt:1: field 4 is empty (a comma-separated line needs a value between every two commas) (tum format)");
  // Detection names the counts it knows.
  auto unknown = detect_trajectory_format_text("# c\n1,2,3,4,5\n", "x.csv", "pass --gt-format");
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.status().message(),
            "x.csv:2: cannot tell the trajectory format from 5 values (tum has 8, kitti 12, replica 16, euroc 17 "
            "comma-separated or a '#timestamp [ns]' header line); pass --gt-format");
}

}  // namespace
}  // namespace unislam
