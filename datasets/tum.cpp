// TUM RGB-D loader (Sturm et al., IROS 2012). Association as NICE-SLAM's TUM_RGBD loader: each RGB
// frame takes the nearest depth image and the nearest ground-truth pose; a frame whose depth or
// pose is 0.08 s or more away is dropped. Ground truth is camera-to-world, OpenCV optical axes.
#include "datasets/tum.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numeric>
#include <sstream>

#include "core/fileutil.h"
#include "core/log.h"
#include "core/trajectory.h"
#include "datasets/replica.h"
#include "datasets/sequence_source.h"

namespace unislam {
using namespace dataset_files;
namespace fs = std::filesystem;

Result<std::vector<TumListEntry>> parse_tum_list(const std::string& text, const std::string& path) {
  std::vector<TumListEntry> out;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    // The timestamp is the first token; the file name is the rest of the line (trailing blanks
    // dropped), so that names with spaces work.
    const size_t ts_end = std::min(line.find_first_of(" \t", first), line.size());
    const std::string ts = line.substr(first, ts_end - first);
    const size_t name_begin = line.find_first_not_of(" \t", ts_end);
    std::string file = name_begin == std::string::npos ? std::string() : line.substr(name_begin);
    file.erase(file.find_last_not_of(" \t") + 1);
    char* end = nullptr;
    const double t = std::strtod(ts.c_str(), &end);
    if (file.empty() || end == ts.c_str() || *end != '\0')
      return error_at(path, line_no, "expected 'timestamp filename' (seconds, then a path), got '" + line + "'");
    if (!std::isfinite(t)) return error_at(path, line_no, "timestamp is not finite: '" + ts + "'");
    out.push_back({t, file, line_no});
  }
  return out;
}

PinholeCamera tum_camera(int freiburg) {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  // https://cvg.cit.tum.de/data/datasets/rgbd-dataset/file_formats (calibrated colour cameras).
  if (freiburg == 2) {
    c.fx = 520.9; c.fy = 521.0; c.cx = 325.1; c.cy = 249.7;
    c.distortion = {0.2312, -0.7849, -0.0033, -0.0001, 0.9172};
  } else if (freiburg == 3) {
    c.fx = 535.4; c.fy = 539.2; c.cx = 320.1; c.cy = 247.6;  // fr3 images are undistorted
  } else {
    c.fx = 517.3; c.fy = 516.5; c.cx = 318.6; c.cy = 255.3;
    c.distortion = {0.2624, -0.9531, -0.0054, 0.0026, 1.1633};
  }
  return c;
}

PinholeCamera tum_camera_for_folder(const std::string& folder, int* sequence, bool* known) {
  std::string name = fs::path(folder).lexically_normal().filename().string();
  if (name.empty()) name = fs::path(folder).lexically_normal().parent_path().filename().string();
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  int found = 0;
  for (const std::string key : {"freiburg", "fr"}) {
    for (size_t pos = name.find(key); pos != std::string::npos && !found; pos = name.find(key, pos + 1)) {
      const bool starts_word = pos == 0 || !std::isalpha(static_cast<unsigned char>(name[pos - 1]));
      const size_t d = pos + key.size();
      if (starts_word && d < name.size() && name[d] >= '1' && name[d] <= '3' &&
          (d + 1 == name.size() || !std::isdigit(static_cast<unsigned char>(name[d + 1]))))
        found = name[d] - '0';
    }
    if (found) break;
  }
  *known = found != 0;
  *sequence = found ? found : 1;
  return tum_camera(*sequence);
}

std::vector<long> associate_nearest(const std::vector<double>& query_times,
                                    const std::vector<double>& sorted_times, double max_dt) {
  std::vector<long> out(query_times.size(), -1);
  for (size_t q = 0; q < query_times.size(); ++q) {
    const double t = query_times[q];
    auto it = std::lower_bound(sorted_times.begin(), sorted_times.end(), t);
    long best = -1;
    double best_dt = 0;
    for (auto cand : {it, it == sorted_times.begin() ? sorted_times.end() : std::prev(it)}) {
      if (cand == sorted_times.end()) continue;
      const double dt = std::abs(*cand - t);
      if (best < 0 || dt < best_dt) {
        best = cand - sorted_times.begin();
        best_dt = dt;
      }
    }
    if (best >= 0 && best_dt < max_dt) out[q] = best;
  }
  return out;
}

namespace {
Result<std::vector<TumListEntry>> read_tum_list(const std::string& path) {
  if (!is_file(path)) return error_at(path, "file not found (expected 'timestamp filename' lines)");
  auto text = read_file(path);
  if (!text) return text.status();
  return parse_tum_list(*text, path);
}

// Indices of `times` ordered by time (stable), and the sorted times.
void sort_times(const std::vector<double>& times, std::vector<size_t>* order, std::vector<double>* sorted) {
  order->resize(times.size());
  std::iota(order->begin(), order->end(), size_t{0});
  std::stable_sort(order->begin(), order->end(), [&](size_t a, size_t b) { return times[a] < times[b]; });
  sorted->clear();
  for (size_t i : *order) sorted->push_back(times[i]);
}
}  // namespace

Result<std::unique_ptr<FrameSource>> open_tum(const std::string& root, const DatasetOptions& options,
                                              bool synthetic) {
  if (!is_dir(root)) return error_at(root, "dataset folder not found (expected a TUM RGB-D sequence)");
  const std::string rgb_txt = join_path(root, "rgb.txt"), depth_txt = join_path(root, "depth.txt");
  const std::string gt_txt = join_path(root, "groundtruth.txt");
  auto rgb = read_tum_list(rgb_txt);
  if (!rgb) return rgb.status();
  auto depth = read_tum_list(depth_txt);
  if (!depth) return depth.status();
  if (rgb->empty()) return error_at(rgb_txt, "no frames listed (expected 'timestamp rgb/NAME.png' lines)");
  if (depth->empty()) return error_at(depth_txt, "no frames listed (expected 'timestamp depth/NAME.png' lines)");
  // Guessing fr1 for an unknown sequence would run on the wrong camera without a word.
  int sequence = 1;
  bool known = false;
  const PinholeCamera builtin_camera = tum_camera_for_folder(root, &sequence, &known);
  if (!synthetic && !known && !options.intrinsics && !is_file(join_path(root, "cam.json")))
    return error_at(root, "the folder name says none of freiburg1, freiburg2, freiburg3 (or fr1, fr2, fr3), so the "
                          "TUM calibration is unknown; expected a cam.json beside rgb.txt (width, height, fx, fy, "
                          "cx, cy) or explicit intrinsics");
  // Frames are served in time order whatever the order of rgb.txt (depth and poses are looked
  // up by time, so their order does not matter).
  std::stable_sort(rgb->begin(), rgb->end(),
                   [](const TumListEntry& a, const TumListEntry& b) { return a.timestamp < b.timestamp; });

  SequenceSpec spec;
  spec.summary.type = synthetic ? "synthetic" : "tum";
  spec.summary.root = root;
  spec.summary.listed_frames = rgb->size();

  Trajectory gt;
  spec.has_ground_truth = is_file(gt_txt);
  if (spec.has_ground_truth) {
    auto traj = read_trajectory(gt_txt, TrajectoryFormat::kTum);
    if (!traj) return traj.status();
    gt = std::move(traj).value();
    if (gt.empty()) return error_at(gt_txt, "no poses (expected 'timestamp tx ty tz qx qy qz qw' lines)");
  } else {
    const std::string w = gt_txt + ": not found, the sequence has no ground truth";
    spec.summary.warnings.push_back(w);
    log_info(w);
  }

  std::vector<double> rgb_times, depth_times_raw;
  for (const auto& e : *rgb) rgb_times.push_back(e.timestamp);
  for (const auto& e : *depth) depth_times_raw.push_back(e.timestamp);
  std::vector<size_t> depth_order, pose_order;
  std::vector<double> depth_times, pose_times;
  sort_times(depth_times_raw, &depth_order, &depth_times);
  sort_times(gt.timestamps, &pose_order, &pose_times);
  const double max_dt = options.tum_max_time_diff_s;
  const auto depth_match = associate_nearest(rgb_times, depth_times, max_dt);
  const auto pose_match = spec.has_ground_truth ? associate_nearest(rgb_times, pose_times, max_dt)
                                                : std::vector<long>(rgb_times.size(), -1);

  for (size_t i = 0; i < rgb->size(); ++i) {
    if (depth_match[i] < 0) {
      ++spec.summary.dropped_no_depth;
      continue;
    }
    if (spec.has_ground_truth && pose_match[i] < 0) {
      ++spec.summary.dropped_no_pose;
      continue;
    }
    FrameRecord rec;
    rec.color_path = join_path(root, (*rgb)[i].file);
    rec.depth_path = join_path(root, (*depth)[depth_order[depth_match[i]]].file);
    rec.timestamp = rgb_times[i];
    if (spec.has_ground_truth) {
      rec.gt.present = true;
      rec.gt.world_from_cam = gt.world_from_cam[pose_order[pose_match[i]]];
      rec.gt.valid = is_finite(rec.gt.world_from_cam);
    }
    spec.frames.push_back(std::move(rec));
  }
  spec.summary.dropped_frames = spec.summary.dropped_no_depth + spec.summary.dropped_no_pose;
  if (spec.frames.empty())
    return error_at(rgb_txt, "no RGB frame has a depth image" +
                                 std::string(spec.has_ground_truth ? " and a pose" : "") + " within " +
                                 std::to_string(max_dt) + " s (check depth.txt / groundtruth.txt timestamps)");

  // NICE-SLAM / Co-SLAM express TUM ground truth relative to the first frame (their scene
  // bounds are in that frame).
  if (spec.has_ground_truth && options.tum_first_pose_identity && !synthetic) {
    const FrameRecord* first = nullptr;
    for (const auto& f : spec.frames)
      if (f.gt.valid) {
        first = &f;
        break;
      }
    if (first) {
      const SE3d first_from_world = inverse(first->gt.world_from_cam);
      for (auto& f : spec.frames)
        if (f.gt.valid) f.gt.world_from_cam = first_from_world * f.gt.world_from_cam;
    }
  }

  // Intrinsics: the option, then cam.json, then the calibration named by the folder.
  spec.native_camera = builtin_camera;
  spec.intrinsics_source = "the built-in TUM fr" + std::to_string(sequence) + " calibration";
  spec.depth_scale = kTumDepthScale;
  if (Status st = apply_cam_json(root, synthetic, &spec); !st) return st;
  // bounds.json is read for any TUM-layout folder, so that a user's own recording can carry
  // its scene box (docs/own-data.md); the mesh only for our generator's output.
  const std::string mesh = join_path(root, "mesh.ply"), bounds = join_path(root, "bounds.json");
  if (synthetic && is_file(mesh)) spec.summary.mesh_path = mesh;
  if (is_file(bounds)) spec.summary.bounds_path = bounds;
  if (options.intrinsics) {
    spec.native_camera = *options.intrinsics;
    spec.intrinsics_source = "the intrinsics option";
  }
  if (options.depth_scale) spec.depth_scale = *options.depth_scale;
  return make_sequence_source(std::move(spec), options);
}

}  // namespace unislam
