// Report figures with OpenCV drawing (kept out of the header).
#include "reports/figures.h"

#include "reports/cv_canvas.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>

namespace unislam {

namespace detail {
ImageU8 image_from_bgr(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  ImageU8 out(rgb.cols, rgb.rows, 3);
  for (int y = 0; y < rgb.rows; ++y) std::memcpy(out.row(y), rgb.ptr(y), static_cast<size_t>(rgb.cols) * 3);
  return out;
}
cv::Mat bgr_from_image(const ImageU8& img) {
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}
}  // namespace detail

namespace {
using detail::bgr_from_image;
using detail::image_from_bgr;
}  // namespace

ImageU8 plot_trajectories_topdown(const std::vector<Vec3d>& gt, const std::vector<Vec3d>& est, int width,
                                  int height) {
  cv::Mat canvas(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<Vec3d> all;
  for (const auto& p : gt)
    if (p.allFinite()) all.push_back(p);
  const std::vector<Vec3d>& basis_pts = all.size() >= 3 ? all : est;
  Vec3d mean = Vec3d::Zero();
  int n = 0;
  for (const auto& p : basis_pts)
    if (p.allFinite()) {
      mean += p;
      ++n;
    }
  if (n == 0) return image_from_bgr(canvas);
  mean /= n;
  Mat3d cov = Mat3d::Zero();
  for (const auto& p : basis_pts)
    if (p.allFinite()) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3d> es(cov);
  const Vec3d ax = es.eigenvectors().col(2), ay = es.eigenvectors().col(1);  // largest two
  auto plane = [&](const Vec3d& p) { return Eigen::Vector2d((p - mean).dot(ax), (p - mean).dot(ay)); };
  Eigen::Vector2d lo(1e30, 1e30), hi(-1e30, -1e30);
  for (const auto* path : {&gt, &est})
    for (const auto& p : *path)
      if (p.allFinite()) {
        lo = lo.cwiseMin(plane(p));
        hi = hi.cwiseMax(plane(p));
      }
  const double margin = 40;
  const double span = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-3});
  const double scale = std::min(width, height) - 2 * margin;
  auto px = [&](const Vec3d& p) {
    const Eigen::Vector2d q = plane(p);
    const double cx = (lo.x() + hi.x()) / 2, cy = (lo.y() + hi.y()) / 2;
    return cv::Point(static_cast<int>(std::lround(width / 2.0 + (q.x() - cx) / span * scale)),
                     static_cast<int>(std::lround(height / 2.0 - (q.y() - cy) / span * scale)));
  };
  auto draw = [&](const std::vector<Vec3d>& path, const cv::Scalar& color, int thickness) {
    for (size_t i = 1; i < path.size(); ++i)
      if (path[i - 1].allFinite() && path[i].allFinite())
        cv::line(canvas, px(path[i - 1]), px(path[i]), color, thickness, cv::LINE_AA);
  };
  draw(gt, cv::Scalar(60, 160, 60), 3);   // green: ground truth
  draw(est, cv::Scalar(40, 40, 220), 1);  // red: estimate
  if (!gt.empty() && gt.front().allFinite()) cv::circle(canvas, px(gt.front()), 5, cv::Scalar(0, 0, 0), 2);
  // Scale bar: a round length near a quarter of the span.
  double bar = std::pow(10.0, std::floor(std::log10(span / 4)));
  if (span / 4 / bar > 5) bar *= 5;
  else if (span / 4 / bar > 2) bar *= 2;
  const int bar_px = static_cast<int>(bar / span * scale);
  cv::line(canvas, cv::Point(20, height - 20), cv::Point(20 + bar_px, height - 20), cv::Scalar(0, 0, 0), 2);
  char label[64];
  std::snprintf(label, sizeof(label), "%g m", bar);
  cv::putText(canvas, label, cv::Point(24 + bar_px, height - 15), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(canvas, "ground truth", cv::Point(20, 25), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(60, 160, 60), 2,
              cv::LINE_AA);
  cv::putText(canvas, "estimate", cv::Point(20, 48), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(40, 40, 220), 2,
              cv::LINE_AA);
  return image_from_bgr(canvas);
}

ImageU8 side_by_side(const std::vector<ImageU8>& images, int gap_px) {
  int h = 0;
  for (const auto& im : images) h = std::max(h, im.height);
  std::vector<cv::Mat> parts;
  for (size_t i = 0; i < images.size(); ++i) {
    cv::Mat m = bgr_from_image(images[i]);
    if (m.rows != h) cv::resize(m, m, cv::Size(std::max(1, m.cols * h / std::max(1, m.rows)), h));
    parts.push_back(m);
    if (i + 1 < images.size()) parts.push_back(cv::Mat(h, gap_px, CV_8UC3, cv::Scalar(255, 255, 255)));
  }
  cv::Mat out;
  if (parts.empty()) return ImageU8();
  cv::hconcat(parts, out);
  return image_from_bgr(out);
}

Result<LogColouredMap> colorize_log(const ImageF& map) {
  std::vector<float> logs;
  logs.reserve(map.data.size());
  for (float x : map.data)
    if (std::isfinite(x) && x > 0) logs.push_back(std::log10(x));
  if (logs.empty()) return Status::Error("no positive finite value in the map");
  std::sort(logs.begin(), logs.end());
  float lo = logs[logs.size() / 100], hi = logs[logs.size() - 1 - logs.size() / 100];
  if (!(hi > lo)) hi = lo + 1e-3f;  // a constant map: one colour, a valid range
  ImageF lg = map;
  for (float& x : lg.data) x = std::isfinite(x) && x > 0 ? std::log10(x) : lo;
  return LogColouredMap{colorize(lg, lo, hi), std::pow(10.0, static_cast<double>(lo)),
                        std::pow(10.0, static_cast<double>(hi)), map.data.size() - logs.size()};
}

}  // namespace unislam
