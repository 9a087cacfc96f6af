// Pinhole camera: projection/unprojection round trips, distortion against OpenCV's
// projectPoints (an independent implementation of the same Brown-Conrady model), the pixel-centre
// convention, and scaled()/cropped() consistency.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "core/camera.h"
#include "core/rng.h"

namespace unislam {
namespace {

PinholeCamera replica_camera() {
  PinholeCamera c;
  c.width = 1200;
  c.height = 680;
  c.fx = c.fy = 600;
  c.cx = 599.5;
  c.cy = 339.5;
  return c;
}

// TUM fr1's published calibration (a strong, realistic distortion).
PinholeCamera tum_fr1_camera() {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.fx = 517.3;
  c.fy = 516.5;
  c.cx = 318.6;
  c.cy = 255.3;
  c.distortion = {0.2624, -0.9531, -0.0054, 0.0026, 1.1633};
  return c;
}

// A random point in front of the camera whose (undistorted) projection lies inside the image.
Vec3d random_visible_point(const PinholeCamera& c, Rng& rng) {
  const double u = rng.uniform(0, c.width - 1), v = rng.uniform(0, c.height - 1);
  const double z = rng.uniform(0.2, 8.0);
  return {(u - c.cx) / c.fx * z, (v - c.cy) / c.fy * z, z};
}

TEST(Camera, ProjectUnprojectRoundTripWithoutDistortion) {
  const PinholeCamera c = replica_camera();
  Rng rng(11);
  for (int i = 0; i < 1000; ++i) {
    const Vec3d p = random_visible_point(c, rng);
    const auto uv = c.project(p);
    ASSERT_TRUE(uv.has_value());
    // Analytic pinhole projection.
    EXPECT_NEAR(uv->x(), c.fx * p.x() / p.z() + c.cx, 1e-9);
    EXPECT_NEAR(uv->y(), c.fy * p.y() / p.z() + c.cy, 1e-9);
    const Vec3d back = c.unproject(uv->x(), uv->y(), p.z());
    EXPECT_LT((back - p).norm(), 1e-9);
  }
}

TEST(Camera, PointsBehindTheCameraDoNotProject) {
  const PinholeCamera c = replica_camera();
  EXPECT_FALSE(c.project(Vec3d(0.1, 0.2, 0.0)).has_value());
  EXPECT_FALSE(c.project(Vec3d(0.1, 0.2, -1.0)).has_value());
  EXPECT_FALSE(c.project(Vec3d(0.1, 0.2, std::nan(""))).has_value());
}

TEST(Camera, DistortionMatchesOpenCvProjectPoints) {
  const PinholeCamera c = tum_fr1_camera();
  Rng rng(12);
  std::vector<cv::Point3d> pts;
  std::vector<Eigen::Vector2d> ours;
  for (int i = 0; i < 500; ++i) {
    const Vec3d p = random_visible_point(c, rng);
    pts.emplace_back(p.x(), p.y(), p.z());
    ours.push_back(*c.project(p));
  }
  const cv::Matx33d k(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  const std::vector<double> dist = {c.distortion.k1, c.distortion.k2, c.distortion.p1, c.distortion.p2,
                                    c.distortion.k3};
  std::vector<cv::Point2d> cv_uv;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, dist, cv_uv);
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_NEAR(ours[i].x(), cv_uv[i].x, 1e-8);
    EXPECT_NEAR(ours[i].y(), cv_uv[i].y, 1e-8);
  }
}

TEST(Camera, UndistortInvertsDistort) {
  const PinholeCamera c = tum_fr1_camera();
  Rng rng(13);
  for (int i = 0; i < 1000; ++i) {
    // Normalised coordinates covering the image (|x| <= ~0.62, |y| <= ~0.5 for fr1).
    const Eigen::Vector2d xn(rng.uniform(-0.6, 0.6), rng.uniform(-0.48, 0.48));
    const Eigen::Vector2d xd = c.distort(xn);
    EXPECT_LT((c.undistort(xd) - xn).norm(), 1e-10) << xn.transpose();
    // And the other way: undistorting then distorting reproduces the distorted point.
    EXPECT_LT((c.distort(c.undistort(xn)) - xn).norm(), 1e-10) << xn.transpose();
  }
}

TEST(Camera, ProjectUnprojectRoundTripWithDistortion) {
  const PinholeCamera c = tum_fr1_camera();
  Rng rng(14);
  for (int i = 0; i < 1000; ++i) {
    const Vec3d p = random_visible_point(c, rng);
    const auto uv = c.project(p);
    ASSERT_TRUE(uv.has_value());
    const Vec3d back = c.unproject(uv->x(), uv->y(), p.z());
    EXPECT_LT((back - p).norm(), 1e-8 * p.z());
    // Pixel -> ray -> pixel.
    const double u = rng.uniform(0, c.width - 1), v = rng.uniform(0, c.height - 1);
    const Vec3d ray = c.ray_direction(u, v);
    EXPECT_DOUBLE_EQ(ray.z(), 1.0);
    const auto uv2 = c.project(ray * 3.0);
    ASSERT_TRUE(uv2.has_value());
    EXPECT_NEAR(uv2->x(), u, 1e-7);
    EXPECT_NEAR(uv2->y(), v, 1e-7);
  }
}

TEST(Camera, ZeroDistortionIsTheIdentity) {
  const PinholeCamera c = replica_camera();
  const Eigen::Vector2d x(0.3, -0.2);
  EXPECT_EQ(c.distort(x), x);
  EXPECT_EQ(c.undistort(x), x);
}

TEST(Camera, PixelCentreRayConvention) {
  // The centre of pixel (col j, row i) is at (u, v) = (j, i): the ray through it points at
  // ((j - cx) / fx, (i - cy) / fy, 1), and the principal point is pixel (cx, cy) itself.
  PinholeCamera c;
  c.width = 8;
  c.height = 6;
  c.fx = 10;
  c.fy = 20;
  c.cx = 3.5;
  c.cy = 2.5;
  for (int i = 0; i < c.height; ++i)
    for (int j = 0; j < c.width; ++j) {
      const Vec3d d = c.pixel_center_ray(j, i);
      EXPECT_DOUBLE_EQ(d.x(), (j - 3.5) / 10.0);
      EXPECT_DOUBLE_EQ(d.y(), (i - 2.5) / 20.0);
      EXPECT_DOUBLE_EQ(d.z(), 1.0);
      const auto uv = c.project(d * 2.0);
      EXPECT_NEAR(uv->x(), j, 1e-12);
      EXPECT_NEAR(uv->y(), i, 1e-12);
    }
  // With cx = (w - 1) / 2 the two middle columns are symmetric about the optical axis.
  EXPECT_DOUBLE_EQ(c.pixel_center_ray(3, 0).x(), -c.pixel_center_ray(4, 0).x());
  EXPECT_TRUE(c.in_image(0, 0));
  EXPECT_TRUE(c.in_image(7, 5));
  EXPECT_FALSE(c.in_image(7.01, 5));
  EXPECT_FALSE(c.in_image(-0.01, 0));
  EXPECT_FALSE(c.in_image(1, 1, 1.5));
}

TEST(Camera, ScaledCameraSeesPointsAtTheScaledPixel) {
  // Scaling an image by s maps the continuous image coordinate x (pixel edges at -0.5 and
  // w - 0.5) to (x + 0.5) s - 0.5; a 3D point must project accordingly in the scaled camera.
  const PinholeCamera c = tum_fr1_camera();
  Rng rng(15);
  for (const auto& [sx, sy] : {std::pair{0.5, 0.5}, std::pair{2.0, 2.0}, std::pair{0.25, 0.5}}) {
    const PinholeCamera s = c.scaled(sx, sy);
    EXPECT_EQ(s.width, static_cast<int>(std::lround(c.width * sx)));
    EXPECT_EQ(s.height, static_cast<int>(std::lround(c.height * sy)));
    for (int i = 0; i < 100; ++i) {
      const Vec3d p = random_visible_point(c, rng);
      const auto uv = c.project(p);
      const auto uvs = s.project(p);
      ASSERT_TRUE(uv && uvs);
      EXPECT_NEAR(uvs->x(), (uv->x() + 0.5) * sx - 0.5, 1e-9);
      EXPECT_NEAR(uvs->y(), (uv->y() + 0.5) * sy - 0.5, 1e-9);
    }
  }
  // Halving a 640-wide image: the image's left edge (u = -0.5) stays the left edge.
  PinholeCamera e = replica_camera();
  e.distortion = {};
  const PinholeCamera h = e.scaled(0.5, 0.5);
  const Vec3d edge_ray = e.ray_direction(-0.5, -0.5);
  EXPECT_NEAR(h.project(edge_ray)->x(), -0.5, 1e-12);
  EXPECT_NEAR(h.project(edge_ray)->y(), -0.5, 1e-12);
  const Vec3d far_edge = e.ray_direction(e.width - 0.5, e.height - 0.5);
  EXPECT_NEAR(h.project(far_edge)->x(), h.width - 0.5, 1e-12);
  EXPECT_NEAR(h.project(far_edge)->y(), h.height - 0.5, 1e-12);
}

TEST(Camera, CroppedCameraSeesPointsShiftedByTheEdge) {
  const PinholeCamera c = tum_fr1_camera();
  const int edge = 10;
  const PinholeCamera k = c.cropped(edge);
  EXPECT_EQ(k.width, c.width - 2 * edge);
  EXPECT_EQ(k.height, c.height - 2 * edge);
  Rng rng(16);
  for (int i = 0; i < 100; ++i) {
    const Vec3d p = random_visible_point(c, rng);
    const auto uv = c.project(p);
    const auto uvk = k.project(p);
    EXPECT_NEAR(uvk->x(), uv->x() - edge, 1e-9);
    EXPECT_NEAR(uvk->y(), uv->y() - edge, 1e-9);
  }
  // Pixel (j, i) of the crop is pixel (j + edge, i + edge) of the original.
  EXPECT_LT((k.pixel_center_ray(0, 0) - c.pixel_center_ray(edge, edge)).norm(), 1e-12);
}

TEST(Camera, ValidateNamesTheProblem) {
  EXPECT_EQ(replica_camera().Check().message(), "");
  PinholeCamera c = replica_camera();
  c.width = 0;
  EXPECT_NE(c.Check().message().find("size"), std::string::npos);
  c = replica_camera();
  c.fx = -1;
  EXPECT_NE(c.Check().message().find("focal"), std::string::npos);
  c = replica_camera();
  c.fy = std::numeric_limits<double>::infinity();
  EXPECT_NE(c.Check().message().find("focal"), std::string::npos);
  c = replica_camera();
  c.cx = std::nan("");
  EXPECT_NE(c.Check().message().find("principal"), std::string::npos);
}

}  // namespace
}  // namespace unislam
