// The `dataset.*` config keys (YAML or `--set dataset.KEY=VALUE`) that fill DatasetOptions:
// intrinsics and distortion, depth scale, undistortion, resize, edge crop, frame stride and the
// TUM association settings. Kept apart from the SLAM options (slam/system/options.h) because
// they act on the frames before the SLAM sees them; the key `dataset` itself (the family whose
// paper values apply) stays with the SLAM options.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/config.h"
#include "datasets/dataset_options.h"

namespace unislam {

// Every dataset.* key with its one-line meaning, in documentation order.
const std::vector<std::pair<std::string, std::string>>& dataset_option_keys();

// Reads the dataset.* keys of `cfg` into `options` (keys absent keep the value already there)
// and marks them known. Errors name the key, the file (or --set) and line, and what was
// expected: an unknown dataset.* key, a value that does not parse or is out of range, or
// intrinsics given in part (fx, fy, cx, cy, width and height go together; the distortion
// keys need them).
Status apply_dataset_config(const Config& cfg, DatasetOptions* options);

}  // namespace unislam
