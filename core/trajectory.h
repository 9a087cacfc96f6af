// Camera trajectories (world_from_cam per frame) and their text formats:
//   tum     `timestamp tx ty tz qx qy qz qw` per line, '#' comments;
//   replica `traj.txt`, 16 numbers per line: a row-major 4x4 camera-to-world matrix;
//   kitti   12 numbers per line: the top 3 rows of that matrix;
//   euroc   EuRoC MAV CSV (state_groundtruth_estimate0/data.csv): `timestamp [ns], px, py, pz,
//           qw, qx, qy, qz[, more columns]`, integer nanosecond stamps, w-first quaternions.
// A line holding a comma is split at commas (every field trimmed, none empty), any other line at
// whitespace, so TUM with commas reads as TUM.
// Non-finite poses are data (ScanNet's -inf): they are read, kept and flagged, never an error.
// A finite replica/kitti matrix must be rigid (check_pose_matrix), so that a column-major,
// scaled or mirrored file is an error naming the line instead of a silently different path.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/se3.h"
#include "core/status.h"

namespace unislam {

enum class TrajectoryFormat { kTum, kReplica, kKitti, kEuroc };
// Parses tum|replica|kitti|euroc.
bool parse_trajectory_format(const std::string& name, TrajectoryFormat* out);
std::string to_string(TrajectoryFormat f);

struct Trajectory {
  std::vector<double> timestamps;  // seconds; frame index when the format has none
  std::vector<SE3d> world_from_cam;
  bool has_timestamps = false;     // true only for formats that store them (TUM, EuRoC)
  // The exact integer nanoseconds of each pose when the source had them (EuRoC), else empty. A
  // double holds a 2014 Unix time only to ~240 ns, so the EuRoC writer and the TUM writer use
  // these when they are present (size() of them) instead of the rounded seconds.
  std::vector<int64_t> timestamps_ns;

  size_t size() const { return world_from_cam.size(); }
  bool empty() const { return world_from_cam.empty(); }
  void push_back(double t, const SE3d& pose) {
    timestamps.push_back(t);
    world_from_cam.push_back(pose);
  }
  size_t count_non_finite() const;
  // Pose i's stamp in nanoseconds: timestamps_ns[i] when present, else timestamps[i] * 1e9
  // rounded.
  int64_t stamp_ns(size_t i) const;
};

// `ns` nanoseconds as the double nearest to the exact decimal number of seconds (one rounding,
// not the two of double(ns) / 1e9).
double ns_to_seconds(int64_t ns);
// `ns` as exact decimal seconds, trailing fraction zeros dropped ("1403636579.763555584", "12").
std::string ns_to_decimal_seconds(int64_t ns);

// The format from the first data line (blank and '#' lines skipped): euroc when a '#' line before
// it names a '[ns]' column (EuRoC's header) and the line has >= 8 values, or when it has 17
// comma-separated values (EuRoC ground truth); else by the number of values: tum 8, kitti 12,
// replica 16. The error names the file and line;
// `override_hint` (how the caller names the format explicitly, e.g. a command-line flag) is
// appended to it when the count fits no format.
Result<TrajectoryFormat> detect_trajectory_format(const std::string& path, const std::string& override_hint = "");
// The same on text already in memory; `path` only names the source in messages.
Result<TrajectoryFormat> detect_trajectory_format_text(const std::string& text, const std::string& path,
                                                       const std::string& override_hint = "");

// Tolerances of check_pose_matrix: the last row must be within kPoseLastRowTolerance of
// 0 0 0 1 (those are constants in the file), and every entry of R^T R - I within
// kPoseRotationTolerance, with det R > 0. 1e-3 is far above the round-off of poses written with
// 5 or more significant digits and far below any real scale (a 0.1 % scale gives 2e-3).
constexpr double kPoseLastRowTolerance = 1e-6;
constexpr double kPoseRotationTolerance = 1e-3;
// "" when the finite 4x4 matrix `m` is a rigid transform within the tolerances above, else what
// is wrong with it (for a message). `check_last_row` false for 3x4 (kitti) rows.
std::string check_pose_matrix(const Mat4d& m, bool check_last_row);

Result<Trajectory> read_trajectory(const std::string& path, TrajectoryFormat format);
// Parses text already in memory; `path` only names the source in messages.
Result<Trajectory> parse_trajectory(const std::string& text, TrajectoryFormat format,
                                    const std::string& path);
std::string format_trajectory(const Trajectory& traj, TrajectoryFormat format);
// Atomic write.
Status write_trajectory(const std::string& path, const Trajectory& traj, TrajectoryFormat format);

}  // namespace unislam
