// Pinhole projection, unprojection and distortion.
#include "core/camera.h"

#include <cmath>

namespace unislam {

Eigen::Vector2d PinholeCamera::distort(const Eigen::Vector2d& xn) const {
  if (distortion.is_zero()) return xn;
  const auto& d = distortion;
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  return {x * radial + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x),
          y * radial + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y};
}

Eigen::Vector2d PinholeCamera::undistort(const Eigen::Vector2d& xd) const {
  if (distortion.is_zero()) return xd;
  // Gauss-Newton on distort(x) = xd with a numeric 2x2 Jacobian; converges in a few steps for
  // the mild distortion of RGB-D sensors.
  Eigen::Vector2d x = xd;
  for (int it = 0; it < 20; ++it) {
    const Eigen::Vector2d r = distort(x) - xd;
    if (r.squaredNorm() < 1e-24) break;
    const double h = 1e-7;
    Eigen::Matrix2d j;
    j.col(0) = (distort(x + Eigen::Vector2d(h, 0)) - distort(x - Eigen::Vector2d(h, 0))) / (2 * h);
    j.col(1) = (distort(x + Eigen::Vector2d(0, h)) - distort(x - Eigen::Vector2d(0, h))) / (2 * h);
    x -= j.inverse() * r;
  }
  return x;
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const Vec3d& p_in_cam) const {
  if (!(p_in_cam.z() > 0)) return std::nullopt;
  const Eigen::Vector2d xd = distort({p_in_cam.x() / p_in_cam.z(), p_in_cam.y() / p_in_cam.z()});
  return Eigen::Vector2d(fx * xd.x() + cx, fy * xd.y() + cy);
}

Vec3d PinholeCamera::ray_direction(double u, double v) const {
  const Eigen::Vector2d xn = undistort({(u - cx) / fx, (v - cy) / fy});
  return {xn.x(), xn.y(), 1.0};
}

Vec3d PinholeCamera::unproject(double u, double v, double depth_m) const {
  return ray_direction(u, v) * depth_m;
}

PinholeCamera PinholeCamera::scaled(double sx, double sy) const {
  PinholeCamera c = *this;
  c.width = static_cast<int>(std::lround(width * sx));
  c.height = static_cast<int>(std::lround(height * sy));
  c.fx = fx * sx;
  c.fy = fy * sy;
  // Pixel centres at integer coordinates: edge u = -0.5 maps to -0.5 in the scaled image.
  c.cx = (cx + 0.5) * sx - 0.5;
  c.cy = (cy + 0.5) * sy - 0.5;
  return c;
}

PinholeCamera PinholeCamera::cropped(int edge) const {
  PinholeCamera c = *this;
  c.width = width - 2 * edge;
  c.height = height - 2 * edge;
  c.cx = cx - edge;
  c.cy = cy - edge;
  return c;
}

Status PinholeCamera::Check() const {
  if (width <= 0 || height <= 0)
    return Status::Error("image size must be positive, got " + std::to_string(width) + "x" + std::to_string(height));
  if (!(fx > 0) || !(fy > 0) || !std::isfinite(fx) || !std::isfinite(fy))
    return Status::Error("focal lengths must be positive and finite");
  if (!std::isfinite(cx) || !std::isfinite(cy)) return Status::Error("principal point must be finite");
  return Status::Ok();
}

}  // namespace unislam
