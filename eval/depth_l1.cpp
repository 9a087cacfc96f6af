// Depth L1 view sampling (NICE-SLAM eval_recon.py get_cam_position / viewmatrix) and rendering.
#include "eval/depth_l1.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/progress.h"
#include "core/raycaster.h"
#include "core/rng.h"
#include "eval/mesh_ops.h"

namespace unislam::eval {

bool parse_depth_l1_variant(const std::string& name, DepthL1Variant* out) {
  if (name == "all-pixels") *out = DepthL1Variant::kAllPixels;
  else if (name == "gt-valid") *out = DepthL1Variant::kGtValid;
  else return false;
  return true;
}

std::string to_string(DepthL1Variant v) { return v == DepthL1Variant::kAllPixels ? "all-pixels" : "gt-valid"; }

PinholeCamera DepthL1Options::camera() const {
  PinholeCamera k;
  k.width = width;
  k.height = height;
  k.fx = k.fy = focal_px;
  k.cx = k.cy = principal_px;
  return k;
}

namespace {
bool sees_any(const PinholeCamera& k, const SE3d& world_from_cam, const std::vector<Vec3f>& pts) {
  const Mat3d r = world_from_cam.linear().transpose();
  const Vec3d o = world_from_cam.translation();
  for (const Vec3f& p : pts) {
    const Vec3d pc = r * (p.cast<double>() - o);
    if (!(pc.z() > 0)) continue;
    const double u = k.fx * pc.x() / pc.z() + k.cx, v = k.fy * pc.y() / pc.z() + k.cy;
    if (u >= 0 && u <= k.width - 1 && v >= 0 && v <= k.height - 1) return true;
  }
  return false;
}
}  // namespace

Result<std::vector<SE3d>> sample_depth_l1_views(const TriangleMesh& gt, const DepthL1Options& opt, uint64_t seed,
                                                const std::vector<Vec3f>& unseen_points, DepthL1Redraws* redraws) {
  const Status st = check_eval_mesh(gt, "depth-l1 ground truth");
  if (!st.ok()) return st;
  if (opt.views < 1) return Status::Error("depth-l1 needs at least one view");
  if (opt.max_rejections < 0) return Status::Error("depth-l1: max_rejections must be >= 0");
  DepthL1Redraws count;
  auto box = oriented_bounding_box(gt.vertices, seed);
  if (!box.ok()) return box.status();
  const Vec3d ext = box->extents_m.cwiseProduct(opt.extent_scale);
  const PinholeCamera k = opt.camera();
  Rng rng(seed);
  std::vector<SE3d> views;
  for (int i = 0; i < opt.views; ++i) {
    bool redrawn = false;
    for (int attempt = 0;; ++attempt) {
      if (attempt > opt.max_rejections)
        return Status::Error("depth-l1: found only " + std::to_string(i) + " of the " + std::to_string(opt.views) +
                             " views that see none of the " + std::to_string(unseen_points.size()) +
                             " unseen points: every one of the " + std::to_string(opt.max_rejections + 1) +
                             " poses drawn for view " + std::to_string(i) +
                             " saw one (depth_l1.max_rejections); ask for fewer views, allow more redraws, or "
                             "turn the unseen points off (depth_l1.use_unseen=false)");
      // trimesh.sample.volume_rectangular: uniform in the (scaled) box, then the box pose.
      Vec3d in_box;
      for (int a = 0; a < 3; ++a) in_box[a] = (rng.uniform() - 0.5) * ext[a];
      const Vec3d origin = box->world_from_box * in_box + box->center_world + opt.origin_shift_m;
      Vec3d target;
      for (int a = 0; a < 3; ++a)
        target[a] = std::round(rng.uniform(-opt.target_range_m, opt.target_range_m) * 100.0) / 100.0;
      const Vec3d z = (target - origin).normalized();
      const Vec3d x = opt.up_hint.cross(z).normalized();
      const Vec3d y = z.cross(x).normalized();
      if (!x.allFinite() || !y.allFinite()) continue;  // view along the up hint: redraw
      SE3d pose = SE3d::Identity();
      pose.linear().col(0) = x;
      pose.linear().col(1) = y;
      pose.linear().col(2) = z;
      pose.translation() = origin;
      if (!unseen_points.empty() && sees_any(k, pose, unseen_points)) {
        redrawn = true;
        ++count.draws_rejected;
        continue;
      }
      views.push_back(pose);
      if (redrawn) ++count.views_redrawn;
      count.most_rejected = std::max(count.most_rejected, static_cast<size_t>(attempt));
      break;
    }
  }
  if (redraws) *redraws = count;
  return views;
}

Result<DepthL1Result> depth_l1(const TriangleMesh& gt, const TriangleMesh& rec, const std::vector<SE3d>& views,
                               const DepthL1Options& opt) {
  Status st = check_eval_mesh(gt, "depth-l1 ground truth");
  if (!st.ok()) return st;
  st = check_eval_mesh(rec, "depth-l1 reconstruction");
  if (!st.ok()) return st;
  if (views.empty()) return Status::Error("depth-l1: no views");
  const PinholeCamera k = opt.camera();
  const std::string cam_problem = k.Check().message();
  if (!cam_problem.empty()) return Status::Error("depth-l1 camera: " + cam_problem);
  const RayCaster rc_gt(gt), rc_rec(rec);
  CameraRenderOptions ro;
  ro.near_m = opt.near_m;
  ro.far_m = opt.far_m;
  DepthL1Result r;
  r.variant = to_string(opt.variant);
  std::vector<double> per_view;
  // Per view on a terminal (silent when stderr is not one: logs, CI).
  ProgressBar bar(static_cast<int64_t>(views.size()), "eval depth-l1 views");
  for (size_t v = 0; v < views.size(); ++v) {
    bar.tick(v == 0 ? 0 : 1);
    if (!is_finite(views[v])) return Status::Error("depth-l1: view pose " + std::to_string(v) + " is not finite");
    const CameraRender dg = rc_gt.render(k, views[v], ro);
    const CameraRender dr = rc_rec.render(k, views[v], ro);
    r.rays_cast += 2ull * static_cast<uint64_t>(k.width) * k.height;
    double sum = 0;
    size_t n = 0;
    for (size_t p = 0; p < dg.depth_m.data.size(); ++p) {
      const double g = dg.depth_m.data[p], e = dr.depth_m.data[p];
      if (opt.variant == DepthL1Variant::kGtValid && !(g > 0 && g < opt.gt_valid_max_m)) continue;
      sum += std::abs(g - e);
      ++n;
    }
    if (opt.variant == DepthL1Variant::kGtValid && n <= static_cast<size_t>(opt.gt_valid_min_pixels)) {
      ++r.views_skipped;
      continue;
    }
    per_view.push_back(n ? sum / n : 0.0);
  }
  bar.tick(1);
  bar.finish();
  r.views_used = per_view.size();
  if (per_view.empty())
    return Status::Error("depth-l1: all " + std::to_string(views.size()) + " views were skipped (<= " +
                         std::to_string(opt.gt_valid_min_pixels) + " valid ground-truth pixels each)");
  r.per_view_m = compute_stats(per_view);
  r.depth_l1_m = r.per_view_m.mean;
  return r;
}

Result<std::vector<Vec3f>> read_points(const std::string& path) {
  if (path.size() > 4 && path.substr(path.size() - 4) == ".ply") {
    auto m = read_ply(path);
    if (!m.ok()) return m.status();
    return m->vertices;
  }
  std::ifstream in(path);
  if (!in) return error_at(path, "cannot open the points file");
  std::vector<Vec3f> pts;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double x, y, z;
    if (!(ss >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      return error_at(path, line_no, "expected three finite numbers 'x y z'");
    pts.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  }
  return pts;
}

}  // namespace unislam::eval
