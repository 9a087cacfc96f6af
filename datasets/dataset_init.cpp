// Writing cam.json (and the TUM lists when missing) for a user's RGB-D folder.
#include "datasets/dataset_init.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <tuple>
#include <vector>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "datasets/sequence_source.h"
#include "datasets/tum.h"

namespace unislam {
using namespace dataset_files;
namespace fs = std::filesystem;

namespace {

std::string lower_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return ext;
}

// Image files directly in `dir` with one of `extensions`, sorted by name.
std::vector<std::string> list_images(const std::string& dir, const std::vector<std::string>& extensions) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const std::string ext = lower_extension(entry.path());
    if (std::find(extensions.begin(), extensions.end(), ext) != extensions.end())
      out.push_back(entry.path().filename().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// `timestamp folder/name` lines, timestamps i / fps with microsecond precision.
std::string list_text(const std::string& what, const std::string& folder, const std::vector<std::string>& names,
                      double fps) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", fps);
  std::string text = "# " + what + "\n# written by unislam dataset init: images in name order, timestamp = index / " +
                     buf + "\n# timestamp filename\n";
  for (size_t i = 0; i < names.size(); ++i) {
    std::snprintf(buf, sizeof(buf), "%.6f ", static_cast<double>(i) / fps);
    text += buf + folder + "/" + names[i] + "\n";
  }
  return text;
}

Status check_value(const char* option, double v, bool positive) {
  if (!std::isfinite(v) || (positive && !(v > 0))) {
    char got[32];
    std::snprintf(got, sizeof(got), "%g", v);
    return Status::Error(std::string("option ") + option + ": expected a " + (positive ? "positive " : "") +
                         "finite number, got " + got);
  }
  return Status::Ok();
}

// Width and height of a depth image (16-bit PNG or single-channel EXR).
Status depth_image_size(const std::string& path, int* w, int* h) {
  if (lower_extension(path) == ".exr") {
    auto img = read_exr(path);
    if (!img) return img.status();
    *w = img->width;
    *h = img->height;
    return Status::Ok();
  }
  auto img = read_u16(path);
  if (!img) return img.status();
  *w = img->width;
  *h = img->height;
  return Status::Ok();
}

}  // namespace

std::string cam_json_text(const PinholeCamera& c, double depth_scale) {
  char buf[640];
  std::snprintf(buf, sizeof(buf),
                "{\n  \"width\": %d,\n  \"height\": %d,\n  \"fx\": %.17g,\n  \"fy\": %.17g,\n  \"cx\": %.17g,\n"
                "  \"cy\": %.17g,\n  \"k1\": %.17g,\n  \"k2\": %.17g,\n  \"p1\": %.17g,\n  \"p2\": %.17g,\n"
                "  \"k3\": %.17g,\n  \"depth_scale\": %.17g\n}\n",
                c.width, c.height, c.fx, c.fy, c.cx, c.cy, c.distortion.k1, c.distortion.k2, c.distortion.p1,
                c.distortion.p2, c.distortion.k3, depth_scale);
  return buf;
}

Result<DatasetInitResult> init_dataset(const DatasetInitOptions& opt) {
  const std::string& root = opt.root;
  if (!is_dir(root)) return error_at(root, "dataset folder not found (expected a folder with rgb/ and depth/)");
  DatasetInitResult res;
  res.cam_json = join_path(root, "cam.json");
  if (is_file(res.cam_json) && !opt.force)
    return error_at(res.cam_json, "already exists (pass --force to overwrite it)");

  // Values first: nothing is written for a bad one.
  const PinholeCamera& c = opt.camera;
  const auto& d = c.distortion;
  for (auto [name, v, positive] : {std::tuple<const char*, double, bool>{"--fx", c.fx, true}, {"--fy", c.fy, true},
                                   {"--cx", c.cx, false}, {"--cy", c.cy, false}, {"--k1", d.k1, false},
                                   {"--k2", d.k2, false}, {"--p1", d.p1, false}, {"--p2", d.p2, false},
                                   {"--k3", d.k3, false}, {"--depth-scale", opt.depth_scale, true},
                                   {"--fps", opt.fps, true}})
    if (Status s = check_value(name, v, positive); !s) return s;
  if (c.width < 0 || c.height < 0 || c.width > 100000 || c.height > 100000 || (c.width == 0) != (c.height == 0))
    return Status::Error("options --width and --height: expected both in [1, 100000] pixels (or both left out to "
                         "take them from the first depth image), got " +
                         std::to_string(c.width) + " x " + std::to_string(c.height));

  // The frame lists: the folder's own, else generated from rgb/ and depth/.
  const std::string rgb_txt = join_path(root, "rgb.txt"), depth_txt = join_path(root, "depth.txt");
  const bool has_rgb_txt = is_file(rgb_txt), has_depth_txt = is_file(depth_txt);
  std::vector<std::string> depth_files;
  std::string rgb_list, depth_list;
  if (has_rgb_txt != has_depth_txt)
    return error_at(has_rgb_txt ? depth_txt : rgb_txt,
                    std::string("file not found (") + (has_rgb_txt ? "rgb.txt" : "depth.txt") +
                        " exists; expected both lists, or neither and the folders rgb/ and depth/)");
  if (has_rgb_txt) {
    auto text = read_file(depth_txt);
    if (!text) return text.status();
    auto list = parse_tum_list(*text, depth_txt);
    if (!list) return list.status();
    if (list->empty()) return error_at(depth_txt, "no frames listed (expected 'timestamp depth/NAME.png' lines)");
    for (const auto& e : *list) depth_files.push_back(join_path(root, e.file));
  } else {
    const std::string rgb_dir = join_path(root, "rgb"), depth_dir = join_path(root, "depth");
    for (const std::string& dir : {rgb_dir, depth_dir})
      if (!is_dir(dir))
        return error_at(dir, "folder not found (expected rgb/ with colour PNG or JPEG images and depth/ with "
                             "16-bit PNG or EXR depth images, or the lists rgb.txt and depth.txt)");
    const auto colours = list_images(rgb_dir, {".png", ".jpg", ".jpeg"});
    const auto depths = list_images(depth_dir, {".png", ".exr"});
    if (colours.empty()) return error_at(rgb_dir, "no colour images (expected .png or .jpg files)");
    if (depths.empty()) return error_at(depth_dir, "no depth images (expected 16-bit .png or .exr files)");
    if (colours.size() != depths.size())
      return error_at(root, "rgb/ holds " + std::to_string(colours.size()) + " images but depth/ holds " +
                                std::to_string(depths.size()) +
                                " (expected one depth image per colour image, paired in name order; with other "
                                "timestamps write rgb.txt and depth.txt, docs/own-data.md)");
    rgb_list = list_text("color images", "rgb", colours, opt.fps);
    depth_list = list_text("depth maps", "depth", depths, opt.fps);
    for (const auto& n : depths) depth_files.push_back(join_path(depth_dir, n));
  }
  res.frames = depth_files.size();
  res.first_depth = depth_files.front();

  // The size: the first depth image's, which the given width and height must match.
  int w = 0, h = 0;
  if (Status s = depth_image_size(res.first_depth, &w, &h); !s) return s;
  PinholeCamera cam = c;
  if (cam.width == 0) {
    cam.width = w;
    cam.height = h;
  } else if (cam.width != w || cam.height != h) {
    return error_at(res.first_depth, "depth image is " + std::to_string(w) + "x" + std::to_string(h) +
                                         ", expected " + std::to_string(cam.width) + "x" +
                                         std::to_string(cam.height) + " (--width and --height)");
  }
  if (Status s = cam.Check(); !s) return Status::Error("invalid intrinsics: " + s.message());

  if (!rgb_list.empty()) {
    if (Status s = write_file_atomic(rgb_txt, rgb_list); !s) return s;
    if (Status s = write_file_atomic(depth_txt, depth_list); !s) return s;
    res.wrote_lists = true;
  }
  res.cam_json_text = cam_json_text(cam, opt.depth_scale);
  if (Status s = write_file_atomic(res.cam_json, res.cam_json_text); !s) return s;
  return res;
}

}  // namespace unislam
