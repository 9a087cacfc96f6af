// Camera trajectories (world_from_cam per frame) and their text formats:
//   tum     `timestamp tx ty tz qx qy qz qw` per line, '#' comments;
//   replica `traj.txt`, 16 numbers per line: a row-major 4x4 camera-to-world matrix;
//   kitti   12 numbers per line: the top 3 rows of that matrix.
// Non-finite poses are data (ScanNet's -inf): they are read, kept and flagged, never an error.
// A finite replica/kitti matrix must be rigid (check_pose_matrix), so that a column-major,
// scaled or mirrored file is an error naming the line instead of a silently different path.
#pragma once

#include <string>
#include <vector>

#include "core/se3.h"
#include "core/status.h"

namespace unislam {

enum class TrajectoryFormat { kTum, kReplica, kKitti };
// Parses tum|replica|kitti.
bool parse_trajectory_format(const std::string& name, TrajectoryFormat* out);
std::string to_string(TrajectoryFormat f);

struct Trajectory {
  std::vector<double> timestamps;  // seconds; frame index when the format has none
  std::vector<SE3d> world_from_cam;
  bool has_timestamps = false;     // true only for formats that store them (TUM)

  size_t size() const { return world_from_cam.size(); }
  bool empty() const { return world_from_cam.empty(); }
  void push_back(double t, const SE3d& pose) {
    timestamps.push_back(t);
    world_from_cam.push_back(pose);
  }
  size_t count_non_finite() const;
};

// The format from the number of whitespace-separated values on the first data line (blank and
// '#' lines skipped): tum 8, kitti 12, replica 16. The error names the file and line;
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
