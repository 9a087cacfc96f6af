// The built-in procedural scenes (see scene.h): a room box with inward normals, furniture placed
// by seeded rejection sampling (tall pieces against the walls, low pieces anywhere), and per-object
// procedural materials. Layouts are random, hence not symmetric, which keeps tracking well posed.
#include "datasets/synth/scene.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "core/rng.h"
#include "datasets/synth/mesh_builder.h"

namespace unislam::synth {
namespace {
constexpr double kPi = 3.14159265358979323846;

Vec3f hsv(double h, double s, double v) {
  h = h - std::floor(h);
  const double c = v * s, x = c * (1 - std::abs(std::fmod(h * 6.0, 2.0) - 1)), m = v - c;
  double r = 0, g = 0, b = 0;
  const int k = static_cast<int>(h * 6.0) % 6;
  if (k == 0) { r = c; g = x; } else if (k == 1) { r = x; g = c; } else if (k == 2) { g = c; b = x; }
  else if (k == 3) { g = x; b = c; } else if (k == 4) { r = x; b = c; } else { r = c; b = x; }
  return Vec3f(static_cast<float>(r + m), static_cast<float>(g + m), static_cast<float>(b + m));
}

Vec3f random_axis(Rng& rng) {
  const double z = rng.uniform(-1, 1), phi = rng.uniform(0, 2 * kPi), s = std::sqrt(1 - z * z);
  return Vec3f(static_cast<float>(s * std::cos(phi)), static_cast<float>(s * std::sin(phi)), static_cast<float>(z));
}

enum class Palette { kWood, kFabric, kMetal, kPaint, kPlastic, kFloor, kCeiling };

// A fresh material: each object gets its own pattern origin, seed, colours and scale.
Material random_material(Rng& rng, Palette p) {
  Material m;
  m.seed = static_cast<uint32_t>(rng.next_u64());
  m.origin = Vec3f(static_cast<float>(rng.uniform(-5, 5)), static_cast<float>(rng.uniform(-5, 5)),
                   static_cast<float>(rng.uniform(-5, 5)));
  m.axis = random_axis(rng);
  switch (p) {
    case Palette::kWood: {
      m.pattern = Pattern::kWood;
      const double h = rng.uniform(0.05, 0.11);
      m.color_a = hsv(h, rng.uniform(0.45, 0.7), rng.uniform(0.6, 0.85));
      m.color_b = hsv(h, rng.uniform(0.6, 0.85), rng.uniform(0.25, 0.45));
      m.scale_m = static_cast<float>(rng.uniform(0.012, 0.03));
      // Grain runs roughly horizontally, as in planks and table tops.
      m.axis = Vec3f(static_cast<float>(rng.uniform(-1, 1)), static_cast<float>(rng.uniform(-1, 1)),
                     static_cast<float>(rng.uniform(-0.2, 0.2))).normalized();
      break;
    }
    case Palette::kFabric: {
      m.pattern = rng.uniform() < 0.5 ? Pattern::kNoise : Pattern::kStripes;
      const double h = rng.uniform();
      m.color_a = hsv(h, rng.uniform(0.3, 0.7), rng.uniform(0.55, 0.9));
      m.color_b = hsv(h + rng.uniform(-0.1, 0.1), rng.uniform(0.4, 0.8), rng.uniform(0.2, 0.45));
      m.scale_m = static_cast<float>(rng.uniform(0.03, 0.08));
      break;
    }
    case Palette::kMetal: {
      m.pattern = Pattern::kNoise;
      const double v = rng.uniform(0.35, 0.8);
      m.color_a = hsv(rng.uniform(), 0.08, v);
      m.color_b = hsv(rng.uniform(), 0.1, v * 0.55);
      m.scale_m = static_cast<float>(rng.uniform(0.01, 0.03));
      break;
    }
    case Palette::kPaint: {
      const double r = rng.uniform();
      m.pattern = r < 0.6 ? Pattern::kNoise : (r < 0.8 ? Pattern::kStripes : Pattern::kChecker);
      const double h = rng.uniform();
      m.color_a = hsv(h, rng.uniform(0.15, 0.45), rng.uniform(0.7, 0.95));
      m.color_b = hsv(h + rng.uniform(0.1, 0.4), rng.uniform(0.3, 0.7), rng.uniform(0.3, 0.6));
      m.scale_m = static_cast<float>(m.pattern == Pattern::kNoise ? rng.uniform(0.08, 0.2) : rng.uniform(0.08, 0.15));
      if (m.pattern == Pattern::kStripes) m.axis = Vec3f(0, 0, 1);  // wallpaper bands
      break;
    }
    case Palette::kPlastic: {
      m.pattern = rng.uniform() < 0.5 ? Pattern::kChecker : Pattern::kStripes;
      const double h = rng.uniform();
      m.color_a = hsv(h, rng.uniform(0.6, 0.95), rng.uniform(0.7, 0.95));
      m.color_b = hsv(h + 0.5, rng.uniform(0.5, 0.9), rng.uniform(0.3, 0.7));
      m.scale_m = static_cast<float>(rng.uniform(0.02, 0.05));
      break;
    }
    case Palette::kFloor: {
      m.pattern = rng.uniform() < 0.5 ? Pattern::kChecker : Pattern::kWood;
      const double h = rng.uniform(0.02, 0.14);
      m.color_a = hsv(h, rng.uniform(0.2, 0.6), rng.uniform(0.6, 0.9));
      m.color_b = hsv(h + rng.uniform(-0.05, 0.05), rng.uniform(0.3, 0.7), rng.uniform(0.2, 0.45));
      m.scale_m = static_cast<float>(m.pattern == Pattern::kChecker ? rng.uniform(0.2, 0.35) : rng.uniform(0.03, 0.06));
      if (m.pattern == Pattern::kWood) m.axis = Vec3f(1, 0, 0);
      break;
    }
    case Palette::kCeiling: {
      m.pattern = Pattern::kNoise;
      m.color_a = hsv(rng.uniform(), 0.05, 0.95);
      m.color_b = hsv(rng.uniform(), 0.15, 0.6);
      m.scale_m = static_cast<float>(rng.uniform(0.15, 0.3));
      break;
    }
  }
  return m;
}

SE3d translate(double x, double y, double z) {
  SE3d t = SE3d::Identity();
  t.translation() = Vec3d(x, y, z);
  return t;
}

SE3d floor_pose(double x, double y, double yaw) {
  SE3d p = SE3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, Vec3d::UnitZ()).toRotationMatrix();
  p.translation() = Vec3d(x, y, 0);
  return p;
}

// Scene assembly: the builder plus the room, the footprints already taken and the thin parts.
class Assembler {
 public:
  Assembler(const SceneOptions& opt, Rng rng) : b_(opt.max_edge_m), rng_(rng) {}

  Rng& rng() { return rng_; }
  MeshBuilder& builder() { return b_; }
  uint16_t material(Palette p) { return b_.add_material(random_material(rng_, p)); }

  void room(double lx, double ly, double h) {
    lx_ = lx;
    ly_ = ly;
    h_ = h;
    const uint16_t floor = material(Palette::kFloor), ceil = material(Palette::kCeiling);
    b_.add_quad(Vec3d(0, 0, 0), Vec3d(lx, 0, 0), Vec3d(0, ly, 0), floor);
    b_.add_quad(Vec3d(0, 0, h), Vec3d(0, ly, 0), Vec3d(lx, 0, 0), ceil);
    b_.add_quad(Vec3d(0, 0, 0), Vec3d(0, ly, 0), Vec3d(0, 0, h), material(Palette::kPaint));
    b_.add_quad(Vec3d(lx, 0, 0), Vec3d(0, 0, h), Vec3d(0, ly, 0), material(Palette::kPaint));
    b_.add_quad(Vec3d(0, 0, 0), Vec3d(0, 0, h), Vec3d(lx, 0, 0), material(Palette::kPaint));
    b_.add_quad(Vec3d(0, ly, 0), Vec3d(lx, 0, 0), Vec3d(0, 0, h), material(Palette::kPaint));
  }

  // Free region for the camera: tall pieces stand within ~0.5 m of the walls.
  Vec3d center() const { return Vec3d(lx_ / 2, ly_ / 2, 0); }
  Eigen::Vector2d free_half() const { return Eigen::Vector2d(std::max(0.15, lx_ / 2 - 1.2), std::max(0.15, ly_ / 2 - 1.2)); }

  // A pose against a random wall with the piece's local +y facing into the room; `depth` is the
  // piece's extent along local y. Returns false when no free spot was found.
  bool place_at_wall(double width, double depth, SE3d* pose) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      const int wall = static_cast<int>(rng_.uniform_int(4));
      const double along_len = (wall % 2 == 0) ? lx_ : ly_;
      if (along_len < width + 0.2) continue;
      const double s = rng_.uniform(width / 2 + 0.05, along_len - width / 2 - 0.05);
      const double off = depth / 2 + 0.01;
      double x = 0, y = 0, yaw = 0;
      switch (wall) {
        case 0: x = s; y = off; yaw = 0; break;
        case 1: x = lx_ - off; y = s; yaw = kPi / 2; break;
        case 2: x = lx_ - s; y = ly_ - off; yaw = kPi; break;
        default: x = off; y = ly_ - s; yaw = -kPi / 2; break;
      }
      if (take(x, y, 0.5 * std::hypot(width, depth))) {
        *pose = floor_pose(x, y, yaw);
        wall_spans_.push_back({wall, s - width / 2, s + width / 2});
        return true;
      }
    }
    return false;
  }

  // A pose anywhere on the floor (random yaw) for a piece of footprint radius `radius`.
  bool place_free(double radius, SE3d* pose) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      const double x = rng_.uniform(radius + 0.05, lx_ - radius - 0.05);
      const double y = rng_.uniform(radius + 0.05, ly_ - radius - 0.05);
      if (x > lx_ - radius - 0.05 || y > ly_ - radius - 0.05) continue;
      if (take(x, y, radius)) {
        *pose = floor_pose(x, y, rng_.uniform(0, 2 * kPi));
        return true;
      }
    }
    return false;
  }

  // Cylinder recorded as a thin part (radius <= 2 cm by construction of the callers).
  void thin_cylinder(const std::string& name, const Vec3d& a, const Vec3d& b, double r, uint16_t mat) {
    b_.add_cylinder(a, b, r, mat);
    parts_.push_back({name, a, b, r});
  }

  // --- furniture, in the piece's local frame (z up, floor at 0) mapped by `pose` ---
  // Returns the world height of the top surface and its local half extents.
  double table(const SE3d& pose, double w, double d, double h, double leg_r, const std::string& name) {
    const uint16_t top = material(Palette::kWood), legs = material(rng_.uniform() < 0.5 ? Palette::kMetal : Palette::kWood);
    const double t = 0.03;
    b_.add_box(pose * translate(0, 0, h - t / 2), Vec3d(w / 2, d / 2, t / 2), top);
    const double ix = w / 2 - 0.06, iy = d / 2 - 0.06;
    int k = 0;
    for (double sx : {-1.0, 1.0})
      for (double sy : {-1.0, 1.0})
        thin_cylinder(name + "_leg" + std::to_string(k++), pose * Vec3d(sx * ix, sy * iy, 0),
                      pose * Vec3d(sx * ix, sy * iy, h - t), leg_r, legs);
    return h;
  }

  void chair(const SE3d& pose, bool spindles, const std::string& name) {
    const uint16_t seat = material(rng_.uniform() < 0.5 ? Palette::kWood : Palette::kFabric);
    const uint16_t frame = material(rng_.uniform() < 0.5 ? Palette::kMetal : Palette::kWood);
    const double s = rng_.uniform(0.4, 0.46), hs = rng_.uniform(0.43, 0.47), hb = hs + rng_.uniform(0.4, 0.48);
    const double leg_r = rng_.uniform(0.009, 0.014), t = 0.03, in = 0.03;
    b_.add_box(pose * translate(0, 0, hs - t / 2), Vec3d(s / 2, s / 2, t / 2), seat);
    // Local +y is the front; the backrest stands at -y.
    const double x = s / 2 - in, y = s / 2 - in;
    thin_cylinder(name + "_leg_fl", pose * Vec3d(-x, y, 0), pose * Vec3d(-x, y, hs - t), leg_r, frame);
    thin_cylinder(name + "_leg_fr", pose * Vec3d(x, y, 0), pose * Vec3d(x, y, hs - t), leg_r, frame);
    // Rear legs continue above the seat as the backrest posts (two pieces: no part runs inside
    // the seat, so each thin part is free-standing along its whole axis).
    thin_cylinder(name + "_leg_rl", pose * Vec3d(-x, -y, 0), pose * Vec3d(-x, -y, hs - t), leg_r, frame);
    thin_cylinder(name + "_leg_rr", pose * Vec3d(x, -y, 0), pose * Vec3d(x, -y, hs - t), leg_r, frame);
    thin_cylinder(name + "_post_l", pose * Vec3d(-x, -y, hs), pose * Vec3d(-x, -y, hb), leg_r, frame);
    thin_cylinder(name + "_post_r", pose * Vec3d(x, -y, hs), pose * Vec3d(x, -y, hb), leg_r, frame);
    // Thin backrest panel near the top of the posts (1.5 cm thick).
    const double ph = 0.1;
    b_.add_box(pose * translate(0, -y, hb - ph / 2 - 0.01), Vec3d(x - leg_r, 0.0075, ph / 2), seat);
    if (spindles) {
      const int n = 3 + static_cast<int>(rng_.uniform_int(3));
      for (int i = 0; i < n; ++i) {
        const double xi = -x + 2 * x * (i + 1) / (n + 1);
        thin_cylinder(name + "_spindle" + std::to_string(i), pose * Vec3d(xi, -y, hs),
                      pose * Vec3d(xi, -y, hb - ph - 0.01), 0.005, frame);
      }
    }
  }

  void shelf(const SE3d& pose, double w, double d, double h, int boards) {
    const uint16_t wood = material(Palette::kWood), back = material(Palette::kPaint);
    const double t = 0.02;
    b_.add_box(pose * translate(-w / 2 + t / 2, 0, h / 2), Vec3d(t / 2, d / 2, h / 2), wood);
    b_.add_box(pose * translate(w / 2 - t / 2, 0, h / 2), Vec3d(t / 2, d / 2, h / 2), wood);
    b_.add_box(pose * translate(0, -d / 2 + 0.005, h / 2), Vec3d(w / 2 - t, 0.005, h / 2), back);
    for (int i = 0; i < boards; ++i) {
      const double z = 0.08 + (h - 0.08 - t / 2) * i / (boards - 1);
      b_.add_box(pose * translate(0, 0.005, z), Vec3d(w / 2 - t, d / 2 - 0.005, t / 2), wood);
      if (i + 1 < boards) {
        // A few small objects on each board except the top.
        const double gap = (h - 0.08) / (boards - 1) - t;
        double xcur = -w / 2 + t + 0.04;
        while (xcur < w / 2 - t - 0.12) {
          const double size = rng_.uniform(0.05, std::min(0.14, gap * 0.8));
          const Vec3d base = pose * Vec3d(xcur + size / 2, rng_.uniform(-0.03, 0.03), z + t / 2);
          small_object(base, size, std::min(gap - 0.02, size * 1.8));
          xcur += size + rng_.uniform(0.03, 0.15);
        }
      }
    }
  }

  void sofa(const SE3d& pose, double w, double d) {
    const uint16_t fabric = material(Palette::kFabric), cushion = material(Palette::kFabric);
    const double hb = 0.42, hback = rng_.uniform(0.78, 0.88), arm = 0.18;
    b_.add_box(pose * translate(0, 0, hb / 2), Vec3d(w / 2, d / 2, hb / 2), fabric);
    b_.add_box(pose * translate(0, -d / 2 + 0.1, (hb + hback) / 2), Vec3d(w / 2, 0.1, (hback - hb) / 2), fabric);
    b_.add_box(pose * translate(-w / 2 + arm / 2, 0.1, hb + 0.1), Vec3d(arm / 2, d / 2 - 0.1, 0.1), fabric);
    b_.add_box(pose * translate(w / 2 - arm / 2, 0.1, hb + 0.1), Vec3d(arm / 2, d / 2 - 0.1, 0.1), fabric);
    // Two seat cushions (slightly raised blocks).
    const double cw = (w - 2 * arm) / 2 - 0.01;
    for (double sx : {-1.0, 1.0})
      b_.add_box(pose * translate(sx * (cw / 2 + 0.005), 0.1, hb + 0.05), Vec3d(cw / 2, d / 2 - 0.12, 0.05), cushion);
  }

  // A box, sphere or vase standing at `base` (world), about `size` wide and at most `max_h` tall.
  void small_object(const Vec3d& base, double size, double max_h) {
    const double r = rng_.uniform();
    if (r < 0.4) {
      const double hgt = std::min(max_h, rng_.uniform(0.5, 1.5) * size);
      SE3d p = floor_pose(base.x(), base.y(), rng_.uniform(0, kPi));
      p.translation().z() = base.z() + hgt / 2;
      b_.add_box(p, Vec3d(size / 2, size / 2 * rng_.uniform(0.6, 1.0), hgt / 2), material(Palette::kPlastic));
    } else if (r < 0.7) {
      const double rad = std::min(size / 2, max_h / 2);
      b_.add_sphere(base + Vec3d(0, 0, rad), rad, material(rng_.uniform() < 0.5 ? Palette::kPlastic : Palette::kMetal));
    } else {
      vase(base, std::min(max_h, size * 2.2), size / 2);
    }
  }

  // A hollow vase of revolution: outer wall up, lip, inner wall down, inner floor.
  void vase(const Vec3d& base, double h, double r) {
    const double neck = rng_.uniform(0.45, 0.7), belly = rng_.uniform(0.3, 0.5), wall = std::min(0.006, r * 0.1);
    std::vector<Eigen::Vector2d> prof;
    const int n = 10;
    for (int i = 0; i <= n; ++i) {
      const double s = static_cast<double>(i) / n;
      // Radius: a belly at `belly`, narrowing to a neck, flaring at the mouth.
      const double rad = r * (0.55 + 0.45 * std::exp(-std::pow((s - belly) / 0.28, 2)) -
                              (1 - neck) * 0.5 * std::exp(-std::pow((s - 0.85) / 0.1, 2)) + 0.15 * s * s);
      prof.emplace_back(h * s, rad);
    }
    const double mouth = prof.back().y();
    prof.emplace_back(h, mouth - wall);
    prof.emplace_back(h * 0.15, std::max(0.3 * r, mouth - wall));
    b_.add_revolution(base, prof, material(rng_.uniform() < 0.5 ? Palette::kPlastic : Palette::kPaint));
  }

  void floor_lamp(const SE3d& pose, const std::string& name) {
    const uint16_t metal = material(Palette::kMetal), shade = material(Palette::kFabric);
    const double h = rng_.uniform(1.5, 1.75);
    b_.add_cylinder(pose * Vec3d(0, 0, 0), pose * Vec3d(0, 0, 0.025), 0.14, metal);
    thin_cylinder(name + "_pole", pose * Vec3d(0, 0, 0.025), pose * Vec3d(0, 0, h), rng_.uniform(0.008, 0.012), metal);
    b_.add_revolution(pose * Vec3d(0, 0, h - 0.1), {{0.0, 0.19}, {0.28, 0.12}}, shade);
  }

  void coat_rack(const SE3d& pose, const std::string& name) {
    const uint16_t m = material(rng_.uniform() < 0.5 ? Palette::kWood : Palette::kMetal);
    const double h = rng_.uniform(1.65, 1.8);
    thin_cylinder(name + "_pole", pose * Vec3d(0, 0, 0), pose * Vec3d(0, 0, h), 0.016, m);
    for (int i = 0; i < 3; ++i) {  // tripod feet
      const double a = 2 * kPi * i / 3 + 0.3;
      thin_cylinder(name + "_foot" + std::to_string(i), pose * Vec3d(0, 0, 0.15),
                    pose * Vec3d(0.22 * std::cos(a), 0.22 * std::sin(a), 0.012), 0.012, m);
    }
    for (int i = 0; i < 4; ++i) {  // hooks
      const double a = 2 * kPi * i / 4 + 0.7;
      thin_cylinder(name + "_hook" + std::to_string(i), pose * Vec3d(0, 0, h - 0.12),
                    pose * Vec3d(0.16 * std::cos(a), 0.16 * std::sin(a), h - 0.02), 0.007, m);
    }
  }

  void bar_stool(const SE3d& pose, const std::string& name) {
    const uint16_t seat = material(Palette::kFabric), metal = material(Palette::kMetal);
    const double h = rng_.uniform(0.62, 0.7);
    b_.add_cylinder(pose * Vec3d(0, 0, h - 0.03), pose * Vec3d(0, 0, h), 0.17, seat);
    for (int i = 0; i < 4; ++i) {
      const double a = kPi / 2 * i + kPi / 4;
      const Vec3d top(0.11 * std::cos(a), 0.11 * std::sin(a), h - 0.03), bot(0.19 * std::cos(a), 0.19 * std::sin(a), 0.01);  // tilted caps stay above the floor
      thin_cylinder(name + "_leg" + std::to_string(i), pose * bot, pose * top, 0.01, metal);
      const Vec3d mid = bot + (top - bot) * 0.35;
      const double a2 = a + kPi / 2;
      const Vec3d bot2(0.19 * std::cos(a2), 0.19 * std::sin(a2), 0.01);
      const Vec3d mid2 = bot2 + (Vec3d(0.11 * std::cos(a2), 0.11 * std::sin(a2), h - 0.03) - bot2) * 0.35;
      thin_cylinder(name + "_rung" + std::to_string(i), pose * mid, pose * mid2, 0.006, metal);
    }
  }

  void ladder_shelf(const SE3d& pose, const std::string& name) {
    const uint16_t m = material(Palette::kWood);
    const double w = 0.5, h = rng_.uniform(1.6, 1.8);
    for (double sx : {-1.0, 1.0})
      thin_cylinder(name + "_rail" + std::string(sx < 0 ? "l" : "r"), pose * Vec3d(sx * w / 2, 0.1, 0.015),
                    pose * Vec3d(sx * w / 2, -0.12, h), 0.015, m);
    for (int i = 1; i <= 6; ++i) {
      const double s = static_cast<double>(i) / 7;
      const double y = 0.1 - 0.22 * s, z = h * s;
      thin_cylinder(name + "_rung" + std::to_string(i), pose * Vec3d(-w / 2, y, z), pose * Vec3d(w / 2, y, z), 0.008, m);
    }
  }

  void plant(const SE3d& pose, const std::string& name) {
    const uint16_t pot = material(Palette::kPaint), stem = material(Palette::kFabric);
    const double pr = 0.13, ph = 0.3;
    // Pot: outer wall, rim, inner wall down to the soil surface (the end cap).
    b_.add_revolution(pose * Vec3d(0, 0, 0), {{0.0, pr * 0.75}, {ph, pr}, {ph, pr - 0.01}, {ph - 0.04, pr - 0.012}}, pot);
    const int n = 6 + static_cast<int>(rng_.uniform_int(4));
    for (int i = 0; i < n; ++i) {
      const double a = rng_.uniform(0, 2 * kPi), tilt = rng_.uniform(0.05, 0.35), len = rng_.uniform(0.4, 0.75);
      const Vec3d a0(0.3 * pr * std::cos(a), 0.3 * pr * std::sin(a), ph - 0.04);  // from the soil
      const Vec3d dir(std::sin(tilt) * std::cos(a), std::sin(tilt) * std::sin(a), std::cos(tilt));
      thin_cylinder(name + "_stem" + std::to_string(i), pose * a0, pose * (a0 + len * dir), rng_.uniform(0.003, 0.006), stem);
    }
  }

  // A dining group: a table and chairs on its sides, facing it.
  void dining(int chairs, bool spindles, const std::string& name) {
    const double w = rng_.uniform(1.0, 1.4), d = rng_.uniform(0.7, 0.85);
    SE3d pose;
    if (!place_free(std::hypot(w / 2 + 0.1, d / 2 + 0.35), &pose)) return;
    const double h = table(pose, w, d, 0.75, rng_.uniform(0.015, 0.02), name + "_table");
    table_tops_.push_back({pose, Vec3d(w / 2, d / 2, h)});
    const double off = d / 2 + 0.12;
    for (int i = 0; i < chairs; ++i) {
      const double side = (i % 2 == 0) ? 1.0 : -1.0;
      const double x = (chairs > 2) ? ((i / 2 == 0) ? -w / 4 : w / 4) : rng_.uniform(-w / 5, w / 5);
      // The chair's front (+y local) faces the table; jitter the yaw a little.
      const double yaw = (side > 0 ? kPi : 0.0) + rng_.uniform(-0.25, 0.25);
      SE3d cp = pose * floor_pose(x, side * off, yaw);
      chair(cp, spindles, name + "_chair" + std::to_string(i));
    }
  }

  void coffee_table(const std::string& name) {
    const double w = rng_.uniform(0.8, 1.1), d = rng_.uniform(0.5, 0.6);
    SE3d pose;
    if (!place_free(0.5 * std::hypot(w, d), &pose)) return;
    const double h = table(pose, w, d, rng_.uniform(0.4, 0.48), 0.018, name);
    table_tops_.push_back({pose, Vec3d(w / 2, d / 2, h)});
  }

  void desk(const std::string& name) {
    const double w = rng_.uniform(1.1, 1.5), d = rng_.uniform(0.6, 0.75);
    SE3d pose;
    if (!place_at_wall(w, d + 0.7, &pose)) return;
    // The desk stands against the wall; its chair in front of it.
    SE3d dp = pose * floor_pose(0, -0.35, 0);
    const double h = table(dp, w, d, 0.74, 0.018, name);
    table_tops_.push_back({dp, Vec3d(w / 2, d / 2, h)});
    chair(pose * floor_pose(rng_.uniform(-0.2, 0.2), 0.2, kPi + rng_.uniform(-0.4, 0.4)), false, name + "_chair");
  }

  // Small objects on every table top (at most 25 cm tall: the camera passes above).
  void dress_tables(int per_table) {
    for (const auto& t : table_tops_) {
      for (int i = 0; i < per_table; ++i) {
        const double size = rng_.uniform(0.07, 0.14);
        const double x = rng_.uniform(-t.half.x() + size, t.half.x() - size);
        const double y = rng_.uniform(-t.half.y() + size, t.half.y() - size);
        small_object(t.pose * Vec3d(x, y, t.half.z()), size, 0.25);
      }
    }
  }

  // Pictures: thin textured panels (1.5 cm) on free stretches of wall between 0.9 and 2.2 m,
  // strong high-frequency texture where the walls are otherwise smooth.
  void pictures(int n) {
    for (int i = 0; i < n; ++i) {
      for (int attempt = 0; attempt < 100; ++attempt) {
        const int wall = static_cast<int>(rng_.uniform_int(4));
        const double along_len = (wall % 2 == 0) ? lx_ : ly_;
        const double w = rng_.uniform(0.35, 0.9), hgt = rng_.uniform(0.3, 0.7);
        if (along_len < w + 0.4) continue;
        const double s = rng_.uniform(w / 2 + 0.2, along_len - w / 2 - 0.2);
        bool free = true;
        for (const auto& sp : wall_spans_)
          free = free && !(sp.wall == wall && s + w / 2 > sp.lo - 0.05 && s - w / 2 < sp.hi + 0.05);
        if (!free) continue;
        const double z = rng_.uniform(0.9 + hgt / 2, std::min(2.2, h_ - 0.2) - hgt / 2);
        const double t = 0.015, off = t / 2 + 0.002;
        double x = 0, y = 0, yaw = 0;
        switch (wall) {
          case 0: x = s; y = off; yaw = 0; break;
          case 1: x = lx_ - off; y = s; yaw = kPi / 2; break;
          case 2: x = lx_ - s; y = ly_ - off; yaw = kPi; break;
          default: x = off; y = ly_ - s; yaw = -kPi / 2; break;
        }
        b_.add_box(floor_pose(x, y, yaw) * translate(0, 0, z), Vec3d(w / 2, t / 2, hgt / 2),
                   material(rng_.uniform() < 0.5 ? Palette::kPlastic : Palette::kFabric));
        wall_spans_.push_back({wall, s - w / 2, s + w / 2});
        break;
      }
    }
  }

  // Objects on the floor near walls (boxes, balls, vases).
  void floor_objects(int n) {
    for (int i = 0; i < n; ++i) {
      const double size = rng_.uniform(0.15, 0.35);
      SE3d pose;
      // Footprint 1.6x the size: rotated boxes and vase bellies stay inside the room.
      if (!place_at_wall(1.6 * size, 1.6 * size, &pose)) continue;
      small_object(pose.translation(), size, 0.6);
    }
  }

  SynthScene finish(const std::string& name, uint64_t seed) {
    SynthScene s;
    s.name = name;
    s.seed = seed;
    s.mesh = b_.mesh();
    s.face_material = b_.face_material();
    s.materials = b_.materials();
    s.room_lo = Vec3d::Zero();
    s.room_hi = Vec3d(lx_, ly_, h_);
    s.thin_parts = parts_;
    s.free_center = center();
    s.free_half = free_half();
    return s;
  }

 private:
  bool take(double x, double y, double r) {
    for (const auto& f : footprints_)
      if (std::hypot(x - f.x(), y - f.y()) < r + f.z() + 0.05) return false;
    footprints_.emplace_back(x, y, r);
    return true;
  }
  struct WallSpan {
    int wall;
    double lo, hi;  // interval along the wall taken by a piece standing against it
  };
  struct Top {
    SE3d pose;
    Vec3d half;  // half width, half depth, height
  };

  MeshBuilder b_;
  Rng rng_;
  double lx_ = 0, ly_ = 0, h_ = 0;
  std::vector<Vec3d> footprints_;  // x, y, radius
  std::vector<ThinPart> parts_;
  std::vector<Top> table_tops_;
  std::vector<WallSpan> wall_spans_;
};

uint64_t name_hash(const std::string& s) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

using Recipe = std::function<void(Assembler&)>;

const std::map<std::string, std::pair<std::string, Recipe>>& recipes() {
  static const std::map<std::string, std::pair<std::string, Recipe>> r = {
      {"room",
       {"living room: sofa, coffee table, dining table with two chairs, shelf, floor lamp, small objects",
        [](Assembler& a) {
          SE3d p;
          if (a.place_at_wall(1.9, 0.9, &p)) a.sofa(p, 1.9, 0.9);
          if (a.place_at_wall(1.0, 0.32, &p)) a.shelf(p, 1.0, 0.32, 1.8, 5);
          if (a.place_at_wall(0.4, 0.4, &p)) a.floor_lamp(p, "lamp");
          a.dining(2, false, "dining");
          a.coffee_table("coffee_table");
          a.dress_tables(3);
          a.floor_objects(3);
          a.pictures(4);
        }}},
      {"office",
       {"office: two desks with chairs, two shelves, cabinet, coat rack, chairs, boxes and vases",
        [](Assembler& a) {
          a.desk("desk0");
          a.desk("desk1");
          SE3d p;
          if (a.place_at_wall(0.9, 0.35, &p)) a.shelf(p, 0.9, 0.35, 1.9, 5);
          if (a.place_at_wall(1.2, 0.3, &p)) a.shelf(p, 1.2, 0.3, 1.2, 3);
          if (a.place_at_wall(0.5, 0.5, &p)) {  // filing cabinet
            a.builder().add_box(p * translate(0, 0, 0.55), Vec3d(0.22, 0.24, 0.55),
                                a.material(Palette::kMetal));
          }
          if (a.place_at_wall(0.5, 0.5, &p)) a.coat_rack(p, "coat_rack");
          if (a.place_free(0.35, &p)) a.chair(p, false, "spare_chair");
          a.dress_tables(4);
          a.floor_objects(4);
          a.pictures(4);
        }}},
      {"thin",
       {"thin structures: spindle-back chairs, bar stools, floor lamps, coat rack, ladder shelf, plant stems",
        [](Assembler& a) {
          a.dining(4, true, "dining");
          SE3d p;
          for (int i = 0; i < 2; ++i)
            if (a.place_free(0.25, &p)) a.bar_stool(p, "stool" + std::to_string(i));
          for (int i = 0; i < 2; ++i)
            if (a.place_at_wall(0.4, 0.4, &p)) a.floor_lamp(p, "lamp" + std::to_string(i));
          if (a.place_at_wall(0.5, 0.5, &p)) a.coat_rack(p, "coat_rack");
          if (a.place_at_wall(0.6, 0.3, &p)) a.ladder_shelf(p, "ladder");
          if (a.place_at_wall(0.75, 0.75, &p)) a.plant(p, "plant");
          if (a.place_at_wall(0.9, 0.32, &p)) a.shelf(p, 0.9, 0.32, 1.7, 5);
          a.dress_tables(3);
          a.floor_objects(2);
          a.pictures(4);
        }}},
  };
  return r;
}

}  // namespace

std::vector<std::string> scene_names() {
  std::vector<std::string> names;
  for (const auto& [k, v] : recipes()) names.push_back(k);
  return names;
}

std::string scene_description(const std::string& name) {
  const auto it = recipes().find(name);
  return it == recipes().end() ? std::string() : it->second.first;
}

Result<SynthScene> make_scene(const SceneOptions& options) {
  const auto it = recipes().find(options.name);
  if (it == recipes().end()) {
    std::string known;
    for (const auto& n : scene_names()) known += (known.empty() ? "" : ", ") + n;
    return Status::Error("unknown synthetic scene '" + options.name + "' (expected one of: " + known + ")");
  }
  if (!(options.max_edge_m >= 0.01 && options.max_edge_m <= 0.5))
    return Status::Error("scene max_edge_m must be in [0.01, 0.5] m, got " + std::to_string(options.max_edge_m));
  Rng rng(options.seed ^ name_hash(options.name));
  Assembler a(options, rng.fork(1));
  // Room size ranges from the issue: 4-6 m by 3-5 m by 2.5-3 m.
  Rng room_rng = rng.fork(0);
  const double lx = room_rng.uniform(4.0, 6.0), ly = room_rng.uniform(3.0, 5.0), h = room_rng.uniform(2.5, 3.0);
  a.room(lx, ly, h);
  it->second.second(a);
  return a.finish(options.name, options.seed);
}

}  // namespace unislam::synth
