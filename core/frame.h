// One RGB-D frame: colour as float RGB in [0,1], depth in metres with 0 = invalid.
#pragma once

#include <string>

#include "core/image.h"
#include "core/se3.h"

namespace unislam {

struct RgbdFrame {
  int index = 0;            // position in the sequence (0-based, after association/dropping)
  double timestamp = 0.0;   // seconds; the frame index / 30 when the dataset has none
  ImageF color;             // width x height x 3, RGB in [0,1]
  DepthImage depth_m;       // width x height, metres, 0 = invalid
  bool has_gt_pose = false; // a ground-truth pose exists for this frame ...
  bool gt_pose_valid = false;  // ... and is finite
  SE3d world_from_cam_gt = SE3d::Identity();
  std::string color_path, depth_path;  // where the data came from (for messages)

  // Number of pixels with finite depth > 0.
  size_t valid_depth_count() const;
};

// Converts 8-bit RGB to float RGB in [0,1] and back (rounded, clamped).
ImageF to_float_rgb(const ImageU8& rgb8);
ImageU8 to_u8_rgb(const ImageF& rgb);

}  // namespace unislam
