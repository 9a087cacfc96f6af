// Tracking loop.
#include "slam/tracking/tracker.h"

#include <cmath>
#include <limits>

#include "slam/field/adam.h"

namespace unislam {

render::LossConfig TrackingOptions::loss(const render::RenderOptions& render) const {
  render::LossConfig c = render::LossConfig::tracking();
  c.pixel_uncertainty_threshold = render.pixel_uncertainty_threshold;
  c.weights = weights;
  c.reweight = reweight;
  c.outlier_factor = outlier_factor;
  c.tracking_rays_without_depth = rays_without_depth;
  return c;
}

Status TrackingOptions::Check() const {
  if (iterations < 0) return Status::Error("option 'tracking.iterations' must be >= 0");
  if (iterations_without_velocity < 0)
    return Status::Error("option 'tracking.iterations_without_velocity' must be >= 0, got " +
                         std::to_string(iterations_without_velocity));
  if (rays < 1) return Status::Error("option 'tracking.rays' must be >= 1");
  if (edge_margin_px < 0) return Status::Error("option 'tracking.edge_margin_px' must be >= 0");
  if (!(lr_translation >= 0) || !std::isfinite(lr_translation))
    return Status::Error("option 'tracking.lr_translation' must be >= 0");
  if (!(lr_rotation >= 0) || !std::isfinite(lr_rotation))
    return Status::Error("option 'tracking.lr_rotation' must be >= 0");
  if (!(adam_beta1 >= 0 && adam_beta1 < 1))
    return Status::Error("option 'tracking.adam_beta1' must be in [0, 1), got " + std::to_string(adam_beta1));
  if (!(adam_beta2 >= 0 && adam_beta2 < 1))
    return Status::Error("option 'tracking.adam_beta2' must be in [0, 1), got " + std::to_string(adam_beta2));
  if (uncertain_iteration_factor < 1)
    return Status::Error("option 'tracking.uncertain_iteration_factor' must be >= 1, got " +
                         std::to_string(uncertain_iteration_factor));
  if (Status s = loss(render::RenderOptions{}).Check(); !s.ok()) return Status::Error("tracking." + s.message());
  return Status::Ok();
}

std::vector<uint32_t> tracking_pixel_pool(const RgbdFrame& frame, int edge_margin_px, bool without_depth) {
  std::vector<uint32_t> pool;
  const auto& d = frame.depth_m;
  for (int y = edge_margin_px; y < d.height - edge_margin_px; ++y)
    for (int x = edge_margin_px; x < d.width - edge_margin_px; ++x) {
      const float v = d.at(x, y);
      if (without_depth || (std::isfinite(v) && v > 0)) pool.push_back(static_cast<uint32_t>(y) * d.width + x);
    }
  return pool;
}

void draw_frame_rays(const RgbdFrame& frame, const PinholeCamera& cam, const std::vector<uint32_t>& pool,
                     int n, const PoseParams& pose, Rng& rng, render::RayBatch<float>* rays,
                     std::vector<float>* dcx, std::vector<float>* dcy, std::vector<float>* dcz) {
  rays->resize(n);
  dcx->resize(n);
  dcy->resize(n);
  dcz->resize(n);
  const int w = frame.depth_m.width;
  for (int k = 0; k < n; ++k) {
    const uint32_t idx = pool[rng.uniform_int(pool.size())];
    const int x = static_cast<int>(idx % w), y = static_cast<int>(idx / w);
    const Vec3d d = cam.pixel_center_ray(x, y);
    (*dcx)[k] = static_cast<float>(d.x());
    (*dcy)[k] = static_cast<float>(d.y());
    (*dcz)[k] = static_cast<float>(d.z());
    rays->r[k] = frame.color.at(x, y, 0);
    rays->g[k] = frame.color.at(x, y, 1);
    rays->b[k] = frame.color.at(x, y, 2);
    rays->depth[k] = frame.depth_m.at(x, y);
  }
  rays_from_pose(pose, dcx->data(), dcy->data(), dcz->data(), n, rays);
}

bool has_loss_term(const render::StepStats& st) {
  return st.rgb_rays + st.depth_rays + st.center_samples + st.tail_samples + st.fs_samples > 0;
}

TrackResult Tracker::track(const field::SceneField<float>& field, render::Renderer<float>& renderer,
                           const RgbdFrame& frame, const PinholeCamera& cam, const SE3d& init, Rng& rng,
                           bool without_velocity) {
  TrackResult res;
  res.world_from_cam = init;
  const int iterations = without_velocity && cfg_.iterations_without_velocity > 0
                             ? cfg_.iterations_without_velocity
                             : cfg_.iterations;
  const std::vector<uint32_t> pool = tracking_pixel_pool(frame, cfg_.edge_margin_px, cfg_.rays_without_depth);
  if (pool.empty() || iterations == 0) return res;
  const render::LossConfig loss = cfg_.loss(renderer.config());

  // Pose parameters: [qw qx qy qz | tx ty tz], Adam groups with separate learning rates.
  PoseParams pose = PoseParams::from_se3(init);
  double params[7], grads[7];
  field::DenseAdam<double> adam_q(0, 4, {cfg_.lr_rotation, cfg_.adam_beta1, cfg_.adam_beta2, 1e-8});
  field::DenseAdam<double> adam_t(4, 7, {cfg_.lr_translation, cfg_.adam_beta1, cfg_.adam_beta2, 1e-8});
  double best = std::numeric_limits<double>::infinity();
  int total_iterations = iterations;
  for (int it = 0; it < total_iterations; ++it) {
    draw_frame_rays(frame, cam, pool, cfg_.rays, pose, rng, &rays_, &dcx_, &dcy_, &dcz_);
    grads_.resize(cfg_.rays);
    const render::StepStats st = renderer.tracking_step(field, rays_, loss, rng.next_u64(), &grads_);
    res.iterations = it + 1;
    res.image_uncertainty = st.mean_pixel_uncertainty;
    res.rays_used = st.rays;
    res.rays_drawn += st.rays;
    res.masked_rays += st.masked_rays;
    if (it == 0) res.first_loss = st.loss;
    // An uncertain frame (image uncertainty of the last regular iteration above beta_unc) goes on
    // with the same Adam state, as the release's doubling does (docs/method.md, "Tracking").
    if (it + 1 == iterations && cfg_.uncertain_iteration_factor > 1 &&
        res.image_uncertainty > uncertainty_threshold_) {
      total_iterations = iterations * cfg_.uncertain_iteration_factor;
      res.extra_iterations = total_iterations - iterations;
    }
    // The loss belongs to the pose the rays were built from (before this iteration's update). An
    // iteration whose loss has no term (no confident ray: the masks of docs/method.md, "Losses",
    // left every set empty, so the loss is 0 by construction) says nothing about its pose and
    // must not win the selection.
    if (has_loss_term(st) && std::isfinite(st.loss) && st.loss < best) {
      best = st.loss;
      res.world_from_cam = pose.to_se3();
      res.tracked = true;
    }
    std::array<double, 4> d_q{};
    std::array<double, 3> d_t{};
    pose_backward(pose, dcx_.data(), dcy_.data(), dcz_.data(), grads_, 0, cfg_.rays, &d_q, &d_t);
    for (int k = 0; k < 4; ++k) {
      params[k] = pose.q[k];
      grads[k] = d_q[k];
    }
    for (int k = 0; k < 3; ++k) {
      params[4 + k] = pose.t[k];
      grads[4 + k] = d_t[k];
    }
    // A non-finite loss or gradient must not reach Adam (it would poison the pose and the moments
    // for the rest of the frame): the iteration takes no step and is counted (docs/method.md,
    // "Tracking"); the next one draws new rays from the same pose.
    bool finite = std::isfinite(st.loss);
    for (double g : grads) finite &= std::isfinite(g);
    if (!finite) {
      ++res.skipped_nonfinite_steps;
      continue;
    }
    adam_q.step(params, grads);
    adam_t.step(params, grads);
    for (int k = 0; k < 4; ++k) pose.q[k] = params[k];
    for (int k = 0; k < 3; ++k) pose.t[k] = params[4 + k];
  }
  res.best_loss = std::isfinite(best) ? best : 0.0;
  return res;
}

}  // namespace unislam
