// ScanNet loader (exported .sens layout as NICE-SLAM reads it): color/N.jpg, depth/N.png (mm),
// pose/N.txt (4x4 camera-to-world, -inf when tracking was lost), intrinsic/intrinsic_depth.txt;
// all of them either in the scene folder or in scene/frames/ (NICE-SLAM's copy).
#pragma once

#include <memory>
#include <string>

#include "core/se3.h"
#include "datasets/dataset_options.h"
#include "datasets/frame_source.h"

namespace unislam {

constexpr double kScanNetDepthScale = 1000.0;

// A whitespace-separated 4x4 matrix file (4 lines of 4 numbers; inf/nan accepted as data).
Result<Mat4d> read_matrix4(const std::string& path);

Result<std::unique_ptr<FrameSource>> open_scannet(const std::string& root, const DatasetOptions& options);

}  // namespace unislam
