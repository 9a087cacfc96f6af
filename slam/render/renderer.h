// Batched rendering, uncertainty-reweighted losses (paper 3.2-3.3) and their backward to the
// field parameters, beta and the rays (hence the camera poses), for tracking (map frozen) and
// mapping (all gradients). Work is split into fixed tiles of rays, so results are identical for
// a given seed whatever the thread count; table gradients are scattered one level per task.
// Samples that cannot change a loss or a gradient beyond RenderOptions::weight_threshold get
// no colour evaluation and no backward (docs/field.md, "Samples that are skipped").
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/se3.h"
#include "slam/field/scene_field.h"
#include "slam/render/composite.h"
#include "slam/render/render_options.h"
#include "slam/render/sampling.h"

namespace unislam::render {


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
  // Rays the uncertainty mask took out of a loss they would otherwise enter (not confident, and
  // the loss config reweights that term): 0 when every reweight flag is off.
  int64_t masked_rays = 0;
  int64_t rgb_rays = 0, depth_rays = 0, center_samples = 0, tail_samples = 0, fs_samples = 0;
  double mean_pixel_uncertainty = 0;     // image-level beta: mean beta_m over the batch
  // Tracking diagnosis (stats.json per frame): the median |rendered - measured depth| over the
  // valid-depth rays (metres, before any outlier is dropped), and the valid-depth rays whose
  // accumulated weight p (the composite opacity) is below kLowWeight: rays into space the map
  // has not filled yet (unmapped).
  double median_depth_residual = 0;
  int64_t low_weight_rays = 0;
  static constexpr double kLowWeight = 0.5;
  // Work actually done: samples in the batch, samples whose colour was evaluated, samples that
  // went through the backward; and the compositing weight the colour of a ray left out (sum of
  // the skipped samples' w over rays whose colour was needed: mean and largest per ray).
  int64_t samples = 0, color_samples = 0, backward_samples = 0;
  double skipped_weight_mean = 0, skipped_weight_max = 0;
};

// What one pass over a batch computes.
enum class RenderMode {
  kRender,          // forward only, samples at bin centres (visualisation)
  kRenderJittered,  // forward only, the steps' jittered samples for a seed
  kRenderGeometry,  // forward only, bin centres, depth and p without any colour evaluation
  kTrackingLoss,    // tracking losses (valid-depth rays only), no gradients
  kMappingLoss,     // mapping losses, no gradients
  kTrackingStep,    // tracking losses and d loss / d rays (map frozen)
  kMappingStep,     // mapping losses, d loss / d parameters and optionally d loss / d rays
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
  explicit Renderer(const RenderOptions& cfg = RenderOptions());
  const RenderOptions& config() const { return cfg_; }

  // Tracking: map frozen; only d loss / d rays flows (grid spatial gradients, no table scatter,
  // no weight-gradient products). Rays without valid depth are skipped (docs/method.md).
  StepStats tracking_step(const field::SceneField<T>& field, const RayBatch<T>& rays,
                          const LossConfig& loss, uint64_t seed, RayGrads<T>* ray_grads);
  // Mapping: adds d loss / d parameters into field->grads() (touched rows recorded for the
  // sparse Adam) and optionally d loss / d rays for bundle adjustment. pose_rays (one flag per
  // ray, nullptr = every ray) names the rays whose pose is optimised; the others get zero ray
  // gradients and no spatial-gradient work.
  StepStats mapping_step(field::SceneField<T>* field, const RayBatch<T>& rays,
                         const LossConfig& loss, uint64_t seed, RayGrads<T>* ray_grads = nullptr,
                         const uint8_t* pose_rays = nullptr);
  // Loss only (no gradients), with the same sampling as the steps for this seed.
  StepStats evaluate_loss(const field::SceneField<T>& field, const RayBatch<T>& rays,
                          const LossConfig& loss, uint64_t seed, bool tracking);
  // Forward rendering; valid target depths guide the sampling, others use the two-pass path.
  // Samples sit at bin centres unless jitter_seed is given (then they are the steps' samples).
  void render_rays(const field::SceneField<T>& field, const RayBatch<T>& rays, RayRenders<T>* out,
                   const uint64_t* jitter_seed = nullptr);
  // The same at bin centres without the colour: out's depth, p, beta_m and depth_std are
  // render_rays' exactly (they depend on the geometry alone), its colours 0.
  void render_geometry(const field::SceneField<T>& field, const RayBatch<T>& rays, RayRenders<T>* out);
  // Every pixel of a camera (no distortion applied), for visualisation.
  RenderedImage render_image(const field::SceneField<T>& field, const PinholeCamera& camera,
                             const SE3d& world_from_cam, const DepthImage* depth_guide = nullptr);

 private:
  struct Plan;
  // The per-ray outputs of the pass just run, for R rays.
  void collect_renders(int64_t R, RayRenders<T>* out) const;
  // A subset of the batch's samples in tile order: tile t owns entries [begin[t], begin[t+1]),
  // its feature blocks start at begin[t] * K with leading dimension = the tile's count.
  struct SampleList {
    std::vector<int64_t> begin;
    std::vector<uint32_t> sample;       // index r * S + k into the batch
    std::vector<T> px, py, pz;          // normalised positions
    std::vector<T> feats, d_feats;      // encodings (colour list only) and d loss / d encodings
    std::vector<T> jac;                 // colour list only: d encodings / d position, [3K] blocks
    std::vector<T> dpx, dpy, dpz;       // d loss / d position (pose gradients)
    int64_t size() const { return begin.empty() ? 0 : begin.back(); }
  };

  struct Scratch;
  StepStats run(RenderMode mode, const field::SceneField<T>& field,
                field::SceneField<T>* grads_field, const RayBatch<T>& rays,
                const LossConfig& loss, uint64_t seed, RayGrads<T>* ray_grads,
                const uint8_t* pose_rays);
  // The phases of run, in order.
  void sample(const Plan& p);
  void geometry(const Plan& p);
  void classify(Plan* p, StepStats* st);
  void select(const Plan& p, StepStats* st);
  void appearance(const Plan& p);
  void losses_and_backward(const Plan& p, StepStats* st);
  void table_backward(const Plan& p);
  void ray_backward(const Plan& p);
  // The steps of losses_and_backward (renderer_losses.cpp): per tile, per ray, per batch.
  void decode_colors(const Plan& p, int64_t tile, Scratch& ws);
  void ray_losses(const Plan& p, int64_t r, int64_t r0, int64_t m, Scratch& ws, double* lsum,
                  T* d_beta);
  void sdf_losses(const Plan& p, int64_t r, double* lsum, T* d_s);
  void decoders_backward(const Plan& p, int64_t tile, Scratch& ws, T* cg);
  void reduce_losses(const Plan& p, StepStats* st);

  RenderOptions cfg_;
  // Batch buffers reused between steps (tile-blocked, see renderer.cpp and renderer_pass.h).
  std::vector<T> t_, px_, py_, pz_, feats_g_, jac_g_, hidden_g_, sdf_, w_;
  std::vector<uint8_t> set_;            // SampleSet of each sample
  std::vector<uint8_t> use_;            // per sample: bit 0 colour evaluated, bit 1 backward
  std::vector<T> ray_p_, ray_depth_, ray_rgb_;
  std::vector<uint8_t> ray_valid_, ray_rgb_in_, ray_depth_in_, ray_sdf_in_, ray_pose_;
  SampleList color_, bwd_;              // samples whose colour is evaluated / that get a backward
  std::vector<T> chunk_grads_;
  std::vector<double> chunk_losses_;
};

extern template class Renderer<float>;
extern template class Renderer<double>;

}  // namespace unislam::render
