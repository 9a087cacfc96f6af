// The sensor variant's world and per-frame effects (see sensor.h, docs/synth.md).
#include "datasets/synth/sensor.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "datasets/synth/mesh_builder.h"

namespace unislam::synth {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr uint64_t kSensorWorldStream = 0x5E9503D1ull;
// Dark (IR-absorbing) materials are also dark in colour: their texture is scaled by this.
constexpr float kDarkAlbedo = 0.2f;
// Clearance between the moving cylinder's surface and the camera centre.
constexpr double kMoverCameraClearance = 0.6;
// Furniture that stands closer than this to a wall blocks a window behind it.
constexpr double kOpeningFreeDepth = 0.8;
constexpr int kOpeningCandidates = 24;  // seeded window candidates scored by visibility

// The window's size and height on the wall, each drawn uniformly from its range (m).
struct WindowShape {
  double width_lo, width_hi, height_lo, height_hi, bottom_lo, bottom_hi;
};
// A window at the usual height, its sill at 0.7-1.0 m; tried first.
constexpr WindowShape kSillWindow{0.8, 1.5, 0.9, 1.3, 0.7, 1.0};
// A high window above desks and low furniture (sill at 1.0-1.2 m), tried only when the camera
// path sees no sill window: a room whose looked-at walls are lined with desks still gets an
// opening in view.
constexpr WindowShape kHighWindow{1.2, 2.0, 0.9, 1.2, 1.0, 1.2};

Vec3f face_normal(const TriangleMesh& m, int32_t f) {
  const auto& t = m.faces[static_cast<size_t>(f)];
  const Vec3f a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
  const Vec3f n = (b - a).cross(c - a);
  const float len = n.norm();
  return len > 0 ? Vec3f(n / len) : Vec3f::Zero();
}

// Whether every vertex of face f lies on one of the room box's six planes.
bool on_room_box(const TriangleMesh& m, size_t f, const Vec3d& hi) {
  const auto& t = m.faces[f];
  for (int axis = 0; axis < 3; ++axis)
    for (double plane : {0.0, hi[axis]}) {
      bool all = true;
      for (int k = 0; k < 3; ++k) all = all && std::abs(m.vertices[t[k]][axis] - plane) < 1e-5;
      if (all) return true;
    }
  return false;
}

// Marks materials dark, then glossy: furniture materials in a seeded random order until each class
// covers its share of the furniture's area (room surfaces stay plain). Dark ones get dark colours.
void assign_materials(const SensorOptions& o, Rng rng, SensorWorld* w) {
  SynthScene& s = w->statics;
  const size_t nm = s.materials.size();
  std::vector<double> area(nm, 0.0);
  std::vector<uint8_t> room_only(nm, 1);
  for (size_t f = 0; f < s.mesh.faces.size(); ++f) {
    const uint16_t m = s.face_material[f];
    const auto& t = s.mesh.faces[f];
    area[m] += 0.5 * (s.mesh.vertices[t[1]] - s.mesh.vertices[t[0]]).cross(s.mesh.vertices[t[2]] - s.mesh.vertices[t[0]]).norm();
    if (room_only[m] && !on_room_box(s.mesh, f, s.room_hi)) room_only[m] = 0;
  }
  std::vector<uint16_t> furniture;
  double total = 0;
  for (size_t m = 0; m < nm; ++m)
    if (!room_only[m] && area[m] > 0) {
      furniture.push_back(static_cast<uint16_t>(m));
      total += area[m];
    }
  for (size_t i = furniture.size(); i > 1; --i) std::swap(furniture[i - 1], furniture[rng.uniform_int(i)]);
  size_t next = 0;
  for (const auto& [surface, share] : {std::pair{Surface::kDark, o.dark_fraction}, std::pair{Surface::kGlossy, o.glossy_fraction}}) {
    double covered = 0;
    while (covered < share * total && next < furniture.size()) {
      const uint16_t m = furniture[next++];
      w->material_surface[m] = surface;
      covered += area[m];
    }
  }
  for (size_t m = 0; m < nm; ++m)
    if (w->material_surface[m] == Surface::kDark) {
      s.materials[m].color_a *= kDarkAlbedo;
      s.materials[m].color_b *= kDarkAlbedo;
    }
  // Vertex colours of the darkened faces, as MeshBuilder::mesh() computes them.
  for (size_t f = 0; f < s.mesh.faces.size(); ++f) {
    const uint16_t m = s.face_material[f];
    if (w->material_surface[m] != Surface::kDark) continue;
    for (int32_t v : s.mesh.faces[f]) {
      const Vec3f c = shade(s.materials[m], s.mesh.vertices[v]) * 255.0f;
      for (int k = 0; k < 3; ++k) s.mesh.colors[v][k] = static_cast<uint8_t>(std::clamp(std::lround(c[k]), 0l, 255l));
    }
  }
}

// Wall geometry: the plane's axis and coordinate, the axis along the wall, and the inward sign.
struct WallFrame {
  int normal_axis, along_axis;
  double plane, inward;
};
WallFrame wall_frame(int wall, const Vec3d& hi) {
  switch (wall) {
    case 0: return {0, 1, 0.0, 1.0};
    case 1: return {0, 1, hi.x(), -1.0};
    case 2: return {1, 0, 0.0, 1.0};
    default: return {1, 0, hi.y(), -1.0};
  }
}

// A window candidate on a wall: the rectangle [a0, a1] along the wall x [z0, z1], its edges on the
// wall quad's grid lines, and the wall's faces.
struct OpeningCandidate {
  int wall = -1;
  double a0 = 0, a1 = 0, z0 = 0, z1 = 0;
  std::vector<size_t> wall_faces;
};

// One seeded try at a window where no furniture stands in front of it; false when this try's
// rectangle does not fit or is blocked.
bool try_opening(Rng& rng, const SensorWorld& w, const WindowShape& shape, OpeningCandidate* out) {
  const SynthScene& s = w.statics;
  const Vec3d hi = s.room_hi;
  const int wall = static_cast<int>(rng.uniform_int(4));
  const WallFrame wf = wall_frame(wall, hi);
  const double len = hi[wf.along_axis];
  const double width = rng.uniform(shape.width_lo, shape.width_hi);
  const double height = rng.uniform(shape.height_lo, shape.height_hi);
  const double bottom = rng.uniform(shape.bottom_lo, shape.bottom_hi);
  if (len < width + 0.8 || bottom + height > hi.z() - 0.3) return false;
  const double centre = rng.uniform(width / 2 + 0.4, len - width / 2 - 0.4);
  // The wall's faces and its grid lines (vertex coordinates along the wall and in z).
  std::vector<size_t> wall_faces;
  std::vector<float> along, up;
  for (size_t f = 0; f < s.mesh.faces.size(); ++f) {
    const auto& t = s.mesh.faces[f];
    bool on = true;
    for (int k = 0; k < 3; ++k) on = on && std::abs(s.mesh.vertices[t[k]][wf.normal_axis] - wf.plane) < 1e-5;
    if (!on || w.material_surface[s.face_material[f]] != Surface::kPlain) continue;
    wall_faces.push_back(f);
    for (int k = 0; k < 3; ++k) {
      along.push_back(s.mesh.vertices[t[k]][wf.along_axis]);
      up.push_back(s.mesh.vertices[t[k]].z());
    }
  }
  auto snap = [](std::vector<float> v, double lo, double hi_v, double* out_lo, double* out_hi) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end(), [](float a, float b) { return std::abs(a - b) < 1e-5f; }), v.end());
    auto a = std::upper_bound(v.begin(), v.end(), static_cast<float>(lo));
    auto b = std::lower_bound(v.begin(), v.end(), static_cast<float>(hi_v));
    if (a == v.begin() || b == v.end()) return false;
    *out_lo = *(a - 1);
    *out_hi = *b;
    return true;
  };
  double a0, a1, z0, z1;
  if (!snap(along, centre - width / 2, centre + width / 2, &a0, &a1) || !snap(up, bottom, bottom + height, &z0, &z1))
    return false;
  // Nothing but the wall itself within kOpeningFreeDepth in front of the window (5 cm margin).
  std::vector<uint8_t> is_wall_face(s.mesh.faces.size(), 0);
  for (size_t f : wall_faces) is_wall_face[f] = 1;
  for (size_t f = 0; f < s.mesh.faces.size(); ++f) {
    if (is_wall_face[f]) continue;
    for (int32_t v : s.mesh.faces[f]) {
      const Vec3f& p = s.mesh.vertices[v];
      const double depth = (p[wf.normal_axis] - wf.plane) * wf.inward;
      if (depth > 1e-4 && depth < kOpeningFreeDepth && p[wf.along_axis] > a0 - 0.05 && p[wf.along_axis] < a1 + 0.05 &&
          p.z() > z0 - 0.05 && p.z() < z1 + 0.05)
        return false;
    }
  }
  *out = {wall, a0, a1, z0, z1, std::move(wall_faces)};
  return true;
}

// How well the camera path sees a window candidate: over all frames, the number of its 5 probe
// points (centre and four points halfway to the corners) that project into the image in front of
// the camera with nothing of the uncut scene in between; and the frames that see at least one.
std::pair<int, int> opening_visibility(const OpeningCandidate& c, const RayCaster& uncut, const SynthScene& s,
                                       const std::vector<SE3d>& poses, const PinholeCamera& cam) {
  const WallFrame wf = wall_frame(c.wall, s.room_hi);
  std::vector<Vec3d> probes;
  for (const auto& [fa, fz] : {std::pair{0.5, 0.5}, {0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}, {0.75, 0.75}}) {
    Vec3d p = Vec3d::Zero();
    p[wf.normal_axis] = wf.plane;
    p[wf.along_axis] = c.a0 + fa * (c.a1 - c.a0);
    p.z() = c.z0 + fz * (c.z1 - c.z0);
    probes.push_back(p);
  }
  std::vector<Ray> rays;
  std::vector<int> frame_of;
  std::vector<double> dist;
  for (size_t k = 0; k < poses.size(); ++k)
    for (const Vec3d& p : probes) {
      const Vec3d q = poses[k].inverse() * p;
      if (q.z() < 0.1) continue;
      const double u = cam.fx * q.x() / q.z() + cam.cx, v = cam.fy * q.y() / q.z() + cam.cy;
      if (u < 0 || v < 0 || u > cam.width - 1 || v > cam.height - 1) continue;
      Ray r;
      r.origin = poses[k].translation().cast<float>();
      r.direction = (p - poses[k].translation()).normalized().cast<float>();
      rays.push_back(r);
      frame_of.push_back(static_cast<int>(k));
      dist.push_back((p - poses[k].translation()).norm());
    }
  std::vector<RayHit> hits(rays.size());
  uncut.cast(rays.data(), rays.size(), hits.data());
  int points = 0, frames = 0, last = -1;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (!hits[i].hit() || hits[i].distance < dist[i] - 0.05) continue;  // something stands in front
    ++points;
    if (frame_of[i] != last) ++frames;
    last = frame_of[i];
  }
  return {points, frames};
}

// The best window candidate found so far and how well the camera path sees it (points < 0:
// none found yet).
struct OpeningChoice {
  OpeningCandidate candidate;
  int points = -1, frames = 0;
};

// Among the first kOpeningCandidates seeded candidates of `shape` (more, up to 300 tries, while
// none is seen at all), the one the camera path sees best, into `best` when it is seen better.
void search_opening(Rng rng, const SensorWorld& w, const WindowShape& shape, const RayCaster& uncut,
                    const std::vector<SE3d>& poses, const PinholeCamera& cam, OpeningChoice* best) {
  int candidates = 0;
  for (int attempt = 0; attempt < 300 && (candidates < kOpeningCandidates || best->points <= 0); ++attempt) {
    OpeningCandidate c;
    if (!try_opening(rng, w, shape, &c)) continue;
    ++candidates;
    const auto [points, frames] = opening_visibility(c, uncut, w.statics, poses, cam);
    if (points > best->points) *best = {std::move(c), points, frames};
  }
}

// Cuts a window into a wall where no furniture stands in front of it, the candidate the camera
// path sees best (a window nobody looks at exercises nothing): sill windows first, high windows
// when no sill window is seen; its edges lie on the wall quad's grid lines, so whole faces go.
// Returns false when no spot was found.
bool cut_opening(Rng rng, const std::vector<SE3d>& poses, const PinholeCamera& cam, SensorWorld* w) {
  SynthScene& s = w->statics;
  const RayCaster uncut(s.mesh);
  OpeningChoice choice;
  search_opening(rng, *w, kSillWindow, uncut, poses, cam, &choice);
  if (choice.points <= 0) search_opening(rng.fork(0), *w, kHighWindow, uncut, poses, cam, &choice);
  if (choice.points < 0) return false;
  w->opening.frames_in_view = choice.frames;
  const OpeningCandidate& best = choice.candidate;
  const WallFrame wf = wall_frame(best.wall, s.room_hi);
  std::vector<bool> keep(s.mesh.faces.size(), true);
  for (size_t f : best.wall_faces) {
    const auto& t = s.mesh.faces[f];
    const Vec3f c = (s.mesh.vertices[t[0]] + s.mesh.vertices[t[1]] + s.mesh.vertices[t[2]]) / 3.0f;
    if (c[wf.along_axis] > best.a0 && c[wf.along_axis] < best.a1 && c.z() > best.z0 && c.z() < best.z1) keep[f] = false;
  }
  std::vector<uint16_t> material;
  for (size_t f = 0; f < keep.size(); ++f)
    if (keep[f]) material.push_back(s.face_material[f]);
  s.mesh = s.mesh.filter_faces(keep);
  s.face_material = std::move(material);
  w->opening.wall = best.wall;
  w->opening.lo = w->opening.hi = Vec3d::Zero();
  w->opening.lo[wf.normal_axis] = w->opening.hi[wf.normal_axis] = wf.plane;
  w->opening.lo[wf.along_axis] = best.a0;
  w->opening.hi[wf.along_axis] = best.a1;
  w->opening.lo.z() = best.z0;
  w->opening.hi.z() = best.z1;
  return true;
}

// The far backdrop: a coarse box 8 m outside the room (inward faces) with a large-scale texture;
// its colour comes from the procedural texture at the hit, so the coarse mesh does not show.
void add_backdrop(Rng rng, SensorWorld* w) {
  SynthScene& s = w->statics;
  MeshBuilder b(4.0);
  Material m;
  m.pattern = Pattern::kNoise;
  m.color_a = Vec3f(0.55f, 0.72f, 0.92f);
  m.color_b = Vec3f(0.22f, 0.42f, 0.18f);
  m.scale_m = 0.6f;
  m.seed = static_cast<uint32_t>(rng.next_u64());
  const uint16_t id = b.add_material(m);
  SE3d centre = SE3d::Identity();
  centre.translation() = Vec3d(s.room_hi.x() / 2, s.room_hi.y() / 2, s.room_hi.z() / 2);
  b.add_box(centre, Vec3d(s.room_hi.x() / 2 + 8.0, s.room_hi.y() / 2 + 8.0, s.room_hi.z() / 2 + 6.0), id, /*inward=*/true);
  const uint16_t base = static_cast<uint16_t>(s.materials.size());
  s.materials.push_back(m);
  w->material_surface.push_back(Surface::kBackdrop);
  s.mesh.append(b.mesh());
  for (uint16_t fm : b.face_material()) s.face_material.push_back(static_cast<uint16_t>(base + fm));
}

// Places the walking cylinder: among seeded straight walks inside the room that keep clear of the
// camera in every frame of the walk, the one whose mid-height point the camera sees most often.
Status place_mover(const std::vector<SE3d>& poses, const PinholeCamera& cam, const SensorOptions& o, double fps,
                   Rng rng, SensorWorld* w) {
  const int n = static_cast<int>(poses.size());
  Mover mv;
  mv.frame_begin = std::clamp(static_cast<int>(std::lround(o.mover_start * n)), 0, n - 2);
  mv.frame_end = std::min(n, mv.frame_begin + std::max(2, static_cast<int>(std::lround(o.mover_duration * n))));
  const double walk = o.mover_speed_mps * (mv.frame_end - 1 - mv.frame_begin) / fps;
  const Vec3d hi = w->statics.room_hi;
  const double margin = mv.radius_m + 0.15;
  int best = -1;
  for (int attempt = 0; attempt < 400; ++attempt) {
    const Vec3d a(rng.uniform(margin, hi.x() - margin), rng.uniform(margin, hi.y() - margin), 0.0);
    const double ang = rng.uniform(0, 2 * kPi);
    const Vec3d b = a + walk * Vec3d(std::cos(ang), std::sin(ang), 0.0);
    if (b.x() < margin || b.y() < margin || b.x() > hi.x() - margin || b.y() > hi.y() - margin) continue;
    bool clear = true;
    int seen = 0;
    for (int k = mv.frame_begin; k < mv.frame_end && clear; ++k) {
      const double t = mv.frame_end - 1 > mv.frame_begin ? static_cast<double>(k - mv.frame_begin) / (mv.frame_end - 1 - mv.frame_begin) : 0.0;
      const Vec3d p = a + t * (b - a);
      const Vec3d c = poses[k].translation();
      clear = std::hypot(c.x() - p.x(), c.y() - p.y()) - mv.radius_m >= kMoverCameraClearance;
      const Vec3d q = poses[k].linear().transpose() * (p + Vec3d(0, 0, mv.height_m / 2) - c);
      if (q.z() > 0.3) {
        const double u = cam.fx * q.x() / q.z() + cam.cx, v = cam.fy * q.y() / q.z() + cam.cy;
        seen += u >= 0 && v >= 0 && u <= cam.width - 1 && v <= cam.height - 1;
      }
    }
    if (clear && seen > best) {
      best = seen;
      mv.start = a;
      mv.end = b;
      mv.frames_in_view = seen;
    }
  }
  if (best < 0)
    return Status::Error("sensor: no walk for the moving object keeps " + std::to_string(kMoverCameraClearance) +
                         " m from the camera (try a shorter mover_duration or no mover)");
  MeshBuilder mb(0.05);
  Material m;
  m.pattern = Pattern::kStripes;
  m.color_a = Vec3f(0.75f, 0.25f, 0.2f);
  m.color_b = Vec3f(0.15f, 0.2f, 0.45f);
  m.scale_m = 0.12f;
  m.seed = static_cast<uint32_t>(rng.next_u64());
  const uint16_t id = mb.add_material(m);
  // The base 1 mm above the floor: the bottom cap never coincides with the floor's faces.
  mb.add_cylinder(Vec3d(0, 0, 0.001), Vec3d(0, 0, mv.height_m), mv.radius_m, id);
  w->mover_scene.name = "mover";
  w->mover_scene.mesh = mb.mesh();
  w->mover_scene.face_material = mb.face_material();
  w->mover_scene.materials = mb.materials();
  w->mover_caster = std::make_shared<const RayCaster>(w->mover_scene.mesh);
  w->mover = mv;
  w->has_mover = true;
  return Status::Ok();
}

// A smooth seeded curve with f(0) = 0 and |f| <= 1: two sinusoids of periods 150-450 frames.
struct Drift {
  double period[2], phase[2];
  explicit Drift(Rng& rng) {
    for (int i = 0; i < 2; ++i) {
      period[i] = rng.uniform(150, 450);
      phase[i] = rng.uniform(0, 2 * kPi);
    }
  }
  double operator()(double t) const {
    const double w[2] = {0.6, 0.4};
    double f = 0;
    for (int i = 0; i < 2; ++i) f += w[i] * (std::sin(2 * kPi * t / period[i] + phase[i]) - std::sin(phase[i]));
    return 0.5 * f;
  }
};
// Whether two valid depths lie across an edge: the farther exceeds the nearer by edge_jump of it.
bool across_edge(float near, float far, const SensorOptions& o) { return far - near > o.edge_jump * near; }

// What the sensor cannot measure: no IR return (dark), a mirror-like return (glossy), a surface
// out of range (the backdrop always), too oblique an incidence.
DepthImage unmeasured_removed(const SensorView& view, const SensorOptions& o) {
  DepthImage z = view.rgbd.depth_m;
  const float cos_min = static_cast<float>(std::cos(o.max_incidence_deg * kPi / 180.0));
  for (size_t i = 0; i < z.data.size(); ++i) {
    const auto s = static_cast<Surface>(view.surface.data[i]);
    const bool lost = s == Surface::kNone || s == Surface::kDark || s == Surface::kGlossy || s == Surface::kBackdrop ||
                      z.data[i] > o.max_range_m || view.cos_incidence.data[i] < cos_min;
    if (lost) z.data[i] = 0.0f;
  }
  return z;
}

// Edges shifted: each valid pixel with a nearer valid surface within the window takes its depth
// (dilation), or a valid pixel with a farther one loses its depth (erosion).
DepthImage edges_shifted(const DepthImage& z, const SensorOptions& o) {
  const int w = z.width, h = z.height, r = std::abs(o.edge_shift_px);
  DepthImage out = z;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float zp = z.at(x, y);
      if (!(zp > 0)) continue;
      float zmin = zp, zmax = zp;
      for (int yy = std::max(0, y - r); yy <= std::min(h - 1, y + r); ++yy)
        for (int xx = std::max(0, x - r); xx <= std::min(w - 1, x + r); ++xx) {
          const float q = z.at(xx, yy);
          if (!(q > 0)) continue;
          zmin = std::min(zmin, q);
          zmax = std::max(zmax, q);
        }
      if (o.edge_shift_px > 0 && across_edge(zmin, zp, o)) out.at(x, y) = zmin;
      if (o.edge_shift_px < 0 && across_edge(zp, zmax, o)) out.at(x, y) = 0.0f;
    }
  return out;
}

// Flying pixels: a valid pixel with a 4-neighbour across an edge mixes the two depths (with the
// neighbour of the largest jump), with probability flying_prob; draws in raster order.
DepthImage with_flying_pixels(const DepthImage& z, const SensorOptions& o, Rng* rng) {
  const int w = z.width, h = z.height;
  const int nx[4] = {1, -1, 0, 0}, ny[4] = {0, 0, 1, -1};
  DepthImage out = z;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float zp = z.at(x, y);
      if (!(zp > 0)) continue;
      float other = 0, best = 0;
      for (int k = 0; k < 4; ++k) {
        const int xx = x + nx[k], yy = y + ny[k];
        if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
        const float q = z.at(xx, yy);
        if (!(q > 0) || !across_edge(std::min(zp, q), std::max(zp, q), o)) continue;
        if (std::abs(q - zp) > best) {
          best = std::abs(q - zp);
          other = q;
        }
      }
      if (!(other > 0)) continue;
      if (rng->uniform() >= o.flying_prob) continue;
      const double t = rng->uniform(0.15, 0.85);
      out.at(x, y) = static_cast<float>(zp + t * (other - zp));
    }
  return out;
}
}  // namespace

const char* surface_name(Surface s) {
  switch (s) {
    case Surface::kNone: return "none";
    case Surface::kPlain: return "plain";
    case Surface::kDark: return "dark";
    case Surface::kGlossy: return "glossy";
    case Surface::kBackdrop: return "backdrop";
    case Surface::kMover: return "mover";
  }
  return "?";
}

Status SensorOptions::Check() const {
  if (!(dark_fraction >= 0 && dark_fraction <= 0.5)) return Status::Error("dark_fraction must be in [0, 0.5]");
  if (!(glossy_fraction >= 0 && glossy_fraction <= 0.5)) return Status::Error("glossy_fraction must be in [0, 0.5]");
  if (!(max_range_m > 0.1 && max_range_m <= 20)) return Status::Error("max_range_m must be in (0.1, 20] m");
  if (!(max_incidence_deg > 0 && max_incidence_deg <= 90)) return Status::Error("max_incidence_deg must be in (0, 90]");
  if (edge_shift_px < -5 || edge_shift_px > 5) return Status::Error("edge_shift_px must be in [-5, 5]");
  if (!(edge_jump > 0 && edge_jump <= 1)) return Status::Error("edge_jump must be in (0, 1]");
  if (!(flying_prob >= 0 && flying_prob <= 1)) return Status::Error("flying_prob must be in [0, 1]");
  if (!(mover_start >= 0 && mover_start < 1)) return Status::Error("mover_start must be in [0, 1)");
  if (!(mover_duration > 0 && mover_duration <= 1)) return Status::Error("mover_duration must be in (0, 1]");
  if (!(mover_speed_mps >= 0 && mover_speed_mps <= 3)) return Status::Error("mover_speed_mps must be in [0, 3] m/s");
  if (!(exposure_drift >= 0 && exposure_drift <= 1)) return Status::Error("exposure_drift must be in [0, 1]");
  if (!(wb_drift >= 0 && wb_drift <= 1)) return Status::Error("wb_drift must be in [0, 1]");
  if (!(color_offset_ms >= 0 && color_offset_ms <= 100)) return Status::Error("color_offset_ms must be in [0, 100]");
  return Status::Ok();
}

TriangleMesh SensorWorld::gt_mesh() const {
  std::vector<bool> keep(statics.mesh.faces.size(), false);
  std::fill(keep.begin(), keep.begin() + static_cast<std::ptrdiff_t>(gt_faces), true);
  return statics.mesh.filter_faces(keep);
}

SE3d SensorWorld::world_from_mover(double s) const {
  const int span = mover.frame_end - 1 - mover.frame_begin;
  const double t = span > 0 ? std::clamp((s - mover.frame_begin) / span, 0.0, 1.0) : 0.0;
  SE3d p = SE3d::Identity();
  p.translation() = mover.start + t * (mover.end - mover.start);
  return p;
}

Result<SensorWorld> make_sensor_world(const SynthScene& scene, const std::vector<SE3d>& world_from_cam,
                                      const PinholeCamera& cam, const SensorOptions& options, uint64_t seed,
                                      double fps) {
  const std::string bad = options.Check().message();
  if (!bad.empty()) return Status::Error("sensor options: " + bad);
  if (world_from_cam.size() < 2) return Status::Error("sensor: the path needs at least 2 poses");
  const Rng rng(seed ^ kSensorWorldStream);
  SensorWorld w;
  w.options = options;
  w.statics = scene;
  w.material_surface.assign(scene.materials.size(), Surface::kPlain);
  assign_materials(options, rng.fork(0), &w);
  if (options.opening) {
    w.has_opening = cut_opening(rng.fork(1), world_from_cam, cam, &w);
    if (!w.has_opening) return Status::Error("sensor: no free stretch of wall for the opening");
  }
  w.gt_faces = w.statics.mesh.faces.size();
  if (w.has_opening) add_backdrop(rng.fork(2), &w);
  w.caster = std::make_shared<const RayCaster>(w.statics.mesh);
  if (options.mover) {
    Status s = place_mover(world_from_cam, cam, options, fps, rng.fork(3), &w);
    if (!s) return s;
  }
  Rng drift_rng = rng.fork(4);
  const Drift exposure(drift_rng), red(drift_rng), blue(drift_rng);
  for (size_t k = 0; k < world_from_cam.size(); ++k) {
    const double t = static_cast<double>(k);
    const double e = options.exposure_drift * exposure(t);
    w.gains.emplace_back(static_cast<float>(std::exp(e + options.wb_drift * red(t))), static_cast<float>(std::exp(e)),
                         static_cast<float>(std::exp(e + options.wb_drift * blue(t))));
  }
  w.color_offset_frames = options.color_offset_ms * 1e-3 * fps;
  return w;
}

SE3d pose_at_time(const std::vector<SE3d>& poses, double s) {
  const int n = static_cast<int>(poses.size());
  const int i = std::clamp(static_cast<int>(std::floor(s)), 0, n - 2);
  const double a = s - i;
  if (a == 0.0) return poses[i];
  return poses[i] * se3_exp(a * se3_log(inverse(poses[i]) * poses[i + 1]));
}

SensorView render_sensor_view(const SensorWorld& w, const PinholeCamera& cam, const SE3d& world_from_cam,
                              double mover_time, bool classify) {
  SensorView v;
  Image<int32_t> prim;
  v.rgbd = render_rgbd(w.statics, *w.caster, cam, world_from_cam, classify ? &prim : nullptr);
  const size_t n = v.rgbd.depth_m.pixel_count();
  if (classify) {
    v.surface = Image<uint8_t>(cam.width, cam.height, 1, static_cast<uint8_t>(Surface::kNone));
    v.cos_incidence = ImageF(cam.width, cam.height, 1, 0.0f);
  }
  const Mat3d r_wc = world_from_cam.linear();
  auto ray_dir = [&](size_t i) {
    return Vec3d(r_wc * cam.pixel_center_ray(static_cast<int>(i % cam.width), static_cast<int>(i / cam.width))).normalized();
  };
  for (size_t i = 0; classify && i < n; ++i) {
    const int32_t f = prim.data[i];
    if (f < 0) continue;
    v.surface.data[i] = static_cast<uint8_t>(w.material_surface[w.statics.face_material[f]]);
    v.cos_incidence.data[i] = static_cast<float>(std::abs(face_normal(w.statics.mesh, f).cast<double>().dot(ray_dir(i))));
  }
  if (mover_time < 0 || !w.has_mover) return v;
  const SE3d world_from_mover = w.world_from_mover(mover_time);
  Image<int32_t> mprim;
  const RgbdImage m = render_rgbd(w.mover_scene, *w.mover_caster, cam, inverse(world_from_mover) * world_from_cam, &mprim);
  for (size_t i = 0; i < n; ++i) {
    const int32_t f = mprim.data[i];
    const float zs = v.rgbd.depth_m.data[i];
    if (f < 0 || (zs > 0 && zs <= m.depth_m.data[i])) continue;
    v.rgbd.depth_m.data[i] = m.depth_m.data[i];
    for (int c = 0; c < 3; ++c) v.rgbd.color.data[3 * i + c] = m.color.data[3 * i + c];
    if (!classify) continue;
    v.surface.data[i] = static_cast<uint8_t>(Surface::kMover);
    const Vec3d n_world = world_from_mover.linear() * face_normal(w.mover_scene.mesh, f).cast<double>();
    v.cos_incidence.data[i] = static_cast<float>(std::abs(n_world.dot(ray_dir(i))));
  }
  return v;
}

DepthImage sensor_depth(const SensorView& view, const SensorOptions& o, Rng* rng) {
  DepthImage z = unmeasured_removed(view, o);
  if (o.edge_shift_px != 0) z = edges_shifted(z, o);
  if (o.flying_prob > 0) z = with_flying_pixels(z, o, rng);
  return z;
}

void apply_gain(ImageF* color, const Vec3f& gain) {
  for (size_t i = 0; i < color->data.size(); ++i)
    color->data[i] = std::clamp(color->data[i] * gain[static_cast<int>(i % 3)], 0.0f, 1.0f);
}

}  // namespace unislam::synth
