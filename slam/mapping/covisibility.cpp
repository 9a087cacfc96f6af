// Co-visibility scores and BA window selection.
#include "slam/mapping/covisibility.h"

#include <algorithm>
#include <cmath>

namespace unislam {

Status CovisibilityOptions::Check() const {
  if (pixels < 1) return Status::Error("mapping.covisibility.pixels must be >= 1");
  if (points_per_ray < 1) return Status::Error("mapping.covisibility.points_per_ray must be >= 1");
  if (!(near_factor > 0) || !(far_offset_m >= 0)) return Status::Error("covisibility range must be positive");
  if (!(border_px >= 0)) return Status::Error("covisibility border_px must be >= 0");
  return Status::Ok();
}

std::vector<Vec3d> covisibility_points(const RgbdFrame& frame, const PinholeCamera& cam,
                                       const SE3d& world_from_cam, const CovisibilityOptions& opt,
                                       Rng& rng) {
  std::vector<uint32_t> valid;
  const auto& d = frame.depth_m;
  for (uint32_t i = 0; i < d.data.size(); ++i)
    if (std::isfinite(d.data[i]) && d.data[i] > 0) valid.push_back(i);
  std::vector<Vec3d> pts;
  if (valid.empty()) return pts;
  pts.reserve(static_cast<size_t>(opt.pixels) * opt.points_per_ray);
  for (int k = 0; k < opt.pixels; ++k) {
    const uint32_t idx = valid[rng.uniform_int(valid.size())];
    const int x = static_cast<int>(idx % d.width), y = static_cast<int>(idx / d.width);
    const double depth = d.data[idx];
    const double z0 = opt.near_factor * depth, z1 = depth + opt.far_offset_m;
    const Vec3d dir = cam.pixel_center_ray(x, y);
    for (int s = 0; s < opt.points_per_ray; ++s) {
      const double t = opt.points_per_ray == 1 ? 0.5 : static_cast<double>(s) / (opt.points_per_ray - 1);
      pts.push_back(world_from_cam * (dir * (z0 + t * (z1 - z0))));
    }
  }
  return pts;
}

double covisibility_score(const std::vector<Vec3d>& points_in_world, const PinholeCamera& cam,
                          const SE3d& keyframe_world_from_cam, const CovisibilityOptions& opt) {
  if (points_in_world.empty()) return 0.0;
  const SE3d cam_from_world = inverse(keyframe_world_from_cam);
  size_t inside = 0;
  for (const Vec3d& p : points_in_world) {
    const Vec3d pc = cam_from_world * p;
    if (!(pc.z() > 0)) continue;
    const auto uv = cam.project(pc);
    if (uv && cam.in_image(uv->x(), uv->y(), opt.border_px)) ++inside;
  }
  return static_cast<double>(inside) / static_cast<double>(points_in_world.size());
}

std::vector<double> covisibility_scores(const std::vector<Vec3d>& points_in_world, const PinholeCamera& cam,
                                        const KeyframeDatabase& kfs, const CovisibilityOptions& opt) {
  std::vector<double> s(kfs.size(), 0.0);
  for (size_t i = 0; i < kfs.size(); ++i) s[i] = covisibility_score(points_in_world, cam, kfs[i].world_from_cam, opt);
  return s;
}

std::vector<int> select_local_window(const std::vector<double>& scores, int window, bool overlap_only) {
  // Only keyframes that overlap the current frame (paper 3.4: "only keyframes that visually
  // overlap"); a short overlap list gives a short window, never one padded with keyframes that
  // see nothing of the current frame (which would turn local BA into global BA).
  std::vector<int> order;
  for (size_t k = 0; k < scores.size(); ++k)
    if (scores[k] > 0 || !overlap_only) order.push_back(static_cast<int>(k));
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    if (scores[a] != scores[b]) return scores[a] > scores[b];
    return a > b;
  });
  const size_t keep = std::min(order.size(), static_cast<size_t>(std::max(0, window - 1)));
  std::vector<int> out(order.begin(), order.begin() + keep);
  std::sort(out.begin(), out.end());
  return out;
}

LoopCandidate detect_loop(const std::vector<double>& scores, const KeyframeDatabase& kfs, int current_frame,
                          double tau_cov, int min_frame_gap) {
  LoopCandidate best;
  for (size_t i = 0; i < scores.size() && i < kfs.size(); ++i) {
    if (current_frame - kfs[i].frame_index <= min_frame_gap) continue;
    if (scores[i] > tau_cov && scores[i] > best.score) {
      best.found = true;
      best.keyframe = static_cast<int>(i);
      best.score = scores[i];
    }
  }
  return best;
}

std::vector<int> loop_window(const LoopCandidate& loop, const KeyframeDatabase& kfs) {
  std::vector<int> out;
  if (!loop.found) return out;
  for (size_t i = static_cast<size_t>(loop.keyframe); i < kfs.size(); ++i) out.push_back(static_cast<int>(i));
  return out;
}

}  // namespace unislam
