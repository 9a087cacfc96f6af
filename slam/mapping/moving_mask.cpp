// Moving-object mask (see moving_mask.h).
#include "slam/mapping/moving_mask.h"

#include <algorithm>
#include <cmath>

namespace unislam {

int moving_mask_block_px(int width) { return std::max(1, width / 80); }

MovingMask moving_object_mask(const field::SceneField<float>& field, render::Renderer<float>& renderer,
                              const PinholeCamera& cam, const RgbdFrame& frame, const SE3d& world_from_cam,
                              double margin_m, double empty_sdf_m) {
  const DepthImage& depth = frame.depth_m;
  const int W = depth.width, H = depth.height;
  const int b = moving_mask_block_px(W);
  const int bw = (W + b - 1) / b, bh = (H + b - 1) / b;
  // One unguided ray (depth 0) per block centre that has valid depth.
  std::vector<int> block_of, centre_x, centre_y;
  std::vector<float> measured;
  for (int by = 0; by < bh; ++by)
    for (int bx = 0; bx < bw; ++bx) {
      const int x = std::min(W - 1, bx * b + b / 2), y = std::min(H - 1, by * b + b / 2);
      const float d = depth.at(x, y);
      if (!(std::isfinite(d) && d > 0)) continue;
      block_of.push_back(by * bw + bx);
      centre_x.push_back(x);
      centre_y.push_back(y);
      measured.push_back(d);
    }
  const int64_t n = static_cast<int64_t>(block_of.size());
  render::RayBatch<float> rays;
  rays.resize(n);
  const Mat3d rot = world_from_cam.linear();
  const Vec3d o = world_from_cam.translation();
  for (int64_t k = 0; k < n; ++k) {
    const Vec3d dw = rot * cam.pixel_center_ray(centre_x[k], centre_y[k]);  // z = 1 in the camera: t is z-depth
    rays.ox[k] = static_cast<float>(o.x());
    rays.oy[k] = static_cast<float>(o.y());
    rays.oz[k] = static_cast<float>(o.z());
    rays.dx[k] = static_cast<float>(dw.x());
    rays.dy[k] = static_cast<float>(dw.y());
    rays.dz[k] = static_cast<float>(dw.z());
    rays.r[k] = rays.g[k] = rays.b[k] = 0;
    rays.depth[k] = 0;  // no guide: samples span the ray to the scene box
  }
  render::RayRenders<float> out;
  if (n > 0) renderer.render_geometry(field, rays, &out);
  // Candidates: a mapped surface lies beyond the measured depth. Of them, the moving blocks are
  // those whose measured point the map holds as empty space (SDF at least half the truncation):
  // a thin part the coarse unguided samples stepped over is mapped, its SDF near 0.
  std::vector<int64_t> cand;
  std::vector<float> px, py, pz;
  for (int64_t k = 0; k < n; ++k)
    if (out.p[k] >= 0.5f && out.depth[k] > measured[k] + static_cast<float>(margin_m)) {
      cand.push_back(k);
      px.push_back(rays.ox[k] + measured[k] * rays.dx[k]);
      py.push_back(rays.oy[k] + measured[k] * rays.dy[k]);
      pz.push_back(rays.oz[k] + measured[k] * rays.dz[k]);
    }
  std::vector<float> sdf(cand.size());
  if (!cand.empty()) field.query_sdf(px.data(), py.data(), pz.data(), static_cast<int64_t>(cand.size()), sdf.data());
  std::vector<uint8_t> moving(static_cast<size_t>(bw) * bh, 0);
  for (size_t c = 0; c < cand.size(); ++c)
    if (sdf[c] >= static_cast<float>(empty_sdf_m)) moving[block_of[cand[c]]] = 1;
  std::vector<uint8_t> grown(moving.size(), 0);
  for (int by = 0; by < bh; ++by)
    for (int bx = 0; bx < bw; ++bx) {
      if (!moving[by * bw + bx]) continue;
      for (int yy = std::max(0, by - 1); yy <= std::min(bh - 1, by + 1); ++yy)
        for (int xx = std::max(0, bx - 1); xx <= std::min(bw - 1, bx + 1); ++xx) grown[yy * bw + xx] = 1;
    }
  MovingMask mask;
  mask.excluded.assign(static_cast<size_t>(W) * H, 0);
  mask.kept.reserve(mask.excluded.size());
  int64_t valid = 0, valid_excluded = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t idx = static_cast<size_t>(y) * W + x;
      const bool out_px = grown[(y / b) * bw + x / b] != 0;
      mask.excluded[idx] = out_px ? 1 : 0;
      if (!out_px) mask.kept.push_back(static_cast<uint32_t>(idx));
      const float d = depth.data[idx];
      if (std::isfinite(d) && d > 0) {
        ++valid;
        valid_excluded += out_px;
      }
    }
  mask.valid_fraction = valid > 0 ? static_cast<double>(valid_excluded) / static_cast<double>(valid) : 0.0;
  return mask;
}

}  // namespace unislam
