// ScanNet loader. Colour (1296x968) is resized to the depth size (640x480) and the depth
// intrinsics are used for both, as NICE-SLAM / Co-SLAM do. An invalid pose (-inf entries) keeps
// its frame: it is flagged, never an error.
#include "datasets/scannet.h"

#include <cstdlib>
#include <sstream>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "datasets/sequence_source.h"

namespace unislam {
using namespace dataset_files;

Result<Mat4d> read_matrix4(const std::string& path) {
  if (!is_file(path)) return error_at(path, "file not found (expected a 4x4 matrix, 4 lines of 4 numbers)");
  auto text = read_file(path);
  if (!text) return text.status();
  Mat4d m;
  std::istringstream in(*text);
  std::string line;
  int line_no = 0, row = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (row == 4) return error_at(path, line_no, "extra line after the 4 rows of a 4x4 matrix");
    std::istringstream fields(line);
    std::string tok;
    int col = 0;
    while (fields >> tok) {
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0')
        return error_at(path, line_no, "expected a number, got '" + tok + "' (4x4 matrix row)");
      if (col == 4) return error_at(path, line_no, "expected 4 numbers per row, got more");
      m(row, col++) = v;
    }
    if (col != 4) return error_at(path, line_no, "expected 4 numbers per row, got " + std::to_string(col));
    ++row;
  }
  if (row != 4) return error_at(path, "expected 4 rows of a 4x4 matrix, got " + std::to_string(row));
  return m;
}

Result<std::unique_ptr<FrameSource>> open_scannet(const std::string& root, const DatasetOptions& options) {
  if (!is_dir(root)) return error_at(root, "dataset folder not found (expected a ScanNet scene)");
  // NICE-SLAM keeps the exported frames one level down, in scene/frames/.
  const std::string frames_dir = join_path(root, "frames");
  const std::string data = !is_dir(join_path(root, "color")) && is_dir(join_path(frames_dir, "color"))
                               ? frames_dir
                               : root;
  const std::string color_dir = join_path(data, "color"), depth_dir = join_path(data, "depth");
  const std::string pose_dir = join_path(data, "pose");
  std::string intr_path = join_path(join_path(data, "intrinsic"), "intrinsic_depth.txt");
  if (!is_file(intr_path) && is_file(join_path(join_path(root, "intrinsic"), "intrinsic_depth.txt")))
    intr_path = join_path(join_path(root, "intrinsic"), "intrinsic_depth.txt");
  for (const auto& [dir, what] : {std::pair<std::string, std::string>{color_dir, "colour images N.jpg"},
                                  {depth_dir, "depth images N.png"}, {pose_dir, "poses N.txt"}})
    if (!is_dir(dir)) return error_at(dir, "folder not found (expected " + what + ")");
  auto colors = index_numbered_files(color_dir, "", {".jpg", ".png"});
  if (!colors) return colors.status();
  auto depths = index_numbered_files(depth_dir, "", {".png"});
  if (!depths) return depths.status();
  auto poses = index_numbered_files(pose_dir, "", {".txt"});
  if (!poses) return poses.status();
  if (colors->empty()) return error_at(color_dir, "no colour images (expected 0.jpg, 1.jpg, ...)");
  if (depths->empty()) return error_at(depth_dir, "no depth images (expected 0.png, 1.png, ...)");
  if (poses->empty()) return error_at(pose_dir, "no poses (expected 0.txt, 1.txt, ...)");
  // Frames are ordered by the integer in the file name (so 10.jpg follows 9.jpg).
  const long n = std::max({colors->rbegin()->first, depths->rbegin()->first, poses->rbegin()->first}) + 1;
  if (colors->size() != depths->size() || colors->size() != poses->size()) {
    // A count mismatch: name the folder whose count differs from the frame range.
    std::string detail = std::to_string(colors->size()) + " colour, " + std::to_string(depths->size()) +
                         " depth, " + std::to_string(poses->size()) + " pose files";
    const std::string& dir = static_cast<long>(colors->size()) != n ? color_dir
                             : static_cast<long>(depths->size()) != n ? depth_dir
                                                                       : pose_dir;
    if (!options.allow_missing_files)
      return error_at(dir, "count mismatch: " + detail + " for frames 0.." + std::to_string(n - 1) +
                               " (expected one of each per frame)");
  }

  SequenceSpec spec;
  spec.summary.type = "scannet";
  spec.summary.root = root;
  spec.has_ground_truth = true;
  spec.resize_color_to_depth = true;
  spec.depth_scale = options.depth_scale ? *options.depth_scale : kScanNetDepthScale;

  if (options.intrinsics) {
    spec.native_camera = *options.intrinsics;
    spec.intrinsics_source = "the intrinsics option";
  } else {
    auto k = read_matrix4(intr_path);
    if (!k) return k.status();
    PinholeCamera& c = spec.native_camera;
    c.fx = (*k)(0, 0);
    c.fy = (*k)(1, 1);
    c.cx = (*k)(0, 2);
    c.cy = (*k)(1, 2);
    // The size is the depth images' (the intrinsics file does not store it).
    auto first_depth = read_u16(depths->begin()->second);
    if (!first_depth) return first_depth.status();
    c.width = first_depth->width;
    c.height = first_depth->height;
    spec.intrinsics_source = intr_path + " (size from " + depths->begin()->second + ")";
  }

  spec.frames.resize(n);
  for (long i = 0; i < n; ++i) {
    FrameRecord& rec = spec.frames[i];
    const std::string stem = std::to_string(i);
    auto c = colors->find(i);
    rec.color_path = c != colors->end() ? c->second : join_path(color_dir, stem + ".jpg");
    auto d = depths->find(i);
    rec.depth_path = d != depths->end() ? d->second : join_path(depth_dir, stem + ".png");
    rec.timestamp = static_cast<double>(i) / 30.0;
    if (options.max_frames > 0 && i >= options.max_frames) continue;  // poses beyond are not read
    auto p = poses->find(i);
    if (p == poses->end()) {
      spec.missing.emplace_back(join_path(pose_dir, stem + ".txt"), "the pose of frame " + stem);
      continue;
    }
    auto m = read_matrix4(p->second);
    if (!m) return m.status();
    if (is_finite(*m)) {  // -inf marks lost tracking: data, flagged below
      const std::string problem = check_pose_matrix(*m, /*check_last_row=*/true);
      if (!problem.empty()) return error_at(p->second, problem);
    }
    rec.gt.present = true;
    rec.gt.valid = is_finite(*m);
    rec.gt.world_from_cam = se3_from_matrix(*m);
  }
  return make_sequence_source(std::move(spec), options);
}

}  // namespace unislam
