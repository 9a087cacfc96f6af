// Pinhole camera with optional Brown-Conrady distortion (OpenCV's k1 k2 p1 p2 k3).
// Pixel convention (docs/method.md): the centre of pixel (j, i) is at (u, v) = (j, i).
#pragma once

#include <array>
#include <optional>
#include <string>

#include "core/se3.h"
#include "core/status.h"

namespace unislam {

struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool is_zero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
};

struct PinholeCamera {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  Distortion distortion;

  // Distorted pixel coordinates of a point in the camera frame; nullopt when z <= 0.
  std::optional<Eigen::Vector2d> project(const Vec3d& p_in_cam) const;
  // Point in the camera frame at z-depth `depth_m` seen at pixel (u, v) (distortion removed).
  Vec3d unproject(double u, double v, double depth_m) const;
  // Direction with z = 1 through pixel coordinates (u, v), undistorted.
  Vec3d ray_direction(double u, double v) const;
  // Direction with z = 1 through the centre of pixel (col j, row i).
  Vec3d pixel_center_ray(int j, int i) const { return ray_direction(j, i); }
  bool in_image(double u, double v, double border = 0) const {
    return u >= border && v >= border && u <= width - 1 - border && v <= height - 1 - border;
  }
  // Distortion on normalised coordinates and its iterative inverse.
  Eigen::Vector2d distort(const Eigen::Vector2d& xn) const;
  Eigen::Vector2d undistort(const Eigen::Vector2d& xd) const;
  // Same camera for an image scaled by (sx, sy) (pixel centres kept consistent) or cropped by
  // `edge` pixels on each side.
  PinholeCamera scaled(double sx, double sy) const;
  PinholeCamera cropped(int edge) const;
  // Empty when valid, else what is wrong (non-positive size or focal, non-finite values).
  Status Check() const;
};

}  // namespace unislam
