// dataset.* config keys -> DatasetOptions, with the key, file and line in every error.
#include "datasets/dataset_config.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace unislam {

namespace {
constexpr const char* kIntrinsicKeys[] = {"dataset.width", "dataset.height", "dataset.fx",
                                          "dataset.fy",    "dataset.cx",     "dataset.cy"};
constexpr const char* kDistortionKeys[] = {"dataset.k1", "dataset.k2", "dataset.p1", "dataset.p2", "dataset.k3"};
}  // namespace

const std::vector<std::pair<std::string, std::string>>& dataset_option_keys() {
  static const std::vector<std::pair<std::string, std::string>> keys = {
      {"dataset.width", "native image width in pixels (with height, fx, fy, cx, cy: replaces cam.json / built-in)"},
      {"dataset.height", "native image height in pixels"},
      {"dataset.fx", "focal length x in pixels, native size"},
      {"dataset.fy", "focal length y in pixels, native size"},
      {"dataset.cx", "principal point x in pixels (pixel centres at integers)"},
      {"dataset.cy", "principal point y in pixels"},
      {"dataset.k1", "radial distortion k1 (OpenCV model; needs the six intrinsics keys)"},
      {"dataset.k2", "radial distortion k2"},
      {"dataset.p1", "tangential distortion p1"},
      {"dataset.p2", "tangential distortion p2"},
      {"dataset.k3", "radial distortion k3"},
      {"dataset.depth_scale", "raw depth units per metre (RealSense 1000, TUM 5000; default: cam.json, else the layout's)"},
      {"dataset.undistort", "remove lens distortion with OpenCV before resize and crop (true/false)"},
      {"dataset.resize_width", "output width after resizing, intrinsics scaled (with resize_height; 0 = native)"},
      {"dataset.resize_height", "output height after resizing (0 = native)"},
      {"dataset.crop_edge", "pixels removed on every side after resizing; cx and cy shift by it"},
      {"dataset.stride", "keep every N-th frame (1 = all)"},
      {"dataset.tum_max_time_diff_s", "TUM layout: colour-depth-pose association tolerance in seconds"},
      {"dataset.tum_first_pose_identity", "TUM layout: ground truth relative to the first frame's pose (true/false)"},
  };
  return keys;
}

Status apply_dataset_config(const Config& cfg, DatasetOptions* options) {
  const auto& keys = dataset_option_keys();
  for (const std::string& key : cfg.keys_with_prefix("dataset.")) {
    const bool known = std::any_of(keys.begin(), keys.end(), [&](const auto& k) { return k.first == key; });
    if (!known) {
      const Config::Entry& e = cfg.entries().at(key);
      std::string list;
      for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k.first;
      return Status::Error(e.file + (e.line > 0 ? ":" + std::to_string(e.line) : std::string()) +
                           ": unknown key '" + key + "' (expected one of " + list + ")");
    }
  }
  auto where = [&](const std::string& key) {
    const Config::Entry& e = cfg.entries().at(key);
    return e.file + (e.line > 0 ? ":" + std::to_string(e.line) : std::string());
  };
  auto range_error = [&](const std::string& key, const std::string& expected) {
    return Status::Error(where(key) + ": key '" + key + "' expected " + expected + ", got '" +
                         cfg.entries().at(key).value + "'");
  };
  // Only keys present are read: absent ones keep what the caller (or the loader) decided.
  auto read_double = [&](const char* key, double* out) -> Status {
    if (!cfg.has(key)) return Status::Ok();
    auto v = cfg.get_double(key, 0.0);
    if (!v) return v.status();
    *out = *v;
    return Status::Ok();
  };
  auto read_int = [&](const char* key, int lo, int hi, const std::string& expected, int* out) -> Status {
    if (!cfg.has(key)) return Status::Ok();
    auto v = cfg.get_int(key, 0);
    if (!v) return v.status();
    if (*v < lo || *v > hi) return range_error(key, expected);
    *out = static_cast<int>(*v);
    return Status::Ok();
  };
  auto read_bool = [&](const char* key, bool* out) -> Status {
    if (!cfg.has(key)) return Status::Ok();
    auto v = cfg.get_bool(key, false);
    if (!v) return v.status();
    *out = *v;
    return Status::Ok();
  };

  // Intrinsics: all six or none; a partial set would silently mix two cameras.
  std::vector<std::string> given, missing;
  for (const char* k : kIntrinsicKeys) (cfg.has(k) ? given : missing).push_back(k);
  if (!given.empty() && !missing.empty())
    return Status::Error(where(given.front()) + ": key '" + given.front() + "' needs '" + missing.front() +
                         "' as well (dataset.width, height, fx, fy, cx and cy go together)");
  for (const char* k : kDistortionKeys)
    if (cfg.has(k) && given.empty())
      return Status::Error(where(k) + ": key '" + std::string(k) +
                           "' needs the intrinsics keys dataset.width, height, fx, fy, cx and cy");
  if (!given.empty()) {
    PinholeCamera cam;
    constexpr int kMaxSide = 100000;
    Status s = read_int("dataset.width", 1, kMaxSide, "an integer in [1, 100000] pixels", &cam.width);
    if (s) s = read_int("dataset.height", 1, kMaxSide, "an integer in [1, 100000] pixels", &cam.height);
    for (auto [key, dst] : {std::pair<const char*, double*>{"dataset.fx", &cam.fx}, {"dataset.fy", &cam.fy},
                            {"dataset.cx", &cam.cx}, {"dataset.cy", &cam.cy}, {"dataset.k1", &cam.distortion.k1},
                            {"dataset.k2", &cam.distortion.k2}, {"dataset.p1", &cam.distortion.p1},
                            {"dataset.p2", &cam.distortion.p2}, {"dataset.k3", &cam.distortion.k3}})
      if (s) s = read_double(key, dst);
    if (!s) return s;
    if (!(cam.fx > 0)) return range_error("dataset.fx", "a positive focal length in pixels");
    if (!(cam.fy > 0)) return range_error("dataset.fy", "a positive focal length in pixels");
    options->intrinsics = cam;
  }
  if (cfg.has("dataset.depth_scale")) {
    double scale = 0;
    if (Status s = read_double("dataset.depth_scale", &scale); !s) return s;
    if (!(scale > 0)) return range_error("dataset.depth_scale", "a positive number of raw units per metre");
    options->depth_scale = scale;
  }
  constexpr int kMaxInt = 1 << 30;
  Status s = read_bool("dataset.undistort", &options->undistort);
  if (s) s = read_int("dataset.resize_width", 0, kMaxInt, "an integer >= 0 (0 = native size)", &options->resize_width);
  if (s) s = read_int("dataset.resize_height", 0, kMaxInt, "an integer >= 0 (0 = native size)", &options->resize_height);
  if (s) s = read_int("dataset.crop_edge", 0, kMaxInt, "an integer >= 0", &options->crop_edge);
  if (s) s = read_int("dataset.stride", 1, kMaxInt, "an integer >= 1 (1 = every frame)", &options->stride);
  if (s) s = read_bool("dataset.tum_first_pose_identity", &options->tum_first_pose_identity);
  if (s && cfg.has("dataset.tum_max_time_diff_s")) {
    double dt = 0;
    s = read_double("dataset.tum_max_time_diff_s", &dt);
    if (s && !(dt > 0)) return range_error("dataset.tum_max_time_diff_s", "a positive number of seconds");
    if (s) options->tum_max_time_diff_s = dt;
  }
  if (!s) return s;
  if ((options->resize_width == 0) != (options->resize_height == 0)) {
    const char* key = cfg.has("dataset.resize_width") ? "dataset.resize_width" : "dataset.resize_height";
    if (cfg.has(key))
      return Status::Error(where(key) + ": dataset.resize_width and dataset.resize_height go together (both > 0, "
                                        "or both 0 for the native size)");
  }
  return options->Check();
}

}  // namespace unislam
