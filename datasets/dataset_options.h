// Dataset kinds and the options every loader shares (depth scale, intrinsics override, resize,
// edge crop, TUM association tolerance, undistortion, frame stride, frame limit), with defaults
// and validation. The `dataset.*` config keys that set them: datasets/dataset_config.h.
#pragma once

#include <optional>
#include <string>

#include "core/camera.h"
#include "core/status.h"

namespace unislam {

enum class DatasetType { kReplica, kTum, kScanNet, kSynthetic };

// replica|tum|scannet|synthetic; false on anything else ("auto" is handled by open_dataset).
bool parse_dataset_type(const std::string& name, DatasetType* out);
std::string to_string(DatasetType type);

struct DatasetOptions {
  // Raw depth units per metre; unset = the dataset's convention (Replica 6553.5, TUM 5000,
  // ScanNet 1000, synthetic from cam.json).
  std::optional<double> depth_scale;
  // Native intrinsics (size, focal lengths, principal point, distortion) replacing the
  // built-in / cam.json / intrinsic_depth.txt values; applied before resize and crop.
  std::optional<PinholeCamera> intrinsics;
  // Output size after resizing (both 0 = keep the native size). Colour bilinear, depth nearest.
  int resize_width = 0;
  int resize_height = 0;
  // Pixels removed on every side after resizing (NICE-SLAM's crop_edge); 0 = none.
  int crop_edge = 0;
  // TUM: an RGB frame is kept only if a depth image and (when groundtruth.txt exists) a pose
  // lie within this many seconds (NICE-SLAM / Co-SLAM use 0.08 s).
  double tum_max_time_diff_s = 0.08;
  // TUM: express ground truth relative to the first kept frame's pose, as NICE-SLAM / Co-SLAM
  // do, so that the scene bounds in their configs apply; false keeps groundtruth.txt's frame.
  bool tum_first_pose_identity = true;
  // Remove lens distortion (colour bilinear, depth nearest) with the native intrinsics; the
  // returned camera then has zero distortion. Off: images untouched, camera keeps distortion.
  bool undistort = false;
  // Keep every stride-th frame (0, s, 2s, ... after association, before max_frames); 1 = all.
  int stride = 1;
  // Keep at most this many frames (after association and stride); 0 = all.
  int max_frames = 0;
  // Missing colour/depth files are an error at open time unless this is set; then they are
  // listed in the summary and frame(i) of such a frame returns an error (dataset info uses it).
  bool allow_missing_files = false;
  // Frames read ahead on a background thread for sequential access; 0 = off.
  int prefetch_frames = 0;

  // OK, or an error naming the offending field and the accepted range.
  Status Check() const;
};

}  // namespace unislam
