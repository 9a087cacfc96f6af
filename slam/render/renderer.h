// Batched rendering, uncertainty-reweighted losses (paper 3.2-3.3) and their backward to the
// field parameters, beta and the rays (hence the camera poses), for tracking (map frozen) and
// mapping (all gradients). Work is split into fixed tiles of rays, so results are identical for
// a given seed whatever the thread count; table gradients are scattered one level per task.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/se3.h"
#include "slam/field/scene_field.h"
#include "slam/render/composite.h"
#include "slam/render/sampling.h"

namespace unislam::render {

// Loss weights and reweighting switches (paper eq. 9-16; method.md "Losses").
struct LossConfig {
  double w_rgb = 5, w_depth = 0.1, w_center = 200, w_tail = 10, w_fs = 5;
  double center_frac = 0.4;        // centre set |b| <= 0.4 tau, tail up to tau
  double cf_threshold = 1e-2;      // beta_unc_m: CF = beta_m <= threshold
  bool cf_rgb = false;             // confidence mask on L_rgb (tracking yes, mapping no)
  bool cf_depth = true;            // on L_dep
  bool cf_sdf = true;              // on L_c, L_t, L_fs
  bool drop_depth_outliers = false;  // tracking: drop rays with residual > factor x median
  double outlier_factor = 10;
  static LossConfig tracking();    // rgb 5, depth 1, centre 200, tail 50, fs 10; YYY
  static LossConfig mapping();     // rgb 5, depth 0.1, centre 200, tail 10, fs 5; YYN
  Status validate() const;
};

// Rays as structure of arrays: world origin, world direction (camera-frame z = 1 so that the ray
// parameter is z-depth), target colour in [0,1] and target depth in metres (0 = invalid).
template <class T>
struct RayBatch {
  std::vector<T> ox, oy, oz, dx, dy, dz, r, g, b, depth;
  void resize(int64_t n);
  int64_t size() const { return static_cast<int64_t>(ox.size()); }
};

// d loss / d origin and d loss / d direction per ray (world frame), for pose gradients.
template <class T>
struct RayGrads {
  std::vector<T> d_ox, d_oy, d_oz, d_dx, d_dy, d_dz;
  void resize(int64_t n);
};

struct StepStats {
  double loss = 0;                       // weighted total
  double rgb = 0, depth = 0, center = 0, tail = 0, fs = 0;  // unweighted terms
  int64_t rays = 0, valid_depth_rays = 0, confident_rays = 0, dropped_rays = 0;
  int64_t rgb_rays = 0, depth_rays = 0, center_samples = 0, tail_samples = 0, fs_samples = 0;
  double mean_pixel_uncertainty = 0;     // image-level beta: mean beta_m over the batch
};

// Per-ray forward results of render_rays.
template <class T>
struct RayRenders {
  std::vector<T> r, g, b, depth, p, beta_m, depth_std;
};

struct RenderedImage {
  ImageF rgb;          // 3 channels
  DepthImage depth;    // rendered z-depth
  ImageF uncertainty;  // beta_m = (1 - p)^2
  ImageF depth_std;    // sqrt(sum w (d - t)^2)
};

// Holds the batch buffers of one step, so one Renderer serves one caller at a time (the tracker
// and the mapper each own one); steps parallelise internally.
template <class T>
class Renderer {
 public:
  explicit Renderer(const SamplingConfig& cfg = SamplingConfig());
  const SamplingConfig& config() const { return cfg_; }

  // Tracking: map frozen; only d loss / d rays flows (grid spatial gradients, no table scatter,
  // no weight-gradient products). Rays without valid depth are skipped (method.md).
  StepStats tracking_step(const field::SceneField<T>& field, const RayBatch<T>& rays,
                          const LossConfig& loss, uint64_t seed, RayGrads<T>* ray_grads);
  // Mapping: adds d loss / d parameters into field->grads() (touched rows recorded for the
  // sparse Adam) and optionally d loss / d rays for bundle adjustment.
  StepStats mapping_step(field::SceneField<T>* field, const RayBatch<T>& rays,
                         const LossConfig& loss, uint64_t seed, RayGrads<T>* ray_grads = nullptr);
  // Loss only (no gradients), with the same sampling as the steps for this seed.
  StepStats evaluate_loss(const field::SceneField<T>& field, const RayBatch<T>& rays,
                          const LossConfig& loss, uint64_t seed, bool tracking);
  // Forward rendering; valid target depths guide the sampling, others use the two-pass path.
  // Samples sit at bin centres unless jitter_seed is given (then they are the steps' samples).
  void render_rays(const field::SceneField<T>& field, const RayBatch<T>& rays, RayRenders<T>* out,
                   const uint64_t* jitter_seed = nullptr);
  // Every pixel of a camera (no distortion applied), for visualisation.
  RenderedImage render_image(const field::SceneField<T>& field, const PinholeCamera& camera,
                             const SE3d& world_from_cam, const DepthImage* depth_guide = nullptr);

 private:
  struct Plan;
  StepStats run(const field::SceneField<T>& field, field::SceneField<T>* grads_field,
                const RayBatch<T>& rays, const LossConfig& loss, uint64_t seed, bool tracking,
                bool want_param_grads, RayGrads<T>* ray_grads, bool jitter, bool backward);

  SamplingConfig cfg_;
  // Batch buffers reused between steps (tile-blocked, see renderer.cpp).
  std::vector<T> t_, px_, py_, pz_, feats_g_, hidden_g_, sdf_, jac_g_, w_, feats_a_, jac_a_;
  std::vector<T> d_feats_g_, d_feats_a_;
  std::vector<T> ray_p_, ray_depth_, ray_rgb_;
  std::vector<uint8_t> ray_valid_, ray_rgb_in_, ray_depth_in_, ray_sdf_in_;
  std::vector<T> chunk_grads_;
  std::vector<double> chunk_losses_;
};

// Camera-to-world pose as optimised by tracking: quaternion (w, x, y, z), normalised in the
// forward pass, and translation.
struct PoseParams {
  std::array<double, 4> q{1, 0, 0, 0};
  std::array<double, 3> t{0, 0, 0};
  static PoseParams from_se3(const SE3d& world_from_cam);
  SE3d to_se3() const;
};

// World rays from camera-frame directions (z = 1): origin t, direction R(q/|q|) d_cam. Only the
// origin and direction fields of `rays` are written.
template <class T>
void rays_from_pose(const PoseParams& pose, const T* dcx, const T* dcy, const T* dcz, int64_t n,
                    RayBatch<T>* rays, int64_t offset = 0);
// d loss / d q (4, unnormalised quaternion) and d loss / d t from the per-ray gradients of rays
// [begin, end) built by rays_from_pose; dcx/dcy/dcz hold those rays' camera directions
// (dcx[0] belongs to ray begin).
template <class T>
void pose_backward(const PoseParams& pose, const T* dcx, const T* dcy, const T* dcz,
                   const RayGrads<T>& g, int64_t begin, int64_t end, std::array<double, 4>* d_q,
                   std::array<double, 3>* d_t);

extern template class Renderer<float>;
extern template class Renderer<double>;

}  // namespace unislam::render
