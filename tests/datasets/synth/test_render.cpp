// Rendering against analytic oracles (planes at known poses: z-depth and texture colour at the
// exact hit point), motion blur, and the depth degradations' statistics.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "core/raycaster.h"
#include "core/rng.h"
#include "datasets/synth/mesh_builder.h"
#include "datasets/synth/path.h"
#include "datasets/synth/render.h"
#include "datasets/synth/sequence.h"

namespace unislam::synth {
namespace {

// A scene holding one textured parallelogram p0 + a e1 + b e2.
SynthScene plane_scene(const Vec3d& p0, const Vec3d& e1, const Vec3d& e2, const Material& m) {
  MeshBuilder b(0.25);
  b.add_quad(p0, e1, e2, b.add_material(m));
  SynthScene s;
  s.mesh = b.mesh();
  s.face_material = b.face_material();
  s.materials = b.materials();
  return s;
}

Material stripes() {
  Material m;
  m.pattern = Pattern::kStripes;
  m.color_a = Vec3f(0.9f, 0.8f, 0.1f);
  m.color_b = Vec3f(0.1f, 0.3f, 0.7f);
  m.scale_m = 0.07f;
  m.axis = Vec3f(0.8f, 0.6f, 0.0f);
  m.seed = 5;
  return m;
}

TEST(SynthRender, DepthAndColourOfAPlaneMatchTheAnalyticHit) {
  // World plane z = 3 + 0.5 y seen from a rotated, translated camera: the z-depth along the ray
  // o + t R d (d = ((j-cx)/fx, (i-cy)/fy, 1)) is t = (k - n.o) / (n . R d) with n = (0, -0.5, 1),
  // k = 3; the colour is the texture at o + t R d.
  const SynthScene s = plane_scene(Vec3d(-8, -6, 0), Vec3d(16, 0, 0), Vec3d(0, 12, 6), stripes());
  RayCaster caster(s.mesh);
  const PinholeCamera cam = default_camera(80, 60);
  SE3d pose = SE3d::Identity();
  pose.linear() = look_rotation(Vec3d(0.1, 0.2, 1.0), 0.1) ;
  pose.translation() = Vec3d(0.3, -0.2, 0.5);
  const RgbdImage img = render_rgbd(s, caster, cam, pose);
  const Vec3d n(0, -0.5, 1);
  const Vec3d o = pose.translation();
  int checked = 0;
  for (int i = 0; i < cam.height; ++i)
    for (int j = 0; j < cam.width; ++j) {
      const Vec3d d((j - cam.cx) / cam.fx, (i - cam.cy) / cam.fy, 1.0);
      const Vec3d dw = pose.linear() * d;
      const double t = (3.0 - n.dot(o)) / n.dot(dw);
      ASSERT_GT(t, 0);
      EXPECT_NEAR(img.depth_m.at(j, i), t, 2e-6 * t) << j << "," << i;
      const Vec3f expect = shade(s.materials[0], (o + t * dw).cast<float>());
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.color.at(j, i, c), expect[c], 2e-3) << j << "," << i;
      ++checked;
    }
  EXPECT_EQ(checked, 80 * 60);
}

TEST(SynthRender, MissesAreZeroDepthAndBlack) {
  // A small quad in the middle of the view: pixels around it see nothing.
  const SynthScene s = plane_scene(Vec3d(-0.2, -0.2, 2), Vec3d(0.4, 0, 0), Vec3d(0, 0.4, 0), stripes());
  RayCaster caster(s.mesh);
  const PinholeCamera cam = default_camera(64, 48);
  const RgbdImage img = render_rgbd(s, caster, cam, SE3d::Identity());
  EXPECT_EQ(img.depth_m.at(0, 0), 0.0f);
  EXPECT_EQ(img.color.at(0, 0, 0) + img.color.at(0, 0, 1) + img.color.at(0, 0, 2), 0.0f);
  EXPECT_NEAR(img.depth_m.at(32, 24), 2.0f, 1e-5f);
}

TEST(SynthRender, MotionBlurAveragesSubExposures) {
  const SynthScene s = plane_scene(Vec3d(-8, -6, 3), Vec3d(16, 0, 0), Vec3d(0, 12, 0), stripes());
  RayCaster caster(s.mesh);
  const PinholeCamera cam = default_camera(40, 30);
  SE3d to = SE3d::Identity();
  to.translation() = Vec3d(0.2, 0, 0);
  const RgbdImage sharp = render_rgbd(s, caster, cam, to);
  const RgbdImage same = render_rgbd_blurred(s, caster, cam, to, to, 5, 0.8);
  for (size_t i = 0; i < sharp.color.data.size(); ++i) EXPECT_NEAR(same.color.data[i], sharp.color.data[i], 1e-5f);
  const RgbdImage blurred = render_rgbd_blurred(s, caster, cam, SE3d::Identity(), to, 5, 0.8);
  EXPECT_EQ(blurred.depth_m.data, sharp.depth_m.data);  // depth at the end pose
  // Oracle: the mean of the sharp renders at the sub-exposure poses (translations along x).
  std::vector<float> mean(sharp.color.data.size(), 0.0f);
  for (double a : {1.0, 0.8, 0.6, 0.4, 0.2}) {
    SE3d p = SE3d::Identity();
    p.translation() = Vec3d(0.2 * a, 0, 0);
    const RgbdImage r = render_rgbd(s, caster, cam, p);
    for (size_t i = 0; i < mean.size(); ++i) mean[i] += r.color.data[i] / 5.0f;
  }
  double diff_blur = 0, diff_sharp = 0;
  for (size_t i = 0; i < mean.size(); ++i) {
    diff_blur += std::abs(blurred.color.data[i] - mean[i]);
    diff_sharp += std::abs(sharp.color.data[i] - mean[i]);
  }
  EXPECT_LT(diff_blur / mean.size(), 1e-4);
  EXPECT_GT(diff_sharp / mean.size(), 1e-2);
}

TEST(SynthRender, AreaColourIsTheMeanOverASubPixelGrid) {
  // Plane z = 3 facing the camera: sub-pixel (s, t) of pixel (j, i) on an n x n grid is the ray
  // through (j + (s + 1/2)/n - 1/2, i + (t + 1/2)/n - 1/2), hitting 3 d; the pixel's area colour
  // is the mean of the texture at those n^2 hits.
  const SynthScene s = plane_scene(Vec3d(-8, -6, 3), Vec3d(16, 0, 0), Vec3d(0, 12, 0), stripes());
  RayCaster caster(s.mesh);
  const PinholeCamera cam = default_camera(20, 16);
  const SE3d pose = SE3d::Identity();
  EXPECT_EQ(render_color_area(s, caster, cam, pose, 1).data, render_rgbd(s, caster, cam, pose).color.data);
  for (int n : {2, 3}) {
    const ImageF area = render_color_area(s, caster, cam, pose, n);
    ASSERT_EQ(area.width, cam.width);
    ASSERT_EQ(area.height, cam.height);
    double centre_diff = 0;
    const ImageF centre = render_rgbd(s, caster, cam, pose).color;
    for (int i = 0; i < cam.height; ++i)
      for (int j = 0; j < cam.width; ++j) {
        Vec3f mean = Vec3f::Zero();
        for (int t = 0; t < n; ++t)
          for (int u = 0; u < n; ++u) {
            const double x = j + (u + 0.5) / n - 0.5, y = i + (t + 0.5) / n - 0.5;
            const Vec3d d((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0);
            mean += shade(s.materials[0], (3.0 * d).cast<float>()) / static_cast<float>(n * n);
          }
        for (int c = 0; c < 3; ++c) {
          EXPECT_NEAR(area.at(j, i, c), mean[c], 2e-3) << "n " << n << " pixel " << j << "," << i;
          centre_diff += std::abs(centre.at(j, i, c) - area.at(j, i, c));
        }
      }
    EXPECT_GT(centre_diff / (3.0 * cam.width * cam.height), 1e-3) << "n " << n;  // not the centre ray's colour
  }
}

TEST(SynthRender, SubpixelCameraCentresTheGridOnEachPixel) {
  const PinholeCamera cam = default_camera(64, 48);
  const PinholeCamera hi = subpixel_camera(cam, 3);
  EXPECT_EQ(hi.width, 192);
  EXPECT_EQ(hi.height, 144);
  // The middle sub-pixel of a 3 x 3 grid is the pixel's centre ray; the corner one is 1/3 px off.
  for (const auto& [j, i] : {std::pair{0, 0}, std::pair{17, 30}, std::pair{63, 47}}) {
    EXPECT_TRUE(hi.pixel_center_ray(3 * j + 1, 3 * i + 1).isApprox(cam.pixel_center_ray(j, i), 1e-12));
    const Vec3d corner = hi.pixel_center_ray(3 * j, 3 * i);
    EXPECT_NEAR(corner.x(), (j - 1.0 / 3.0 - cam.cx) / cam.fx, 1e-12);
    EXPECT_NEAR(corner.y(), (i - 1.0 / 3.0 - cam.cy) / cam.fy, 1e-12);
  }
  ImageF hi_img(6, 4, 1, 0.0f);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 6; ++x) hi_img.at(x, y) = static_cast<float>(10 * y + x);
  const ImageF lo = box_downsample(hi_img, 2);
  ASSERT_EQ(lo.width, 3);
  ASSERT_EQ(lo.height, 2);
  EXPECT_FLOAT_EQ(lo.at(0, 0), (0 + 1 + 10 + 11) / 4.0f);
  EXPECT_FLOAT_EQ(lo.at(2, 1), (24 + 25 + 34 + 35) / 4.0f);
}

DepthImage constant_depth(int w, int h, float z) { return DepthImage(w, h, 1, z); }

TEST(SynthDegrade, InvalidFractionsAsStated) {
  DegradeOptions o;
  o.noise_coeff = 0;
  const int w = 160, h = 120;
  DepthImage d = constant_depth(w, h, 2.0f);
  Rng rng(3);
  degrade_depth(&d, o, 6553.5, &rng);
  const int border = 2;  // round(160 / 80)
  int64_t zeros = 0, border_zeros = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool on_border = x < border || y < border || x >= w - border || y >= h - border;
      if (d.at(x, y) == 0) {
        ++zeros;
        border_zeros += on_border;
      }
    }
  const int64_t border_px = static_cast<int64_t>(w) * h - static_cast<int64_t>(w - 2 * border) * (h - 2 * border);
  EXPECT_EQ(border_zeros, border_px);
  const int64_t interior = static_cast<int64_t>(w - 2 * border) * (h - 2 * border);
  const double holes = std::round(0.05 * interior);
  // Dropout hits the remaining interior pixels with probability 1 %: binomial, 5 sigma.
  const double rest = interior - holes;
  const double expect = holes + 0.01 * rest, sd = std::sqrt(rest * 0.01 * 0.99);
  EXPECT_NEAR(static_cast<double>(zeros - border_zeros), expect, 5 * sd + 1);
}

TEST(SynthDegrade, NoiseGrowsWithDepthSquaredAndIsQuantised) {
  DegradeOptions o;
  o.hole_fraction = 0;
  o.dropout = 0;
  o.border_px = 0;
  for (float z : {1.0f, 2.5f, 4.0f}) {
    DepthImage d = constant_depth(200, 200, z);
    Rng rng(11);
    degrade_depth(&d, o, 6553.5, &rng);
    double sum = 0, sum2 = 0;
    for (float v : d.data) {
      ASSERT_GT(v, 0);
      // Quantised to the 16-bit unit of the Replica scale.
      const double units = v * 6553.5;
      EXPECT_NEAR(units, std::round(units), 1e-6 * units + 1e-3);
      sum += v - z;
      sum2 += (v - z) * (v - z);
    }
    const double n = static_cast<double>(d.data.size());
    const double sigma = 0.0012 * z * z, measured = std::sqrt(sum2 / n - (sum / n) * (sum / n));
    EXPECT_NEAR(measured, sigma, 0.03 * sigma + 0.5 / 6553.5) << "z " << z;
    EXPECT_NEAR(sum / n, 0.0, 5 * sigma / std::sqrt(n) + 1e-4);
  }
}

TEST(SynthDegrade, DeterministicForASeedAndValidatesOptions) {
  DegradeOptions o;
  DepthImage a = constant_depth(64, 48, 1.5f), b = a, c = a;
  Rng r1(7), r2(7), r3(8);
  degrade_depth(&a, o, 5000, &r1);
  degrade_depth(&b, o, 5000, &r2);
  degrade_depth(&c, o, 5000, &r3);
  EXPECT_EQ(a.data, b.data);
  EXPECT_NE(a.data, c.data);
  EXPECT_EQ(o.Check().message(), "");
  o.hole_fraction = 0.9;
  EXPECT_NE(o.Check().message().find("hole_fraction"), std::string::npos);
}

}  // namespace
}  // namespace unislam::synth
