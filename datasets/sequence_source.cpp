// File-backed FrameSource: reads colour and depth on demand and applies the processing chain of
// the reference loaders (NICE-SLAM / Co-SLAM): colour resized to the depth size (ScanNet),
// undistortion, resize (colour bilinear, depth nearest), edge crop; depth to metres last.
#include "datasets/sequence_source.h"

#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/image_io.h"
#include "datasets/prefetch.h"

namespace unislam {
namespace fs = std::filesystem;

namespace dataset_files {
bool is_dir(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec);
}

bool is_file(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

std::string join_path(const std::string& a, const std::string& b) {
  return (fs::path(a) / b).string();
}
}  // namespace dataset_files
using namespace dataset_files;

Result<std::map<long, std::string>> index_numbered_files(const std::string& dir,
                                                         const std::string& prefix,
                                                         const std::vector<std::string>& extensions) {
  if (!is_dir(dir)) return error_at(dir, "folder not found");
  std::map<long, std::string> out;
  std::map<long, size_t> rank;  // extension rank of the file kept for each index
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    for (size_t e = 0; e < extensions.size(); ++e) {
      const std::string& ext = extensions[e];
      if (name.size() <= prefix.size() + ext.size() ||
          name.compare(name.size() - ext.size(), ext.size(), ext) != 0)
        continue;
      const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - ext.size());
      bool all_digits = !digits.empty() && digits.size() < 18;
      for (char c : digits) all_digits = all_digits && std::isdigit(static_cast<unsigned char>(c));
      if (!all_digits) continue;
      const long index = std::stol(digits);
      auto it = rank.find(index);
      if (it == rank.end() || e < it->second) {
        rank[index] = e;
        out[index] = entry.path().string();
      }
      break;
    }
  }
  if (ec) return error_at(dir, "cannot list folder: " + ec.message());
  return out;
}

namespace {

std::string size_str(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

bool has_exr_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return ext == ".exr";
}

// Raw depth units as 32-bit floats, one channel: a 16-bit PNG as stored, or a single-channel
// OpenEXR in the same raw units (depth_scale 1 for metres). Non-finite and negative EXR values
// become 0, the "no depth" value of the PNGs, so that no NaN reaches the SLAM.
Result<cv::Mat> read_raw_depth(const std::string& path) {
  cv::Mat out;
  if (has_exr_extension(path)) {
    auto img = read_exr(path);
    if (!img) return img.status();
    if (img->channels != 1)
      return error_at(path, "depth EXR has " + std::to_string(img->channels) +
                                " channels, expected 1 (channel Y, depth in raw units)");
    out.create(img->height, img->width, CV_32FC1);
    for (int y = 0; y < img->height; ++y) {
      const float* src = img->row(y);
      float* dst = out.ptr<float>(y);
      for (int x = 0; x < img->width; ++x) dst[x] = std::isfinite(src[x]) && src[x] > 0 ? src[x] : 0.0f;
    }
    return out;
  }
  auto raw = read_u16(path);
  if (!raw) return raw.status();
  cv::Mat(raw->height, raw->width, CV_16UC1, raw->data.data()).convertTo(out, CV_32F);
  return out;
}

class SequenceSource final : public FrameSource {
 public:
  SequenceSource(SequenceSpec spec, const DatasetOptions& options)
      : frames_(std::move(spec.frames)),
        native_(spec.native_camera),
        intrinsics_source_(std::move(spec.intrinsics_source)),
        depth_scale_(spec.depth_scale),
        has_gt_(spec.has_ground_truth),
        resize_color_to_depth_(spec.resize_color_to_depth),
        summary_(std::move(spec.summary)) {
    camera_ = native_;
    if (options.undistort && !native_.distortion.is_zero()) {
      const cv::Matx33d k(native_.fx, 0, native_.cx, 0, native_.fy, native_.cy, 0, 0, 1);
      const auto& d = native_.distortion;
      const cv::Vec<double, 5> dist(d.k1, d.k2, d.p1, d.p2, d.k3);
      // Same K before and after (cv::undistort's default), so only the distortion disappears.
      cv::initUndistortRectifyMap(k, dist, cv::noArray(), k, cv::Size(native_.width, native_.height),
                                  CV_32FC1, map_x_, map_y_);
      undistort_ = true;
      camera_.distortion = Distortion{};
    }
    if (options.resize_width > 0) {
      resize_ = cv::Size(options.resize_width, options.resize_height);
      camera_ = camera_.scaled(static_cast<double>(options.resize_width) / native_.width,
                               static_cast<double>(options.resize_height) / native_.height);
      camera_.width = options.resize_width;
      camera_.height = options.resize_height;
    }
    crop_ = options.crop_edge;
    if (crop_ > 0) camera_ = camera_.cropped(crop_);
    summary_.frame_count = frames_.size();
    summary_.native_camera = native_;
    summary_.intrinsics_source = intrinsics_source_;
  }

  size_t size() const override { return frames_.size(); }
  const PinholeCamera& camera() const override { return camera_; }
  double depth_scale() const override { return depth_scale_; }
  bool has_ground_truth() const override { return has_gt_; }
  GtPose gt_pose(size_t i) const override { return i < frames_.size() ? frames_[i].gt : GtPose{}; }
  double timestamp(size_t i) const override {
    return i < frames_.size() ? frames_[i].timestamp : 0.0;
  }
  const DatasetSummary& summary() const override { return summary_; }

  Result<RgbdFrame> frame(size_t i) const override {
    if (i >= frames_.size())
      return error_at(summary_.root, "frame index " + std::to_string(i) + " out of range (the " +
                                         summary_.type + " sequence has " +
                                         std::to_string(frames_.size()) + " frames)");
    const FrameRecord& rec = frames_[i];
    auto color8 = read_rgb8(rec.color_path);
    if (!color8) return color8.status();
    auto raw = read_raw_depth(rec.depth_path);
    if (!raw) return raw.status();
    cv::Mat depth = *raw;
    if (depth.cols != native_.width || depth.rows != native_.height)
      return error_at(rec.depth_path, "depth image is " + size_str(depth.cols, depth.rows) +
                                          ", expected " + size_str(native_.width, native_.height) +
                                          " (width and height of " + intrinsics_source_ + ")");
    if (!resize_color_to_depth_ && (color8->width != depth.cols || color8->height != depth.rows))
      return error_at(rec.color_path, "colour image is " + size_str(color8->width, color8->height) +
                                          " but its depth image " + rec.depth_path + " is " +
                                          size_str(depth.cols, depth.rows) +
                                          " (expected equal sizes)");
    cv::Mat color(color8->height, color8->width, CV_8UC3, color8->data.data());
    if (resize_color_to_depth_ && color.size() != depth.size()) {
      cv::Mat resized;
      cv::resize(color, resized, depth.size(), 0, 0, cv::INTER_LINEAR);
      color = resized;
    }
    if (undistort_) {
      cv::Mat c2, d2;
      cv::remap(color, c2, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
      // Nearest for depth: interpolating across an occlusion edge would invent surfaces.
      cv::remap(depth, d2, map_x_, map_y_, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar::all(0));
      color = c2;
      depth = d2;
    }
    if (resize_.width > 0 && resize_ != depth.size()) {
      cv::Mat c2, d2;
      cv::resize(color, c2, resize_, 0, 0, cv::INTER_LINEAR);
      cv::resize(depth, d2, resize_, 0, 0, cv::INTER_NEAREST);
      color = c2;
      depth = d2;
    }
    if (crop_ > 0) {
      const cv::Rect roi(crop_, crop_, depth.cols - 2 * crop_, depth.rows - 2 * crop_);
      color = color(roi);
      depth = depth(roi);
    }
    RgbdFrame f;
    f.index = static_cast<int>(i);
    f.timestamp = rec.timestamp;
    f.color_path = rec.color_path;
    f.depth_path = rec.depth_path;
    f.has_gt_pose = rec.gt.present;
    f.gt_pose_valid = rec.gt.valid;
    f.world_from_cam_gt = rec.gt.world_from_cam;
    f.color = ImageF(color.cols, color.rows, 3);
    f.depth_m = DepthImage(depth.cols, depth.rows, 1);
    const float inv_scale = static_cast<float>(1.0 / depth_scale_);
    for (int y = 0; y < color.rows; ++y) {
      const uint8_t* c = color.ptr<uint8_t>(y);
      float* out = f.color.row(y);
      for (int x = 0; x < color.cols * 3; ++x) out[x] = c[x] * (1.0f / 255.0f);
      const float* d = depth.ptr<float>(y);
      float* dm = f.depth_m.row(y);
      for (int x = 0; x < depth.cols; ++x) dm[x] = d[x] * inv_scale;
    }
    return f;
  }

 private:
  std::vector<FrameRecord> frames_;
  PinholeCamera native_, camera_;
  std::string intrinsics_source_;
  double depth_scale_;
  bool has_gt_;
  bool resize_color_to_depth_;
  bool undistort_ = false;
  cv::Mat map_x_, map_y_;
  cv::Size resize_{0, 0};
  int crop_ = 0;
  DatasetSummary summary_;
};

}  // namespace

Result<std::unique_ptr<FrameSource>> make_sequence_source(SequenceSpec spec,
                                                          const DatasetOptions& options) {
  Status s = options.Check();
  if (!s) return s;
  const std::string what_cam = spec.intrinsics_source;
  const std::string bad_cam = spec.native_camera.Check().message();
  if (!bad_cam.empty()) return error_at(what_cam, "invalid intrinsics: " + bad_cam);
  if (!(std::isfinite(spec.depth_scale) && spec.depth_scale > 0))
    return error_at(spec.summary.root, "depth scale must be a positive number, got " +
                                           std::to_string(spec.depth_scale));
  if (spec.frames.empty())
    return error_at(spec.summary.root, "no frames found (expected a " + spec.summary.type + " dataset)");

  spec.summary.listed_frames = std::max(spec.summary.listed_frames, spec.frames.size());
  if (options.stride > 1) {
    // Frames keep their own timestamps and poses; only the served index is renumbered.
    std::vector<FrameRecord> kept;
    for (size_t i = 0; i < spec.frames.size(); i += static_cast<size_t>(options.stride))
      kept.push_back(std::move(spec.frames[i]));
    spec.summary.strided_frames = spec.frames.size() - kept.size();
    spec.frames = std::move(kept);
  }
  if (options.max_frames > 0 && spec.frames.size() > static_cast<size_t>(options.max_frames)) {
    spec.summary.truncated_frames = spec.frames.size() - options.max_frames;
    spec.frames.resize(options.max_frames);
  }

  // Size after resize and crop must leave an image.
  const int w = options.resize_width > 0 ? options.resize_width : spec.native_camera.width;
  const int h = options.resize_height > 0 ? options.resize_height : spec.native_camera.height;
  if (2 * options.crop_edge >= w || 2 * options.crop_edge >= h)
    return Status::Error("crop_edge " + std::to_string(options.crop_edge) + " leaves no image of " +
                         size_str(w, h) + " (expected crop_edge < " +
                         std::to_string((std::min(w, h) + 1) / 2) + ")");

  // Missing files: the loader's own (pose files) and every colour/depth file of the frames kept.
  // Empty ones are listed too (one stat each, as cheap as the existence check); reading such a
  // frame fails, like any unreadable frame, and `dataset info` reports them as errors.
  auto& missing = spec.missing;
  auto check_file = [&](const std::string& path, const std::string& what) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      missing.emplace_back(path, what);
      return;
    }
    if (fs::file_size(path, ec) == 0 && !ec) spec.summary.empty_files.push_back(path);
  };
  for (size_t i = 0; i < spec.frames.size(); ++i) {
    check_file(spec.frames[i].color_path, "the colour image of frame " + std::to_string(i));
    check_file(spec.frames[i].depth_path, "the depth image of frame " + std::to_string(i));
  }
  for (const auto& [path, what] : missing) spec.summary.missing_files.push_back(path);
  if (!missing.empty() && !options.allow_missing_files)
    return error_at(missing.front().first,
                    "file not found (expected " + missing.front().second + "; " +
                        std::to_string(missing.size()) + " missing file(s) in all)");

  spec.summary.gt_pose_count = 0;
  spec.summary.invalid_pose_count = 0;
  for (const auto& f : spec.frames) {
    spec.summary.gt_pose_count += f.gt.present ? 1 : 0;
    spec.summary.invalid_pose_count += (f.gt.present && !f.gt.valid) ? 1 : 0;
  }
  std::unique_ptr<FrameSource> source = std::make_unique<SequenceSource>(std::move(spec), options);
  if (options.prefetch_frames > 0)
    source = make_prefetching_source(std::move(source), options.prefetch_frames);
  return source;
}

}  // namespace unislam
