// Replica in the NICE-SLAM layout (results/frame%06d.jpg, results/depth%06d.png, traj.txt) and
// our synthetic generator's output (the same layout plus cam.json, mesh.ply, bounds.json).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "datasets/dataset_options.h"
#include "datasets/frame_source.h"

namespace unislam {

// NICE-SLAM's Replica camera: 1200x680, fx = fy = 600, cx = 599.5, cy = 339.5; depth 6553.5/m.
PinholeCamera replica_default_camera();
constexpr double kReplicaDepthScale = 6553.5;

// cam.json: {"width", "height", "fx", "fy", "cx", "cy"} required, "depth_scale" and the
// distortion "k1" "k2" "p1" "p2" "k3" optional. Unknown keys are reported in `unknown_keys`.
struct CamJson {
  PinholeCamera camera;
  std::optional<double> depth_scale;
  std::vector<std::string> unknown_keys;
};
Result<CamJson> read_cam_json(const std::string& path);

// Bounds as [xmin, xmax, ymin, ymax, zmin, zmax] read from a synthetic dataset's bounds.json
// ({"bounds": [[xmin, xmax], [ymin, ymax], [zmin, zmax]]} or a bare 3x2 list).
Result<std::vector<double>> read_bounds_json(const std::string& path);

// Applies ROOT/cam.json to a loader's spec (camera, depth scale, warnings for unknown keys);
// required when `synthetic`, optional otherwise.
struct SequenceSpec;
Status apply_cam_json(const std::string& root, bool synthetic, SequenceSpec* spec);

// `synthetic` requires cam.json and records mesh.ply / bounds.json when present.
Result<std::unique_ptr<FrameSource>> open_replica(const std::string& root, const DatasetOptions& options,
                                                  bool synthetic = false);

}  // namespace unislam
