// FrameSource: the one interface the SLAM and the tools read RGB-D sequences through. Frames are
// read from disk on demand (a 2000-frame 1200x680 scene is never held in memory).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/frame.h"
#include "core/se3.h"
#include "core/status.h"
#include "core/trajectory.h"

namespace unislam {

// Ground truth of one frame: `present` when the dataset has a pose for it, `valid` when that
// pose is finite (ScanNet marks lost tracking with -inf; such frames are kept and flagged).
struct GtPose {
  bool present = false;
  bool valid = false;
  SE3d world_from_cam = SE3d::Identity();
};

// What a loader found while opening a dataset (all counts are frames unless named otherwise).
struct DatasetSummary {
  std::string type;                // replica|tum|scannet|synthetic
  std::string root;                // the dataset folder as given
  size_t frame_count = 0;          // frames served (after association and max_frames)
  size_t listed_frames = 0;        // colour frames listed before association / truncation
  size_t gt_pose_count = 0;        // frames with a ground-truth pose
  size_t invalid_pose_count = 0;   // ... of which non-finite
  size_t dropped_frames = 0;       // TUM: RGB frames without depth or pose within tolerance
  size_t dropped_no_depth = 0;     //   ... no depth image close enough
  size_t dropped_no_pose = 0;      //   ... depth found, but no pose close enough
  size_t strided_frames = 0;       // frames skipped by the stride option
  size_t truncated_frames = 0;     // frames cut by max_frames
  std::vector<std::string> missing_files;  // expected colour/depth/pose files that do not exist
  std::vector<std::string> empty_files;    // colour/depth files of frames kept that have 0 bytes
  std::vector<std::string> warnings;       // e.g. no groundtruth.txt, unknown cam.json keys
  PinholeCamera native_camera;     // intrinsics of the files, before undistort/resize/crop
  std::string intrinsics_source;   // where native_camera came from (built-in, cam.json, ...)
  std::string mesh_path;           // synthetic: mesh.ply when present
  std::string bounds_path;         // synthetic: bounds.json when present
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Frames served, 0..size()-1.
  virtual size_t size() const = 0;
  // Intrinsics of the frames served (after undistortion, resize and crop).
  virtual const PinholeCamera& camera() const = 0;
  // Raw depth units per metre of the files (already applied: frames carry metres).
  virtual double depth_scale() const = 0;
  virtual bool has_ground_truth() const = 0;
  // Ground truth of frame i (present = false for i out of range or datasets without it).
  virtual GtPose gt_pose(size_t i) const = 0;
  // Seconds: TUM's RGB timestamps, else frame index / 30.
  virtual double timestamp(size_t i) const = 0;
  // Reads frame i from disk. Thread-safe; errors name the file and what was expected.
  virtual Result<RgbdFrame> frame(size_t i) const = 0;
  virtual const DatasetSummary& summary() const = 0;
  const std::string& type_name() const { return summary().type; }
};

// Every frame's ground-truth pose that is present (non-finite ones included, as data), with the
// frames' timestamps; empty when the dataset has none.
Trajectory ground_truth_trajectory(const FrameSource& source);

}  // namespace unislam
