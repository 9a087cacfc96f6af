// Mapping / bundle adjustment iterations.
#include "slam/mapping/mapper.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "slam/field/adam.h"

namespace unislam {

namespace {
struct Source {
  int keyframe = -1;           // -1: the current frame
  int window_slot = -1;        // its position in the window (-1: the current frame)
  int64_t pool_size = 0;       // pixels it draws from: stored ones (keyframe) or all (current)
  PoseParams pose;
  bool optimise = false;
  field::DenseAdam<double> adam;
  int64_t ray_begin = 0, ray_end = 0;
  std::array<double, 4> d_q{};  // this iteration's pose gradient
  std::array<double, 3> d_t{};
};

// One iteration's rays, drawn uniformly with replacement from the seeded stream: each source's
// range [ray_begin, ray_end) of the picks and, per ray, its pixel's index within the source. A
// source's rays are contiguous (the pose backward works on ray ranges) and sorted (sequential
// access to the stored pixels).
//
// Equal shares (docs/method.md, "One mapping call"): each of the F sources gets floor(n / F)
// rays from its own pixels, whatever its pixel count, so the current frame (all its pixels)
// does not outweigh a keyframe (its stored fraction) as a pooled draw would. The n mod F rays
// left over go one each to n mod F consecutive sources (cyclically) starting at
// (it * (n mod F)) mod F: over iterations every source gets the same number, and with n < F
// every source gets rays within ceil(F / n) iterations.
void draw_equal_shares(int it, std::vector<Source>* sources, std::vector<int64_t>* picks, Rng& rng) {
  const int64_t n = static_cast<int64_t>(picks->size());
  const int64_t n_sources = static_cast<int64_t>(sources->size());
  const int64_t share = n / n_sources, extra = n % n_sources;
  const int64_t first_extra = (static_cast<int64_t>(it) * extra) % n_sources;
  int64_t begin = 0;
  for (int64_t j = 0; j < n_sources; ++j) {
    Source& s = (*sources)[j];
    const bool gets_extra = (j - first_extra + n_sources) % n_sources < extra;
    s.ray_begin = begin;
    s.ray_end = begin + share + (gets_extra ? 1 : 0);
    begin = s.ray_end;
    for (int64_t r = s.ray_begin; r < s.ray_end; ++r)
      (*picks)[r] = static_cast<int64_t>(rng.uniform_int(static_cast<uint64_t>(s.pool_size)));
    std::sort(picks->begin() + s.ray_begin, picks->begin() + s.ray_end);
  }
}

// mapping.equal_ray_shares = false: every ray picks uniformly from the pooled pixels of all
// sources (the project's earlier draw), so a source's expected share is its pixel count over the
// pool's.
void draw_pooled(std::vector<Source>* sources, std::vector<int64_t>* picks, Rng& rng) {
  int64_t pool = 0;
  for (const Source& s : *sources) pool += s.pool_size;
  for (int64_t& p : *picks) p = static_cast<int64_t>(rng.uniform_int(static_cast<uint64_t>(pool)));
  std::sort(picks->begin(), picks->end());  // the rays of one source become contiguous
  int64_t pool_begin = 0;
  for (Source& s : *sources) {
    s.ray_begin = std::lower_bound(picks->begin(), picks->end(), pool_begin) - picks->begin();
    s.ray_end = std::lower_bound(picks->begin(), picks->end(), pool_begin + s.pool_size) - picks->begin();
    for (int64_t r = s.ray_begin; r < s.ray_end; ++r) (*picks)[r] -= pool_begin;
    pool_begin += s.pool_size;
  }
}

// One call of Mapper::run: the frames its rays come from (the window's keyframes with stored
// pixels, then the current frame), their poses and the iterations over them.
class MappingCall {
 public:
  MappingCall(const MappingOptions& opt, bool optimize_poses, const MapContext& ctx, const MapRequest& req,
              MapperBuffers& buffers)
      : opt_(opt), ctx_(ctx), req_(req), buf_(buffers) {
    res_.world_from_current = req.world_from_current;
    add_sources(optimize_poses);
  }
  MapResult run();

 private:
  const MappingOptions& opt_;
  const MapContext& ctx_;
  const MapRequest& req_;
  MapperBuffers& buf_;
  std::vector<Source> sources_;
  MapResult res_;

  void add_sources(bool optimize_poses);
  // Each ray's colour, depth and world-frame origin and direction, from its pixel in its source.
  void gather_rays(const std::vector<int64_t>& picks);
  // The pose gradients of the sources whose pose moves (Source::d_q, d_t); false when one is
  // not finite.
  bool pose_gradients();
  void step_poses();
};

void MappingCall::add_sources(bool optimize_poses) {
  const field::AdamGroupConfig pose_adam{opt_.lr_pose, 0.9, 0.999, 1e-8};
  res_.keyframe_rays.assign(req_.window.size(), 0);
  for (size_t j = 0; j < req_.window.size(); ++j) {
    const int k = req_.window[j];
    const Keyframe& kf = ctx_.keyframes[k];
    if (kf.pixels.empty()) continue;  // no stored pixels: it can take no rays
    Source s;
    s.keyframe = k;
    s.window_slot = static_cast<int>(j);
    s.pool_size = static_cast<int64_t>(kf.pixels.size());
    s.pose = PoseParams::from_se3(kf.world_from_cam);
    s.adam = field::DenseAdam<double>(0, 7, pose_adam);
    sources_.push_back(std::move(s));
  }
  // The oldest pose of the window is held (docs/method.md, "One mapping call"; the release
  // fixes the first pose of each BA window): keyframe 0 in global BA, the oldest keyframe of a
  // local BA or LLCO window, so that a local window cannot float away from the map around it.
  // It is the oldest keyframe that takes rays; with none, the current frame itself.
  // With mapping.fix_window_oldest false only keyframe 0 is held (the project's earlier rule).
  int oldest = -1;
  for (const Source& s : sources_)
    if (oldest < 0 || s.keyframe < oldest) oldest = s.keyframe;
  const int held = opt_.fix_window_oldest ? oldest : 0;
  for (Source& s : sources_) s.optimise = optimize_poses && s.keyframe != held;
  const RgbdFrame* current = req_.current;
  if (current && current->depth_m.pixel_count() > 0 && (!req_.current_pixels || !req_.current_pixels->empty())) {
    Source s;
    s.keyframe = -1;
    s.pool_size = static_cast<int64_t>(req_.current_pixels ? req_.current_pixels->size()
                                                            : current->depth_m.pixel_count());
    s.pose = PoseParams::from_se3(req_.world_from_current);
    s.optimise = optimize_poses && !req_.fix_current_pose && (oldest >= 0 || !opt_.fix_window_oldest);
    s.adam = field::DenseAdam<double>(0, 7, pose_adam);
    sources_.push_back(std::move(s));
  }
}

void MappingCall::gather_rays(const std::vector<int64_t>& picks) {
  const int n = opt_.rays;
  render::RayBatch<float>& rays = buf_.rays;
  rays.resize(n);
  buf_.dir_x.resize(n);
  buf_.dir_y.resize(n);
  buf_.dir_z.resize(n);
  const RgbdFrame* current = req_.current;
  size_t si = 0;
  for (int r = 0; r < n; ++r) {
    while (r >= sources_[si].ray_end) ++si;
    const int64_t local = picks[r];
    int x, y;
    if (sources_[si].keyframe >= 0) {
      const KeyframePixel& px = ctx_.keyframes[sources_[si].keyframe].pixels[local];
      x = px.x;
      y = px.y;
      rays.r[r] = px.rgb[0] / 255.0f;
      rays.g[r] = px.rgb[1] / 255.0f;
      rays.b[r] = px.rgb[2] / 255.0f;
      rays.depth[r] = px.depth_m;
    } else {
      const int w = current->depth_m.width;
      const int64_t idx = req_.current_pixels ? static_cast<int64_t>((*req_.current_pixels)[local]) : local;
      x = static_cast<int>(idx % w);
      y = static_cast<int>(idx / w);
      rays.r[r] = current->color.at(x, y, 0);
      rays.g[r] = current->color.at(x, y, 1);
      rays.b[r] = current->color.at(x, y, 2);
      const float d = current->depth_m.at(x, y);
      rays.depth[r] = std::isfinite(d) && d > 0 ? d : 0.0f;
    }
    const Vec3d dir = ctx_.cam.pixel_center_ray(x, y);
    buf_.dir_x[r] = static_cast<float>(dir.x());
    buf_.dir_y[r] = static_cast<float>(dir.y());
    buf_.dir_z[r] = static_cast<float>(dir.z());
  }
  for (auto& s : sources_)
    if (s.ray_end > s.ray_begin)
      rays_from_pose(s.pose, buf_.dir_x.data() + s.ray_begin, buf_.dir_y.data() + s.ray_begin,
                     buf_.dir_z.data() + s.ray_begin, s.ray_end - s.ray_begin, &rays, s.ray_begin);
}

bool MappingCall::pose_gradients() {
  bool finite = true;
  for (auto& s : sources_) {
    if (!s.optimise || s.ray_end <= s.ray_begin) continue;
    pose_backward(s.pose, buf_.dir_x.data() + s.ray_begin, buf_.dir_y.data() + s.ray_begin,
                  buf_.dir_z.data() + s.ray_begin, buf_.grads, s.ray_begin, s.ray_end, &s.d_q, &s.d_t);
    for (double g : s.d_q) finite &= std::isfinite(g);
    for (double g : s.d_t) finite &= std::isfinite(g);
  }
  return finite;
}

void MappingCall::step_poses() {
  for (auto& s : sources_) {
    if (!s.optimise || s.ray_end <= s.ray_begin) continue;
    double params[7], g[7];
    for (int k = 0; k < 4; ++k) {
      params[k] = s.pose.q[k];
      g[k] = s.d_q[k];
    }
    for (int k = 0; k < 3; ++k) {
      params[4 + k] = s.pose.t[k];
      g[4 + k] = s.d_t[k];
    }
    s.adam.step(params, g);
    for (int k = 0; k < 4; ++k) s.pose.q[k] = params[k];
    for (int k = 0; k < 3; ++k) s.pose.t[k] = params[4 + k];
  }
}

MapResult MappingCall::run() {
  if (sources_.empty() || req_.iterations <= 0) return res_;
  for (const auto& s : sources_) res_.poses_optimized += s.optimise ? 1 : 0;
  const bool any_pose = res_.poses_optimized > 0;
  const int n = opt_.rays;
  const render::LossConfig loss = opt_.loss(ctx_.renderer.config());
  std::vector<int64_t> picks(n);  // per ray: the index of its pixel within its source
  for (int it = 0; it < req_.iterations; ++it) {
    if (opt_.equal_ray_shares) draw_equal_shares(it, &sources_, &picks, ctx_.rng);
    else draw_pooled(&sources_, &picks, ctx_.rng);
    for (const Source& s : sources_)
      (s.window_slot >= 0 ? res_.keyframe_rays[s.window_slot] : res_.current_rays) += s.ray_end - s.ray_begin;
    gather_rays(picks);
    // Spatial gradients only for rays whose pose moves (none for the window's fixed oldest pose).
    buf_.pose_rays.assign(n, 0);
    for (const auto& s : sources_)
      if (s.optimise) std::fill(buf_.pose_rays.begin() + s.ray_begin, buf_.pose_rays.begin() + s.ray_end, 1);
    const render::StepStats st = ctx_.renderer.mapping_step(&ctx_.field, buf_.rays, loss, ctx_.rng.next_u64(),
                                                            any_pose ? &buf_.grads : nullptr, buf_.pose_rays.data());
    if (it == 0) res_.first_loss = st.loss;
    res_.last_loss = st.loss;
    res_.iterations = it + 1;
    res_.rays_per_iteration = st.rays;
    // A non-finite loss or gradient (a NaN pose, depth or colour upstream) would poison the
    // parameters and the Adam moments for good: such an iteration takes no field step and no pose
    // step, and is counted (docs/method.md, "Mapping and strategic bundle adjustment").
    bool finite = std::isfinite(st.loss) && ctx_.optimizer.gradients_finite(ctx_.field);
    if (any_pose && !pose_gradients()) finite = false;
    if (!finite) {
      ctx_.optimizer.discard(&ctx_.field);
      ++res_.skipped_nonfinite_steps;
      continue;
    }
    ctx_.optimizer.step(&ctx_.field);
    if (any_pose) step_poses();
  }
  for (auto& s : sources_) {
    if (!s.optimise) continue;
    if (s.keyframe >= 0) ctx_.keyframes[s.keyframe].world_from_cam = s.pose.to_se3();
    else res_.world_from_current = s.pose.to_se3();
  }
  return res_;
}

}  // namespace

MapResult Mapper::run(const MapContext& ctx, const MapRequest& request) {
  const auto t0 = std::chrono::steady_clock::now();
  ctx.optimizer.begin_call();  // mapping.field_optimizer = per_call: a fresh field Adam per call
  MapResult res = MappingCall(opt_, optimize_poses_, ctx, request, buffers_).run();
  res.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace unislam
