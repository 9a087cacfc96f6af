// `unislam dataset init`: turns a folder of RGB-D images into a dataset the TUM loader opens
// (docs/own-data.md): writes cam.json (intrinsics, distortion, depth scale) and, when the folder
// has rgb/ and depth/ but no rgb.txt / depth.txt, those two lists (images paired in name order).
#pragma once

#include <string>

#include "core/camera.h"
#include "core/status.h"

namespace unislam {

struct DatasetInitOptions {
  std::string root;
  // width and height 0: taken from the first depth image.
  PinholeCamera camera;
  double depth_scale = 0;  // raw depth units per metre, required (> 0)
  double fps = 30;         // timestamps i / fps of generated lists
  bool force = false;      // replace an existing cam.json
};

struct DatasetInitResult {
  std::string cam_json;      // path written
  std::string cam_json_text; // its content
  bool wrote_lists = false;  // rgb.txt and depth.txt generated
  size_t frames = 0;         // frames listed in depth.txt
  std::string first_depth;   // the depth image whose size was used or checked
};

// cam.json text: width, height, fx, fy, cx, cy, k1, k2, p1, p2, k3, depth_scale (17 significant
// digits, read back exactly by read_cam_json).
std::string cam_json_text(const PinholeCamera& camera, double depth_scale);

// Errors (nothing written then) name the file or the option and what was expected: no folder, a
// cam.json already there without force, a non-finite or out-of-range value, a first depth image
// whose size differs from the given width and height, rgb/ and depth/ holding different numbers
// of images, one list without the other, no images at all.
Result<DatasetInitResult> init_dataset(const DatasetInitOptions& options);

}  // namespace unislam
