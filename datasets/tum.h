// TUM RGB-D loader: rgb.txt, depth.txt, optional groundtruth.txt; RGB frames associated with the
// nearest depth image and pose (NICE-SLAM / Co-SLAM's associate_frames), fr1/fr2/fr3 calibration.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "datasets/dataset_options.h"
#include "datasets/frame_source.h"

namespace unislam {

constexpr double kTumDepthScale = 5000.0;

// One `timestamp filename` line of rgb.txt / depth.txt.
struct TumListEntry {
  double timestamp = 0.0;
  std::string file;  // relative to the sequence folder
  int line = 0;
};
// Parses rgb.txt / depth.txt text ('#' comments, blank lines skipped): a timestamp, then the
// file name as the rest of the line (it may hold spaces); `path` names the source.
Result<std::vector<TumListEntry>> parse_tum_list(const std::string& text, const std::string& path);

// Standard TUM calibration (ROS default 640x480 intrinsics and OpenCV distortion) for the
// sequence folder's name: "freiburg1"/"fr1" -> fr1 etc. `known` is false when no sequence number
// was recognised (fr1 values are returned then).
PinholeCamera tum_camera_for_folder(const std::string& folder, int* sequence, bool* known);
PinholeCamera tum_camera(int freiburg);  // 1, 2 or 3

// For each query time, the index of the nearest entry of `sorted_times` (ascending) within
// max_dt (|dt| < max_dt), or -1.
std::vector<long> associate_nearest(const std::vector<double>& query_times,
                                    const std::vector<double>& sorted_times, double max_dt);

// A cam.json beside rgb.txt (see replica.h) overrides the built-in calibration and depth scale.
// A folder whose name says no freiburg1/2/3 needs cam.json or options.intrinsics (an error
// otherwise). Frames are served in timestamp order, whatever the order of rgb.txt. A bounds.json
// beside rgb.txt (read_bounds_json) is recorded as the scene box, in the frame the served poses
// are in (relative to the first frame unless tum_first_pose_identity is off).
// `synthetic`: our generator's TUM-layout output; cam.json is required, mesh.ply is recorded,
// and ground truth stays in the world frame of the mesh (never re-expressed
// relative to the first frame).
Result<std::unique_ptr<FrameSource>> open_tum(const std::string& root, const DatasetOptions& options,
                                              bool synthetic = false);

}  // namespace unislam
