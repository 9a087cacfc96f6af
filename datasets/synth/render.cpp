// RGB-D rendering and sensor degradation (see render.h).
#include "datasets/synth/render.h"

#include <algorithm>
#include <cmath>

namespace unislam::synth {

RgbdImage render_rgbd(const SynthScene& scene, const RayCaster& caster, const PinholeCamera& cam,
                      const SE3d& world_from_cam, Image<int32_t>* prim_id) {
  CameraRenderOptions ro;
  ro.near_m = 0.01f;
  ro.far_m = 20.0f;
  ro.want_prim_id = true;
  CameraRender r = caster.render(cam, world_from_cam, ro);
  RgbdImage out;
  out.depth_m = std::move(r.depth_m);
  out.color = ImageF(cam.width, cam.height, 3, 0.0f);
  const size_t n = out.depth_m.pixel_count();
  // Embree's fast triangle test is not watertight: very rarely (a few pixels per million) a ray
  // through a shared edge slips between two triangles of a closed room. Such misses are re-cast
  // once with the direction nudged by 1e-6 (the hit moves by micrometres); true misses stay 0.
  std::vector<Ray> retry;
  std::vector<size_t> retry_pixel;
  const Eigen::Matrix3f r_wc = world_from_cam.linear().cast<float>();
  for (size_t i = 0; i < n; ++i) {
    if (r.prim_id.data[i] >= 0) continue;
    const int x = static_cast<int>(i % cam.width), y = static_cast<int>(i / cam.width);
    Ray ray;
    ray.origin = world_from_cam.translation().cast<float>();
    const Vec3d d = cam.pixel_center_ray(x, y);
    ray.direction = r_wc * Vec3f(static_cast<float>(d.x() + 1e-6), static_cast<float>(d.y() + 1e-6), 1.0f);
    ray.t_near = ro.near_m;
    ray.t_far = ro.far_m;
    retry.push_back(ray);
    retry_pixel.push_back(i);
  }
  if (!retry.empty()) {
    const std::vector<RayHit> hits = caster.cast(retry);
    for (size_t k = 0; k < hits.size(); ++k) {
      if (!hits[k].hit()) continue;
      const size_t i = retry_pixel[k];
      out.depth_m.data[i] = hits[k].t;  // direction has z = 1: t is z-depth
      r.prim_id.data[i] = hits[k].prim_id;
    }
  }
  // The exact hit point is o + z R d with d = ((j - cx)/fx, (i - cy)/fy, 1) (z-depth along d):
  // pure arithmetic, no gather of triangle vertices. Shaded by the face's solid texture.
  const Vec3f o = world_from_cam.translation().cast<float>();
  const bool distorted = !cam.distortion.is_zero();
  const Vec3f col0 = r_wc.col(0), col1 = r_wc.col(1), col2 = r_wc.col(2);
  std::vector<float> dx(cam.width);
  for (int x = 0; x < cam.width; ++x) dx[x] = static_cast<float>((x - cam.cx) / cam.fx);
  for (int y = 0; y < cam.height; ++y) {
    const Vec3f row_dir = col2 + col1 * static_cast<float>((y - cam.cy) / cam.fy);
    const size_t row = static_cast<size_t>(y) * cam.width;
    for (int x = 0; x < cam.width; ++x) {
      const size_t i = row + x;
      const int32_t prim = r.prim_id.data[i];
      if (prim < 0) continue;
      const Vec3f d_world = distorted ? Vec3f(r_wc * cam.pixel_center_ray(x, y).cast<float>()) : Vec3f(row_dir + col0 * dx[x]);
      const Vec3f c = scene.color_at(prim, o + out.depth_m.data[i] * d_world);
      float* dst = &out.color.data[3 * i];
      dst[0] = c.x();
      dst[1] = c.y();
      dst[2] = c.z();
    }
  }
  if (prim_id) *prim_id = std::move(r.prim_id);
  return out;
}

PinholeCamera subpixel_camera(const PinholeCamera& cam, int n) {
  PinholeCamera hi = cam;
  hi.width = cam.width * n;
  hi.height = cam.height * n;
  hi.fx = cam.fx * n;
  hi.fy = cam.fy * n;
  hi.cx = cam.cx * n + 0.5 * (n - 1);
  hi.cy = cam.cy * n + 0.5 * (n - 1);
  return hi;
}

ImageF box_downsample(const ImageF& hi, int n) {
  const int w = hi.width / n, h = hi.height / n, ch = hi.channels;
  ImageF out(w, h, ch, 0.0f);
  const float inv = 1.0f / static_cast<float>(n * n);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < ch; ++c) {
        float sum = 0;
        for (int t = 0; t < n; ++t)
          for (int s = 0; s < n; ++s) sum += hi.at(n * x + s, n * y + t, c);
        out.at(x, y, c) = sum * inv;
      }
  return out;
}

ImageF render_color_area(const SynthScene& scene, const RayCaster& caster, const PinholeCamera& cam,
                         const SE3d& world_from_cam, int n) {
  if (n <= 1) return render_rgbd(scene, caster, cam, world_from_cam).color;
  return box_downsample(render_rgbd(scene, caster, subpixel_camera(cam, n), world_from_cam).color, n);
}

RgbdImage render_rgbd_blurred(const SynthScene& scene, const RayCaster& caster, const PinholeCamera& cam,
                              const SE3d& from, const SE3d& to, int samples, double exposure, int pixel_samples) {
  RgbdImage out = render_rgbd(scene, caster, cam, to);
  if (pixel_samples > 1) out.color = render_color_area(scene, caster, cam, to, pixel_samples);
  if (samples <= 1) return out;
  const Eigen::Matrix<double, 6, 1> twist = se3_log(inverse(from) * to);
  for (int s = 0; s + 1 < samples; ++s) {
    // Sub-exposure poses at fractions 1 - exposure * (s+1)/(samples-1) ... < 1 of the step.
    const double a = 1.0 - exposure * static_cast<double>(s + 1) / (samples - 1);
    const SE3d pose = from * se3_exp(a * twist);
    const ImageF sub = render_color_area(scene, caster, cam, pose, pixel_samples);
    for (size_t i = 0; i < out.color.data.size(); ++i) out.color.data[i] += sub.data[i];
  }
  const float inv = 1.0f / static_cast<float>(samples);
  for (float& c : out.color.data) c *= inv;
  return out;
}

Status DegradeOptions::Check() const {
  if (!(noise_coeff >= 0 && noise_coeff <= 0.1)) return Status::Error("noise_coeff must be in [0, 0.1]");
  if (!(hole_fraction >= 0 && hole_fraction <= 0.5)) return Status::Error("hole_fraction must be in [0, 0.5]");
  if (!(hole_radius_min > 0 && hole_radius_min <= hole_radius_max && hole_radius_max <= 0.5))
    return Status::Error("hole radii must satisfy 0 < hole_radius_min <= hole_radius_max <= 0.5");
  if (border_px < -1 || border_px > 200) return Status::Error("border_px must be -1 (auto) or in [0, 200]");
  if (!(dropout >= 0 && dropout <= 0.5)) return Status::Error("dropout must be in [0, 0.5]");
  if (blur_samples < 0 || blur_samples > 64) return Status::Error("blur_samples must be in [0, 64]");
  if (!(blur_exposure > 0 && blur_exposure <= 1)) return Status::Error("blur_exposure must be in (0, 1]");
  return Status::Ok();
}

void degrade_depth(DepthImage* depth_m, const DegradeOptions& opt, double depth_scale, Rng* rng) {
  DepthImage& d = *depth_m;
  const int w = d.width, h = d.height;
  // 1. Axial noise growing with the square of depth (Kinect-like), then quantisation.
  for (float& z : d.data) {
    if (!(z > 0)) continue;
    const double sigma = opt.noise_coeff * static_cast<double>(z) * z;
    double zn = z + sigma * rng->normal();
    zn = std::round(zn * depth_scale) / depth_scale;
    z = zn > 0 ? static_cast<float>(zn) : 0.0f;
  }
  // 2. Invalid border.
  const int border = opt.border_px >= 0 ? opt.border_px : static_cast<int>(std::lround(w / 80.0));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (x < border || y < border || x >= w - border || y >= h - border) d.at(x, y) = 0.0f;
  // 3. Random elliptic blobs until they cover hole_fraction of the interior.
  const int iw = std::max(0, w - 2 * border), ih = std::max(0, h - 2 * border);
  const int64_t interior = static_cast<int64_t>(iw) * ih;
  const int64_t target = static_cast<int64_t>(std::llround(opt.hole_fraction * interior));
  std::vector<uint8_t> hole(static_cast<size_t>(w) * h, 0);
  int64_t covered = 0;
  for (int guard = 0; covered < target && guard < 100000; ++guard) {
    const double cx = border + rng->uniform() * iw, cy = border + rng->uniform() * ih;
    const double ra = w * rng->uniform(opt.hole_radius_min, opt.hole_radius_max);
    const double rb = ra * rng->uniform(0.4, 1.0), ang = rng->uniform(0, 3.14159265358979323846);
    const double ca = std::cos(ang), sa = std::sin(ang);
    const int x0 = std::max(border, static_cast<int>(std::floor(cx - ra))), x1 = std::min(w - border - 1, static_cast<int>(std::ceil(cx + ra)));
    const int y0 = std::max(border, static_cast<int>(std::floor(cy - ra))), y1 = std::min(h - border - 1, static_cast<int>(std::ceil(cy + ra)));
    for (int y = y0; y <= y1 && covered < target; ++y)
      for (int x = x0; x <= x1 && covered < target; ++x) {
        const double dx = x - cx, dy = y - cy;
        const double u = (ca * dx + sa * dy) / ra, v = (-sa * dx + ca * dy) / rb;
        uint8_t& m = hole[static_cast<size_t>(y) * w + x];
        if (u * u + v * v <= 1.0 && !m) {
          m = 1;
          ++covered;
          d.at(x, y) = 0.0f;
        }
      }
  }
  // 4. Independent dropout of the remaining pixels (one draw per pixel, fixed order).
  for (size_t i = 0; i < d.data.size(); ++i) {
    const double u = rng->uniform();
    if (u < opt.dropout) d.data[i] = 0.0f;
  }
}

}  // namespace unislam::synth
