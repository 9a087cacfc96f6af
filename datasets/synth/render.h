// Exact RGB-D rendering of a synthetic scene through the core ray caster (Embree packets):
// z-depth through pixel centres (OpenCV convention) and colour from the procedural texture at the
// exact hit point, plus the sensor degradations of the degraded variant.
#pragma once

#include <cstdint>

#include "core/camera.h"
#include "core/image.h"
#include "core/raycaster.h"
#include "core/rng.h"
#include "datasets/synth/scene.h"
#include "core/status.h"

namespace unislam::synth {

struct RgbdImage {
  ImageF color;         // RGB in [0,1]; black where nothing was hit
  DepthImage depth_m;   // z-depth in metres, 0 where nothing was hit
};

// Renders colour and depth at one pose. `caster` must be built from scene.mesh. `prim_id`, when
// given, receives each pixel's face (-1 on a miss).
RgbdImage render_rgbd(const SynthScene& scene, const RayCaster& caster, const PinholeCamera& cam,
                      const SE3d& world_from_cam, Image<int32_t>* prim_id = nullptr);

// The camera whose pixel (n j + s, n i + t) is the centre of sub-pixel (s, t) of an n x n grid over
// pixel (j, i) of `cam`: fx' = n fx, cx' = n cx + (n - 1) / 2 (and the same for y), so sub-pixel s
// of pixel j sits at u = j + (s + 1/2) / n - 1/2.
PinholeCamera subpixel_camera(const PinholeCamera& cam, int n);
// The mean of each n x n block of `hi` (width and height multiples of n): what a pixel of a real
// sensor integrates over its area, where a single ray through its centre aliases texture detail
// finer than the pixel.
ImageF box_downsample(const ImageF& hi, int n);
// Colour of render_rgbd integrated over each pixel's area with n x n rays (n = 1: the centre ray).
ImageF render_color_area(const SynthScene& scene, const RayCaster& caster, const PinholeCamera& cam,
                         const SE3d& world_from_cam, int n);

// Colour averaged over `samples` poses interpolated on SE(3) from `from` to `to` over the last
// `exposure` fraction of the interval (a shutter open while the camera moves); depth at `to`.
RgbdImage render_rgbd_blurred(const SynthScene& scene, const RayCaster& caster, const PinholeCamera& cam,
                              const SE3d& from, const SE3d& to, int samples, double exposure, int pixel_samples = 1);

struct DegradeOptions {
  double noise_coeff = 0.0012;    // depth noise sigma(z) = noise_coeff * z^2 (m)
  double hole_fraction = 0.05;    // fraction of the interior covered by invalid-depth blobs
  double hole_radius_min = 0.01;  // blob radii as fractions of the image width
  double hole_radius_max = 0.04;
  int border_px = -1;             // invalid border width; -1 = round(width / 80)
  double dropout = 0.01;          // probability that any other pixel's depth is dropped
  int blur_samples = 5;           // colour motion blur samples during the burst (<= 1: off)
  double blur_exposure = 0.8;     // fraction of the frame interval the shutter is open

  // Empty when valid, else the offending field and its range.
  Status Check() const;
};

// Degrades depth in place: noise, quantisation to 1/depth_scale, border, holes, dropout.
// Draws from `rng` in a fixed order, so the result depends only on the inputs and the seed.
void degrade_depth(DepthImage* depth_m, const DegradeOptions& options, double depth_scale, Rng* rng);

}  // namespace unislam::synth
