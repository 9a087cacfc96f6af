// The space the camera looked at (see observed_space.h).
#include "slam/mesh/observed_space.h"

#include <algorithm>
#include <cmath>

#include "core/parallel.h"

namespace unislam {

ObservedSpace::ObservedSpace(const PinholeCamera& cam, double margin_m, int cell_px)
    : cam_(cam), margin_m_(static_cast<float>(margin_m)), cell_px_(std::max(1, cell_px)) {
  cells_x_ = (cam_.width + cell_px_ - 1) / cell_px_;
  cells_y_ = (cam_.height + cell_px_ - 1) / cell_px_;
}

void ObservedSpace::add_view(const SE3d& world_from_cam, const std::vector<PixelDepth>& pixels) {
  View v;
  const SE3d cam_from_world = inverse(world_from_cam);
  const Mat3d R = cam_from_world.linear();
  const Vec3d t = cam_from_world.translation();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) v.r[3 * r + c] = static_cast<float>(R(r, c));
    v.t[r] = static_cast<float>(t[r]);
  }
  // Pixel i covers [i - 0.5, i + 0.5): cell floor((x + 0.5) / cell_px).
  std::vector<float> measured(static_cast<size_t>(cells_x_) * cells_y_, 0.0f);
  for (const PixelDepth& p : pixels) {
    if (!(p.depth_m > 0) || !std::isfinite(p.depth_m)) continue;
    const float cx = std::floor((p.x + 0.5f) / cell_px_), cy = std::floor((p.y + 0.5f) / cell_px_);
    if (!(cx >= 0 && cy >= 0 && cx < cells_x_ && cy < cells_y_)) continue;
    float& m = measured[static_cast<size_t>(cy) * cells_x_ + static_cast<size_t>(cx)];
    m = std::max(m, p.depth_m);
  }
  // A cell no stored pixel fell in (a keyframe keeps a fraction of its pixels) takes the largest
  // depth of its neighbours, so sparse samples still cover the image where depth was valid.
  v.max_depth = measured;
  for (int y = 0; y < cells_y_; ++y)
    for (int x = 0; x < cells_x_; ++x) {
      float& m = v.max_depth[static_cast<size_t>(y) * cells_x_ + x];
      if (m > 0) continue;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx >= 0 && ny >= 0 && nx < cells_x_ && ny < cells_y_)
            m = std::max(m, measured[static_cast<size_t>(ny) * cells_x_ + nx]);
        }
    }
  // The view observes nothing beyond its deepest cell plus the margin: its frustum cut there is
  // the pyramid from the camera centre to the four image corners at that depth.
  float deepest = 0;
  for (float d : v.max_depth) deepest = std::max(deepest, d);
  const double zmax = deepest + margin_m_;
  const Vec3d centre = world_from_cam.translation();
  for (int a = 0; a < 3; ++a) v.lo[a] = v.hi[a] = static_cast<float>(centre[a]);
  for (const double u : {-0.5, cam_.width - 0.5})
    for (const double w : {-0.5, cam_.height - 0.5}) {
      const Vec3d corner_cam((u - cam_.cx) / cam_.fx * zmax, (w - cam_.cy) / cam_.fy * zmax, zmax);
      const Vec3d corner = world_from_cam * corner_cam;
      for (int a = 0; a < 3; ++a) {
        v.lo[a] = std::min(v.lo[a], static_cast<float>(corner[a]));
        v.hi[a] = std::max(v.hi[a], static_cast<float>(corner[a]));
      }
    }
  views_.push_back(std::move(v));
}

bool ObservedSpace::view_sees(const View& v, float x, float y, float z) const {
  if (x < v.lo[0] || y < v.lo[1] || z < v.lo[2] || x > v.hi[0] || y > v.hi[1] || z > v.hi[2]) return false;
  const float zc = v.r[6] * x + v.r[7] * y + v.r[8] * z + v.t[2];
  if (!(zc > 1e-4f)) return false;
  const float xc = v.r[0] * x + v.r[1] * y + v.r[2] * z + v.t[0];
  const float yc = v.r[3] * x + v.r[4] * y + v.r[5] * z + v.t[1];
  const float u = static_cast<float>(cam_.fx) * xc / zc + static_cast<float>(cam_.cx);
  const float w = static_cast<float>(cam_.fy) * yc / zc + static_cast<float>(cam_.cy);
  const float cu = std::floor((u + 0.5f) / cell_px_), cw = std::floor((w + 0.5f) / cell_px_);
  if (!(u >= -0.5f && w >= -0.5f && u < cam_.width - 0.5f && w < cam_.height - 0.5f)) return false;
  const int ix = std::min(static_cast<int>(cu), cells_x_ - 1), iy = std::min(static_cast<int>(cw), cells_y_ - 1);
  const float d = v.max_depth[static_cast<size_t>(iy) * cells_x_ + ix];
  return d > 0 && zc <= d + margin_m_;
}

bool ObservedSpace::contains(const Vec3d& p) const {
  const float x = static_cast<float>(p.x()), y = static_cast<float>(p.y()), z = static_cast<float>(p.z());
  for (const View& v : views_)
    if (view_sees(v, x, y, z)) return true;
  return false;
}

void ObservedSpace::contains(const float* xyz, size_t n, uint8_t* observed) const {
  // A point's answer depends on the point alone (whether any view sees it), so neither the
  // chunking nor the order the views are tried in can change it. Neighbouring points are mostly
  // seen by the same view: the last one that saw a point of the chunk is tried first.
  const size_t nv = views_.size();
  parallel_for(0, static_cast<int64_t>(n), 4096, [&](int64_t b, int64_t e, int64_t) {
    size_t last = 0;
    for (int64_t k = b; k < e; ++k) {
      const float x = xyz[3 * k], y = xyz[3 * k + 1], z = xyz[3 * k + 2];
      uint8_t seen = 0;
      for (size_t j = 0; j < nv && !seen; ++j) {
        const size_t v = (last + j) % nv;
        if (view_sees(views_[v], x, y, z)) {
          seen = 1;
          last = v;
        }
      }
      observed[k] = seen;
    }
  });
}

}  // namespace unislam
