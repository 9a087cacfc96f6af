// Marching cubes with a case table derived from per-face rules instead of a typed-in table:
// on each cube face the sign-change points are joined into segments (an ambiguous face, with
// its two inside corners on a diagonal, always separates the inside corners), segments are
// chained into loops around the inside corners, and each loop is fan-triangulated. The face
// rule depends only on the face's own corner signs, so two cells sharing a face agree and the
// surface is watertight.
#include "slam/mesh/marching_cubes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "core/parallel.h"
#include "core/progress.h"

namespace unislam {
namespace {

// Corner c has offset (c & 1, (c >> 1) & 1, (c >> 2) & 1).
Vec3d corner_pos(int c) { return Vec3d(c & 1, (c >> 1) & 1, (c >> 2) & 1); }

// The 12 cube edges as corner pairs; edge e along axis e / 4.
constexpr int kEdgeCorners[12][2] = {
    {0, 1}, {2, 3}, {4, 5}, {6, 7},   // x edges
    {0, 2}, {1, 3}, {4, 6}, {5, 7},   // y edges
    {0, 4}, {1, 5}, {2, 6}, {3, 7}};  // z edges

int edge_between(int a, int b) {
  for (int e = 0; e < 12; ++e)
    if ((kEdgeCorners[e][0] == a && kEdgeCorners[e][1] == b) || (kEdgeCorners[e][0] == b && kEdgeCorners[e][1] == a))
      return e;
  return -1;
}

// Faces as corner cycles with their outward normals.
struct Face {
  int c[4];
  Vec3d normal;
};
const Face kFaces[6] = {
    {{0, 2, 6, 4}, Vec3d(-1, 0, 0)}, {{1, 3, 7, 5}, Vec3d(1, 0, 0)},
    {{0, 1, 5, 4}, Vec3d(0, -1, 0)}, {{2, 3, 7, 6}, Vec3d(0, 1, 0)},
    {{0, 1, 3, 2}, Vec3d(0, 0, -1)}, {{4, 5, 7, 6}, Vec3d(0, 0, 1)}};

Vec3d edge_mid(int e) { return 0.5 * (corner_pos(kEdgeCorners[e][0]) + corner_pos(kEdgeCorners[e][1])); }

struct Table {
  int8_t tri[256][32];
  Table() {
    for (int mask = 0; mask < 256; ++mask) {
      auto inside = [&](int c) { return (mask >> c) & 1; };
      // Directed segments (from edge, to edge): the inside corner lies to the left when the face
      // is seen from outside the cube.
      std::vector<std::pair<int, int>> segs;
      for (const Face& f : kFaces) {
        int crossings[4], n = 0;
        for (int k = 0; k < 4; ++k)
          if (inside(f.c[k]) != inside(f.c[(k + 1) % 4])) crossings[n++] = k;
        auto seg_around = [&](int corner_k) {
          // Segment cutting off face corner k: between its two incident face edges.
          const int prev = (corner_k + 3) % 4;
          const int e_in = edge_between(f.c[prev], f.c[corner_k]);
          const int e_out = edge_between(f.c[corner_k], f.c[(corner_k + 1) % 4]);
          return std::make_pair(e_in, e_out);
        };
        auto orient = [&](std::pair<int, int> s, int inside_corner) {
          const Vec3d a = edge_mid(s.first), b = edge_mid(s.second);
          const Vec3d p = corner_pos(inside_corner);
          if ((b - a).cross(p - a).dot(f.normal) < 0) std::swap(s.first, s.second);
          return s;
        };
        if (n == 2) {
          // One segment between the two crossing edges; pick an inside corner for orientation.
          const int ea = edge_between(f.c[crossings[0]], f.c[(crossings[0] + 1) % 4]);
          const int eb = edge_between(f.c[crossings[1]], f.c[(crossings[1] + 1) % 4]);
          int ic = -1;
          for (int k = 0; k < 4; ++k)
            if (inside(f.c[k])) ic = f.c[k];
          // The inside side is on the inside corners' side; with a run of 1-3 inside corners any
          // of them works for the orientation test except a corner lying on the segment line,
          // which cannot happen for edge midpoints.
          segs.push_back(orient({ea, eb}, ic));
        } else if (n == 4) {
          for (int k = 0; k < 4; ++k)
            if (inside(f.c[k])) segs.push_back(orient(seg_around(k), f.c[k]));
        }
      }
      // Chain into loops: every crossing edge starts exactly one segment and ends exactly one.
      std::vector<int8_t> out;
      std::vector<bool> used(segs.size(), false);
      for (size_t s0 = 0; s0 < segs.size(); ++s0) {
        if (used[s0]) continue;
        std::vector<int> loop;
        size_t cur = s0;
        while (!used[cur]) {
          used[cur] = true;
          loop.push_back(segs[cur].first);
          const int next_edge = segs[cur].second;
          size_t nxt = segs.size();
          for (size_t t = 0; t < segs.size(); ++t)
            if (!used[t] && segs[t].first == next_edge) nxt = t;
          if (nxt == segs.size()) break;
          cur = nxt;
        }
        // Loops run counter-clockwise around the inside seen from outside the cube, i.e. their
        // right-hand normal points inwards; emit reversed fans so normals point outside.
        for (size_t k = 1; k + 1 < loop.size(); ++k) {
          out.push_back(static_cast<int8_t>(loop[0]));
          out.push_back(static_cast<int8_t>(loop[k + 1]));
          out.push_back(static_cast<int8_t>(loop[k]));
        }
      }
      UNISLAM_CHECK(out.size() < 32, "marching cubes case with too many triangles");
      std::fill(std::begin(tri[mask]), std::end(tri[mask]), -1);
      std::copy(out.begin(), out.end(), tri[mask]);
    }
  }
};

const Table& table() {
  static const Table t;
  return t;
}

}  // namespace

const int8_t (*marching_cubes_table())[32] { return table().tri; }

Status MarchingCubesOptions::Check() const {
  if (!(voxel_m > 0) || !std::isfinite(voxel_m)) return Status::Error("mesh voxel must be positive");
  if (block_cells < 1) return Status::Error("mesh block_cells must be >= 1");
  if (batch < 64) return Status::Error("mesh batch must be >= 64");
  if (!std::isfinite(iso)) return Status::Error("mesh iso must be finite");
  return Status::Ok();
}

TriangleMesh marching_cubes(const Vec3d& lo, const Vec3d& hi, const SdfBatchFn& sdf,
                            const ColorBatchFn* color, const MarchingCubesOptions& opt,
                            MarchingCubesStats* stats) {
  const std::string problem = opt.Check().message();
  UNISLAM_CHECK(problem.empty(), problem);
  UNISLAM_CHECK((hi - lo).minCoeff() > 0, "marching_cubes needs a non-empty box");
  const auto& tri = table().tri;
  const double h = opt.voxel_m;
  const int B = opt.block_cells;
  // Cells per axis, rounded up so the grid covers the box.
  const Eigen::Vector3i cells = ((hi - lo) / h).array().ceil().cast<int>().max(1);
  const Eigen::Vector3i blocks = (cells.array() + B - 1) / B;
  const double band = opt.band_m > 0 ? opt.band_m : B * h * std::sqrt(3.0);
  auto grid_point = [&](int64_t i, int64_t j, int64_t k) {
    return Eigen::Vector3f(static_cast<float>(lo.x() + i * h), static_cast<float>(lo.y() + j * h),
                           static_cast<float>(lo.z() + k * h));
  };

  // Evaluates points in batches (the caller's function may itself be parallel); with
  // opt.within, only the points inside it, the others are NaN.
  int64_t outside_queries = 0;
  std::vector<uint8_t> inside;
  std::vector<float> kept_xyz, kept_val;
  auto evaluate_batch = [&](const float* xyz, size_t n, float* out) {
    if (!opt.within) {
      sdf(xyz, n, out);
      return;
    }
    inside.resize(n);
    opt.within(xyz, n, inside.data());
    kept_xyz.clear();
    for (size_t k = 0; k < n; ++k)
      if (inside[k]) kept_xyz.insert(kept_xyz.end(), {xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]});
    const size_t m = kept_xyz.size() / 3;
    kept_val.resize(m);
    if (m > 0) sdf(kept_xyz.data(), m, kept_val.data());
    outside_queries += static_cast<int64_t>(n - m);
    for (size_t k = 0, j = 0; k < n; ++k) out[k] = inside[k] ? kept_val[j++] : std::numeric_limits<float>::quiet_NaN();
  };
  auto evaluate = [&](const std::vector<float>& xyz, std::vector<float>* out) {
    const size_t n = xyz.size() / 3;
    out->assign(n, 0.0f);
    for (size_t s = 0; s < n; s += opt.batch) {
      const size_t m = std::min(opt.batch, n - s);
      evaluate_batch(xyz.data() + 3 * s, m, out->data() + s);
    }
  };

  // 1. Coarse pass at block corners.
  const Eigen::Vector3i cn = blocks.array() + 1;
  std::vector<float> xyz;
  xyz.reserve(static_cast<size_t>(cn.prod()) * 3);
  for (int k = 0; k < cn.z(); ++k)
    for (int j = 0; j < cn.y(); ++j)
      for (int i = 0; i < cn.x(); ++i) {
        const Eigen::Vector3f p = grid_point(std::min(i * B, cells.x()), std::min(j * B, cells.y()), std::min(k * B, cells.z()));
        xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
      }
  std::vector<float> coarse;
  evaluate(xyz, &coarse);
  auto cidx = [&](int i, int j, int k) { return (static_cast<size_t>(k) * cn.y() + j) * cn.x() + i; };
  std::vector<Eigen::Vector3i> active;
  for (int k = 0; k < blocks.z(); ++k)
    for (int j = 0; j < blocks.y(); ++j)
      for (int i = 0; i < blocks.x(); ++i) {
        bool any_in = false, any_out = false, near = false;
        for (int c = 0; c < 8; ++c) {
          const float v = coarse[cidx(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))];
          if (!std::isfinite(v)) continue;
          (v < opt.iso ? any_in : any_out) = true;
          near |= std::abs(v - opt.iso) < band;
        }
        if ((any_in && any_out) || near) active.emplace_back(i, j, k);
      }

  // 2. Dense pass per active block, in chunks of blocks; each chunk writes its own triangles
  //    as global edge keys, merged in chunk order (deterministic).
  const int V = B + 1;  // vertices per block side (fewer at the far edges of the grid)
  auto block_extent = [&](const Eigen::Vector3i& blk) {
    return Eigen::Vector3i(std::min(B, cells.x() - blk.x() * B) + 1, std::min(B, cells.y() - blk.y() * B) + 1,
                           std::min(B, cells.z() - blk.z() * B) + 1);
  };
  const int64_t nx = cells.x() + 1, ny = cells.y() + 1;
  auto vid = [&](int64_t i, int64_t j, int64_t k) { return (k * ny + j) * nx + i; };
  struct EdgePoint {
    uint64_t key;
    Vec3f p;
  };
  const int64_t block_points = static_cast<int64_t>(std::min<int64_t>(V, cells.x() + 1)) *
                               std::min<int64_t>(V, cells.y() + 1) * std::min<int64_t>(V, cells.z() + 1);
  const int64_t blocks_per_chunk = std::max<int64_t>(1, static_cast<int64_t>(opt.batch) / block_points);
  const int64_t nchunks = parallel_chunk_count(0, static_cast<int64_t>(active.size()), blocks_per_chunk);
  std::vector<std::vector<uint64_t>> chunk_tris(nchunks);
  std::vector<std::vector<EdgePoint>> chunk_points(nchunks);
  int64_t dense_queries = 0;
  ProgressBar bar(nchunks, "meshing");  // the field queries are the time (core/progress.h)
  for (int64_t ch = 0; ch < nchunks; ++ch) {
    const int64_t b0 = ch * blocks_per_chunk, b1 = std::min<int64_t>(active.size(), b0 + blocks_per_chunk);
    std::vector<float> bxyz;
    std::vector<size_t> offset(b1 - b0 + 1, 0);
    bxyz.reserve(static_cast<size_t>(b1 - b0) * block_points * 3);
    for (int64_t b = b0; b < b1; ++b) {
      const Eigen::Vector3i ext = block_extent(active[b]);
      for (int z = 0; z < ext.z(); ++z)
        for (int y = 0; y < ext.y(); ++y)
          for (int x = 0; x < ext.x(); ++x) {
            const Eigen::Vector3f p = grid_point(active[b].x() * B + x, active[b].y() * B + y, active[b].z() * B + z);
            bxyz.insert(bxyz.end(), {p.x(), p.y(), p.z()});
          }
      offset[b - b0 + 1] = offset[b - b0] + static_cast<size_t>(ext.prod());
    }
    std::vector<float> vals;
    evaluate(bxyz, &vals);
    dense_queries += static_cast<int64_t>(vals.size());
    auto& tris = chunk_tris[ch];
    auto& pts = chunk_points[ch];
    for (int64_t b = b0; b < b1; ++b) {
      const float* bv = vals.data() + offset[b - b0];
      const float* bp = bxyz.data() + 3 * offset[b - b0];
      const Eigen::Vector3i ext = block_extent(active[b]);
      const int64_t gi0 = active[b].x() * B, gj0 = active[b].y() * B, gk0 = active[b].z() * B;
      for (int z = 0; z + 1 < ext.z(); ++z)
        for (int y = 0; y + 1 < ext.y(); ++y)
          for (int x = 0; x + 1 < ext.x(); ++x) {
            const int64_t gi = gi0 + x, gj = gj0 + y, gk = gk0 + z;
            float v[8];
            int local[8];
            bool finite = true;
            int mask = 0;
            for (int c = 0; c < 8; ++c) {
              local[c] = ((z + ((c >> 2) & 1)) * ext.y() + (y + ((c >> 1) & 1))) * ext.x() + (x + (c & 1));
              v[c] = bv[local[c]];
              finite &= std::isfinite(v[c]);
              if (v[c] < opt.iso) mask |= 1 << c;
            }
            if (!finite || mask == 0 || mask == 255) continue;
            for (int t = 0; tri[mask][t] >= 0; ++t) {
              const int e = tri[mask][t];
              const int c0 = kEdgeCorners[e][0], c1 = kEdgeCorners[e][1];
              const int axis = e / 4;
              const int64_t key = vid(gi + (c0 & 1), gj + ((c0 >> 1) & 1), gk + ((c0 >> 2) & 1)) * 3 + axis;
              tris.push_back(static_cast<uint64_t>(key));
              const float denom = v[c1] - v[c0];
              const float s = denom != 0 ? std::clamp((opt.iso - v[c0]) / denom, 0.0f, 1.0f) : 0.5f;
              const Vec3f p0(bp + 3 * local[c0]), p1(bp + 3 * local[c1]);
              pts.push_back({static_cast<uint64_t>(key), p0 + s * (p1 - p0)});
            }
          }
    }
    bar.tick();
  }
  bar.finish();

  // 3. Merge: one vertex per distinct edge key (sorted, so the output order is deterministic).
  std::vector<EdgePoint> all;
  for (auto& p : chunk_points) all.insert(all.end(), p.begin(), p.end());
  std::sort(all.begin(), all.end(), [](const EdgePoint& a, const EdgePoint& b) { return a.key < b.key; });
  all.erase(std::unique(all.begin(), all.end(), [](const EdgePoint& a, const EdgePoint& b) { return a.key == b.key; }),
            all.end());
  TriangleMesh mesh;
  mesh.vertices.reserve(all.size());
  for (const auto& p : all) mesh.vertices.push_back(p.p);
  auto index_of = [&](uint64_t key) {
    auto it = std::lower_bound(all.begin(), all.end(), key, [](const EdgePoint& a, uint64_t k) { return a.key < k; });
    return static_cast<int32_t>(it - all.begin());
  };
  for (const auto& tris : chunk_tris)
    for (size_t t = 0; t + 2 < tris.size(); t += 3) {
      const int32_t a = index_of(tris[t]), b = index_of(tris[t + 1]), c = index_of(tris[t + 2]);
      if (a == b || b == c || a == c) continue;
      mesh.faces.push_back({a, b, c});
    }

  if (color && !mesh.vertices.empty()) {
    std::vector<float> vxyz(mesh.vertices.size() * 3), rgb(mesh.vertices.size() * 3);
    for (size_t i = 0; i < mesh.vertices.size(); ++i)
      for (int c = 0; c < 3; ++c) vxyz[3 * i + c] = mesh.vertices[i][c];
    for (size_t s = 0; s < mesh.vertices.size(); s += opt.batch) {
      const size_t m = std::min(opt.batch, mesh.vertices.size() - s);
      (*color)(vxyz.data() + 3 * s, m, rgb.data() + 3 * s);
    }
    mesh.colors.resize(mesh.vertices.size());
    for (size_t i = 0; i < mesh.vertices.size(); ++i)
      for (int c = 0; c < 3; ++c) {
        const float x = std::isfinite(rgb[3 * i + c]) ? std::clamp(rgb[3 * i + c], 0.0f, 1.0f) : 0.0f;
        mesh.colors[i][c] = static_cast<uint8_t>(std::lround(x * 255.0f));
      }
  }
  if (stats) {
    stats->coarse_queries = static_cast<int64_t>(coarse.size());
    stats->dense_queries = dense_queries;
    stats->active_blocks = static_cast<int64_t>(active.size());
    stats->total_blocks = static_cast<int64_t>(blocks.prod());
    stats->outside_queries = outside_queries;
  }
  return mesh;
}

}  // namespace unislam
