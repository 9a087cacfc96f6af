// Mapping / bundle adjustment iterations.
#include "slam/mapping/mapper.h"

#include <algorithm>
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
}  // namespace

MapResult Mapper::run(field::SceneField<float>* field, field::FieldOptimizer<float>* optimizer,
                      render::Renderer<float>& renderer, KeyframeDatabase* kfs, const std::vector<int>& window,
                      const RgbdFrame* current, SE3d* current_pose, bool current_is_first,
                      const PinholeCamera& cam, int iterations, Rng& rng) {
  optimizer->begin_call();  // mapping.field_optimizer = per_call: a fresh field Adam per call
  MapResult res;
  std::vector<Source> sources;
  const field::AdamGroupConfig pose_adam{opt_.lr_pose, 0.9, 0.999, 1e-8};
  res.keyframe_rays.assign(window.size(), 0);
  for (size_t j = 0; j < window.size(); ++j) {
    const int k = window[j];
    const Keyframe& kf = (*kfs)[k];
    if (kf.pixels.empty()) continue;  // no stored pixels: it can take no rays
    Source s;
    s.keyframe = k;
    s.window_slot = static_cast<int>(j);
    s.pool_size = static_cast<int64_t>(kf.pixels.size());
    s.pose = PoseParams::from_se3(kf.world_from_cam);
    s.adam = field::DenseAdam<double>(0, 7, pose_adam);
    sources.push_back(std::move(s));
  }
  // The oldest pose of the window is held (docs/method.md, "One mapping call"; the release
  // fixes the first pose of each BA window): keyframe 0 in global BA, the oldest keyframe of a
  // local BA or LLCO window, so that a local window cannot float away from the map around it.
  // It is the oldest keyframe that takes rays; with none, the current frame itself.
  // With mapping.fix_window_oldest false only keyframe 0 is held (the project's earlier rule).
  int oldest = -1;
  for (const Source& s : sources)
    if (oldest < 0 || s.keyframe < oldest) oldest = s.keyframe;
  const int held = opt_.fix_window_oldest ? oldest : 0;
  for (Source& s : sources) s.optimise = optimize_poses_ && s.keyframe != held;
  if (current && current->depth_m.pixel_count() > 0) {
    Source s;
    s.keyframe = -1;
    s.pool_size = static_cast<int64_t>(current->depth_m.pixel_count());
    s.pose = PoseParams::from_se3(*current_pose);
    s.optimise = optimize_poses_ && !current_is_first && (oldest >= 0 || !opt_.fix_window_oldest);
    s.adam = field::DenseAdam<double>(0, 7, pose_adam);
    sources.push_back(std::move(s));
  }
  if (sources.empty() || iterations <= 0) return res;
  for (const auto& s : sources) res.poses_optimized += s.optimise ? 1 : 0;

  const int n = opt_.rays;
  const render::LossConfig loss = opt_.loss(renderer.config());
  std::vector<int64_t> picks(n);  // per ray: the index of its pixel within its source
  for (int it = 0; it < iterations; ++it) {
    if (opt_.equal_ray_shares) draw_equal_shares(it, &sources, &picks, rng);
    else draw_pooled(&sources, &picks, rng);
    for (const Source& s : sources)
      (s.window_slot >= 0 ? res.keyframe_rays[s.window_slot] : res.current_rays) += s.ray_end - s.ray_begin;
    rays_.resize(n);
    dcx_.resize(n);
    dcy_.resize(n);
    dcz_.resize(n);
    size_t si = 0;
    for (int r = 0; r < n; ++r) {
      while (r >= sources[si].ray_end) ++si;
      const int64_t local = picks[r];
      int x, y;
      if (sources[si].keyframe >= 0) {
        const KeyframePixel& px = (*kfs)[sources[si].keyframe].pixels[local];
        x = px.x;
        y = px.y;
        rays_.r[r] = px.rgb[0] / 255.0f;
        rays_.g[r] = px.rgb[1] / 255.0f;
        rays_.b[r] = px.rgb[2] / 255.0f;
        rays_.depth[r] = px.depth_m;
      } else {
        const int w = current->depth_m.width;
        x = static_cast<int>(local % w);
        y = static_cast<int>(local / w);
        rays_.r[r] = current->color.at(x, y, 0);
        rays_.g[r] = current->color.at(x, y, 1);
        rays_.b[r] = current->color.at(x, y, 2);
        const float d = current->depth_m.at(x, y);
        rays_.depth[r] = std::isfinite(d) && d > 0 ? d : 0.0f;
      }
      const Vec3d dir = cam.pixel_center_ray(x, y);
      dcx_[r] = static_cast<float>(dir.x());
      dcy_[r] = static_cast<float>(dir.y());
      dcz_[r] = static_cast<float>(dir.z());
    }
    for (auto& s : sources)
      if (s.ray_end > s.ray_begin)
        rays_from_pose(s.pose, dcx_.data() + s.ray_begin, dcy_.data() + s.ray_begin, dcz_.data() + s.ray_begin,
                               s.ray_end - s.ray_begin, &rays_, s.ray_begin);
    const bool any_pose = res.poses_optimized > 0;
    // Spatial gradients only for rays whose pose moves (none for the window's fixed oldest pose).
    pose_rays_.assign(n, 0);
    for (const auto& s : sources)
      if (s.optimise) std::fill(pose_rays_.begin() + s.ray_begin, pose_rays_.begin() + s.ray_end, 1);
    const render::StepStats st = renderer.mapping_step(field, rays_, loss, rng.next_u64(),
                                                       any_pose ? &grads_ : nullptr, pose_rays_.data());
    if (it == 0) res.first_loss = st.loss;
    res.last_loss = st.loss;
    res.iterations = it + 1;
    res.rays_per_iteration = st.rays;
    // A non-finite loss or gradient (a NaN pose, depth or colour upstream) would poison the
    // parameters and the Adam moments for good: such an iteration takes no field step and no pose
    // step, and is counted (docs/method.md, "Mapping and strategic bundle adjustment").
    bool finite = std::isfinite(st.loss) && optimizer->gradients_finite(*field);
    if (any_pose) {
      for (auto& s : sources) {
        if (!s.optimise || s.ray_end <= s.ray_begin) continue;
        pose_backward(s.pose, dcx_.data() + s.ray_begin, dcy_.data() + s.ray_begin, dcz_.data() + s.ray_begin,
                      grads_, s.ray_begin, s.ray_end, &s.d_q, &s.d_t);
        for (double g : s.d_q) finite &= std::isfinite(g);
        for (double g : s.d_t) finite &= std::isfinite(g);
      }
    }
    if (!finite) {
      optimizer->discard(field);
      ++res.skipped_nonfinite_steps;
      continue;
    }
    optimizer->step(field);
    if (any_pose) {
      for (auto& s : sources) {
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
  }
  for (auto& s : sources) {
    if (!s.optimise) continue;
    if (s.keyframe >= 0) (*kfs)[s.keyframe].world_from_cam = s.pose.to_se3();
    else *current_pose = s.pose.to_se3();
  }
  return res;
}

}  // namespace unislam
