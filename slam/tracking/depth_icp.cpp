// Multi-scale projective point-to-plane ICP (see depth_icp.h).
#include "slam/tracking/depth_icp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <Eigen/Eigenvalues>

namespace unislam {

Status DepthIcpOptions::Check() const {
  auto bad = [](const char* key, const std::string& what) {
    return Status::Error(std::string("option 'tracking.icp.") + key + "' must be " + what);
  };
  if (levels < 1) return bad("levels", ">= 1, got " + std::to_string(levels));
  if (finest_width_px < 8) return bad("finest_width_px", ">= 8, got " + std::to_string(finest_width_px));
  if (iterations_per_level < 1) return bad("iterations_per_level", ">= 1, got " + std::to_string(iterations_per_level));
  if (!(max_distance_m > 0) || !std::isfinite(max_distance_m)) return bad("max_distance_m", "> 0");
  if (!(min_distance_m > 0) || !(min_distance_m <= max_distance_m)) return bad("min_distance_m", "in (0, max_distance_m]");
  if (!(huber_m > 0) || !std::isfinite(huber_m)) return bad("huber_m", "> 0");
  if (!(trim_sigmas >= 0) || !std::isfinite(trim_sigmas)) return bad("trim_sigmas", ">= 0");
  if (!(agree_m >= 0) || !std::isfinite(agree_m)) return bad("agree_m", ">= 0");
  if (!(agree_deg >= 0) || !std::isfinite(agree_deg)) return bad("agree_deg", ">= 0");
  if (!(min_inlier_fraction >= 0 && min_inlier_fraction <= 1)) return bad("min_inlier_fraction", "in [0, 1]");
  return Status::Ok();
}

DepthImage downsample_depth(const DepthImage& d, double max_jump_fraction) {
  DepthImage out(d.width / 2, d.height / 2, 1, 0.0f);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      float v[4];
      int n = 0;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const float z = d.at(2 * x + dx, 2 * y + dy);
          if (std::isfinite(z) && z > 0) v[n++] = z;
        }
      if (n == 0) continue;
      const float lo = *std::min_element(v, v + n), hi = *std::max_element(v, v + n);
      if (hi - lo > max_jump_fraction * lo) {
        out.at(x, y) = lo;  // a depth edge: keep the nearer surface, never a point between the two
      } else {
        float s = 0;
        for (int k = 0; k < n; ++k) s += v[k];
        out.at(x, y) = s / static_cast<float>(n);
      }
    }
  return out;
}

PinholeCamera downsample_camera(const PinholeCamera& cam) {
  PinholeCamera c = cam;
  c.width = cam.width / 2;
  c.height = cam.height / 2;
  c.fx = cam.fx / 2;
  c.fy = cam.fy / 2;
  // Output pixel u covers input pixels 2u and 2u + 1, whose centres average to 2u + 0.5.
  c.cx = (cam.cx - 0.5) / 2;
  c.cy = (cam.cy - 0.5) / 2;
  return c;
}

namespace {

using RefLevel = DepthPyramid::Level;

Vec3d back_project(const PinholeCamera& c, double u, double v, double z) {
  return {(u - c.cx) / c.fx * z, (v - c.cy) / c.fy * z, z};
}

RefLevel make_ref_level(const DepthImage& d, const PinholeCamera& cam, const DepthIcpOptions& opt) {
  RefLevel L;
  L.depth = d;
  L.cam = cam;
  L.w = d.width;
  L.h = d.height;
  L.point.assign(static_cast<size_t>(L.w) * L.h, Vec3f::Zero());
  L.normal.assign(L.point.size(), Vec3f::Zero());
  auto ok = [&](float z) { return std::isfinite(z) && z > 0 && z <= opt.max_depth_m; };
  for (int y = 0; y < L.h; ++y)
    for (int x = 0; x < L.w; ++x) {
      const float z = d.at(x, y);
      if (ok(z)) L.point[static_cast<size_t>(y) * L.w + x] = back_project(cam, x, y, z).cast<float>();
    }
  for (int y = 1; y + 1 < L.h; ++y)
    for (int x = 1; x + 1 < L.w; ++x) {
      const float z = d.at(x, y), zl = d.at(x - 1, y), zr = d.at(x + 1, y), zu = d.at(x, y - 1), zd = d.at(x, y + 1);
      if (!(ok(z) && ok(zl) && ok(zr) && ok(zu) && ok(zd))) continue;
      const float jump = static_cast<float>(opt.max_depth_jump_fraction) * z;
      if (std::abs(zr - zl) > 2 * jump || std::abs(zd - zu) > 2 * jump) continue;
      const size_t i = static_cast<size_t>(y) * L.w + x;
      const Vec3f dx = L.point[i + 1] - L.point[i - 1], dy = L.point[i + L.w] - L.point[i - L.w];
      Vec3f n = dx.cross(dy);
      const float len = n.norm();
      if (!(len > 0)) continue;
      n /= len;
      if (n.dot(L.point[i]) > 0) n = -n;  // towards the camera
      if (std::abs(n.z()) < opt.min_normal_z) continue;
      L.normal[i] = n;
    }
  return L;
}

struct StepSystem {
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  int64_t used = 0, inliers = 0;
  double sq_sum = 0;
  std::vector<double>* abs_residuals = nullptr;  // of the inliers (build_system's buffer)
  // The trimming bound for the next iteration: trim_sigmas x 1.4826 x median |r| (infinity
  // when trimming is off or there is no inlier).
  double trim_bound(double sigmas) {
    if (!(sigmas > 0) || abs_residuals->empty()) return std::numeric_limits<double>::infinity();
    auto mid = abs_residuals->begin() + static_cast<int64_t>(abs_residuals->size()) / 2;
    std::nth_element(abs_residuals->begin(), mid, abs_residuals->end());
    return sigmas * 1.4826 * *mid;
  }
};

// The Huber-weighted normal equations of the point-to-plane residual r = n . (p' - q), p' = T p,
// for the left increment T <- exp(xi) T with xi = [rho; phi]: d r / d rho = n, d r / d phi =
// p' x n (n . (phi x p') = phi . (p' x n)).
// `residuals`: the inliers' |r| go here (the caller's buffer, reused across iterations).
StepSystem build_system(const DepthImage& cur, const PinholeCamera& cur_cam, const RefLevel& ref,
                        const SE3d& ref_from_cur, double max_dist, double max_residual, const DepthIcpOptions& opt,
                        std::vector<double>* residuals) {
  StepSystem s;
  s.abs_residuals = residuals;
  residuals->clear();
  const Mat3d R = ref_from_cur.linear();
  const Vec3d t = ref_from_cur.translation();
  for (int y = 0; y < cur.height; ++y)
    for (int x = 0; x < cur.width; ++x) {
      const float z = cur.at(x, y);
      if (!(std::isfinite(z) && z > 0 && z <= opt.max_depth_m)) continue;
      ++s.used;
      const Vec3d p = R * back_project(cur_cam, x, y, z) + t;
      if (!(p.z() > 0)) continue;
      const double u = ref.cam.fx * p.x() / p.z() + ref.cam.cx, v = ref.cam.fy * p.y() / p.z() + ref.cam.cy;
      const int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
      if (iu < 0 || iv < 0 || iu >= ref.w || iv >= ref.h) continue;
      const size_t i = static_cast<size_t>(iv) * ref.w + iu;
      const Vec3d n = ref.normal[i].cast<double>();
      if (n.isZero()) continue;
      const Vec3d q = ref.point[i].cast<double>();
      if ((p - q).norm() > max_dist) continue;
      const double r = n.dot(p - q);
      if (std::abs(r) > max_residual) continue;
      s.abs_residuals->push_back(std::abs(r));
      ++s.inliers;
      s.sq_sum += r * r;
      const double w = std::abs(r) <= opt.huber_m ? 1.0 : opt.huber_m / std::abs(r);
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = n;
      J.tail<3>() = p.cross(n);
      s.A.selfadjointView<Eigen::Upper>().rankUpdate(J, w);
      s.b += w * r * J;
    }
  s.A = s.A.selfadjointView<Eigen::Upper>();
  return s;
}

}  // namespace

DepthPyramid make_depth_pyramid(const DepthImage& depth_m, const PinholeCamera& cam_in, const DepthIcpOptions& opt) {
  DepthPyramid pyr;
  PinholeCamera cam = cam_in;
  cam.distortion = Distortion{};  // the frames served are undistorted (datasets/frame_source.h)
  pyr.width = depth_m.width;
  pyr.height = depth_m.height;
  // Down to the finest level used, then the coarser ones.
  DepthImage d = depth_m;
  while (cam.width > opt.finest_width_px && cam.width >= 16) {
    d = downsample_depth(d, opt.max_depth_jump_fraction);
    cam = downsample_camera(cam);
  }
  pyr.levels.push_back(make_ref_level(d, cam, opt));
  for (int l = 1; l < opt.levels && cam.width >= 16; ++l) {
    d = downsample_depth(d, opt.max_depth_jump_fraction);
    cam = downsample_camera(cam);
    pyr.levels.push_back(make_ref_level(d, cam, opt));
  }
  return pyr;
}

DepthIcpResult align_depth_icp(const DepthImage& depth_m, const DepthImage& ref_depth_m, const PinholeCamera& cam,
                               const SE3d& ref_world_from_cam, const SE3d& init_world_from_cam,
                               const DepthIcpOptions& opt) {
  if (depth_m.width != ref_depth_m.width || depth_m.height != ref_depth_m.height || depth_m.empty()) {
    DepthIcpResult res;
    res.world_from_cam = init_world_from_cam;
    res.why_invalid = "the reference depth has another size";
    return res;
  }
  return align_depth_icp(make_depth_pyramid(depth_m, cam, opt), make_depth_pyramid(ref_depth_m, cam, opt),
                         ref_world_from_cam, init_world_from_cam, opt);
}

DepthIcpResult align_depth_icp(const DepthPyramid& cur_pyr, const DepthPyramid& ref_pyr, const SE3d& ref_world_from_cam,
                               const SE3d& init_world_from_cam, const DepthIcpOptions& opt) {
  DepthIcpResult res;
  res.world_from_cam = init_world_from_cam;
  if (cur_pyr.width != ref_pyr.width || cur_pyr.height != ref_pyr.height || cur_pyr.levels.empty() ||
      cur_pyr.levels.size() != ref_pyr.levels.size()) {
    res.why_invalid = "the reference depth has another size";
    return res;
  }
  auto cur = [&](size_t l) -> const DepthImage& { return cur_pyr.levels[l].depth; };
  auto cams = [&](size_t l) -> const PinholeCamera& { return cur_pyr.levels[l].cam; };
  SE3d ref_from_cur = inverse(ref_world_from_cam) * init_world_from_cam;
  const int n_levels = static_cast<int>(cur_pyr.levels.size());
  StepSystem last;
  const SE3d ref_from_start = ref_from_cur;
  std::vector<double> residuals;  // build_system's, one allocation for every level
  for (int l = n_levels - 1; l >= 0; --l) {
    // The coarse levels agree with the start: the finest level would refine a pose that is not
    // going to be used (DepthIcpOptions::agree_*); the result says so and is not valid.
    if (l == 0 && n_levels > 1 && (opt.agree_m > 0 || opt.agree_deg > 0) &&
        translation_between(ref_from_start, ref_from_cur) <= opt.agree_m &&
        rotation_angle_between(ref_from_start, ref_from_cur) * 180.0 / M_PI <= opt.agree_deg) {
      res.agrees_with_start = true;
      res.why_invalid = "agrees with the start at the coarse levels";
      res.world_from_cam = ref_world_from_cam * ref_from_cur;  // the coarse estimate, for the record
      return res;
    }
    const RefLevel& rl = ref_pyr.levels[l];
    const double max_dist = std::max(opt.min_distance_m, opt.max_distance_m / std::pow(2.0, n_levels - 1 - l));
    double max_residual = std::numeric_limits<double>::infinity();
    for (int it = 0; it < opt.iterations_per_level; ++it) {
      last = build_system(cur(l), cams(l), rl, ref_from_cur, max_dist, max_residual, opt, &residuals);
      max_residual = last.trim_bound(opt.trim_sigmas);
      if (last.inliers < 6) break;
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(last.A);
      const auto ev = eig.eigenvalues();
      if (!(ev(0) > opt.min_eigenvalue_ratio * ev(5))) break;  // degenerate (one plane, too few points)
      const Eigen::Matrix<double, 6, 1> xi = -last.A.ldlt().solve(last.b);
      if (!xi.allFinite()) break;
      ref_from_cur = se3_exp(xi) * ref_from_cur;
      ref_from_cur.linear() = Quatd(ref_from_cur.linear()).normalized().toRotationMatrix();
      ++res.iterations;
      if (xi.norm() < opt.convergence_twist) break;
    }
  }
  // The finest level's fit at the final estimate decides validity.
  last = build_system(cur(0), cams(0), ref_pyr.levels[0], ref_from_cur, opt.min_distance_m,
                      std::numeric_limits<double>::infinity(), opt, &residuals);
  res.inliers = last.inliers;
  res.inlier_fraction = last.used > 0 ? static_cast<double>(last.inliers) / static_cast<double>(last.used) : 0.0;
  res.rmse_m = last.inliers > 0 ? std::sqrt(last.sq_sum / static_cast<double>(last.inliers)) : 0.0;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(last.A);
  const bool conditioned = last.inliers >= 6 && eig.eigenvalues()(0) > opt.min_eigenvalue_ratio * eig.eigenvalues()(5);
  if (res.inlier_fraction < opt.min_inlier_fraction) {
    res.why_invalid = "too few correspondences";
  } else if (!conditioned) {
    res.why_invalid = "degenerate geometry";
  } else {
    res.valid = true;
    res.world_from_cam = ref_world_from_cam * ref_from_cur;
  }
  return res;
}

}  // namespace unislam
