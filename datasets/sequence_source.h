// The file-backed FrameSource every loader builds: a list of per-frame file paths, poses and
// timestamps plus one processing chain (colour-to-depth resize, undistortion, resize, edge crop)
// applied on each read. Loaders only parse their layout into a SequenceSpec.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "datasets/dataset_options.h"
#include "datasets/frame_source.h"

namespace unislam {

struct FrameRecord {
  std::string color_path, depth_path;
  double timestamp = 0.0;  // seconds
  GtPose gt;
};

struct SequenceSpec {
  DatasetSummary summary;               // type, root, warnings, listed/dropped counts, ...
  std::vector<FrameRecord> frames;
  PinholeCamera native_camera;          // of the depth images (and of colour unless resized)
  std::string intrinsics_source;        // for messages: "built-in Replica defaults", a path, ...
  double depth_scale = 1000.0;          // raw units per metre
  bool has_ground_truth = false;
  bool resize_color_to_depth = false;   // ScanNet: colour is larger and resized to depth size
  // Missing files the loader found itself (e.g. ScanNet pose files): path and what it is.
  std::vector<std::pair<std::string, std::string>> missing;
};

// Applies max_frames, checks that the files exist (an error naming the first missing one
// unless options.allow_missing_files) and lists the empty ones (summary.empty_files), validates resize/crop against the size, counts poses
// and, when options.prefetch_frames > 0, wraps the result in a prefetching source.
Result<std::unique_ptr<FrameSource>> make_sequence_source(SequenceSpec spec,
                                                          const DatasetOptions& options);

// Files in `dir` named prefix + decimal integer + one of `extensions` (e.g. "frame", {".jpg"};
// "" for ScanNet's 0.jpg), keyed by that integer; the first extension wins on a tie.
// An error naming `dir` when it is not a folder.
Result<std::map<long, std::string>> index_numbered_files(const std::string& dir,
                                                         const std::string& prefix,
                                                         const std::vector<std::string>& extensions);

// Small path helpers for the loaders (own namespace: generic names must not collide with
// other layers' helpers in one binary).
namespace dataset_files {
// True when `path` is an existing folder / regular file.
bool is_dir(const std::string& path);
bool is_file(const std::string& path);
// a / b as a string.
std::string join_path(const std::string& a, const std::string& b);
}  // namespace dataset_files

}  // namespace unislam
