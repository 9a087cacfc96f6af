// Primitive meshing for the synthetic scenes (see mesh_builder.h). Grid vertices are interpolated
// so that shared edges land on the same coordinates (no cracks through which rays escape).
#include "datasets/synth/mesh_builder.h"

#include <algorithm>
#include <cmath>

#include "core/status.h"

namespace unislam::synth {
namespace {
constexpr double kPi = 3.14159265358979323846;

// Orthonormal u, v with u x v = n (n unit).
void basis_for(const Vec3d& n, Vec3d* u, Vec3d* v) {
  const Vec3d helper = std::abs(n.z()) < 0.9 ? Vec3d::UnitZ() : Vec3d::UnitX();
  *u = helper.cross(n).normalized();
  *v = n.cross(*u);
}

Vec3d ring_point(const Vec3d& c, const Vec3d& u, const Vec3d& v, double r, int j, int m) {
  const double phi = 2.0 * kPi * static_cast<double>(j % m) / m;
  return c + r * (std::cos(phi) * u + std::sin(phi) * v);
}
}  // namespace

MeshBuilder::MeshBuilder(double max_edge_m) : max_edge_(max_edge_m), step_(max_edge_m / std::sqrt(2.0)) {
  UNISLAM_CHECK(max_edge_m > 0, "MeshBuilder: max_edge_m must be > 0");
}

uint16_t MeshBuilder::add_material(const Material& m) {
  UNISLAM_CHECK(materials_.size() < 65535, "MeshBuilder: too many materials");
  materials_.push_back(m);
  return static_cast<uint16_t>(materials_.size() - 1);
}

int MeshBuilder::segments(double length, int min_segments) const {
  return std::max(min_segments, static_cast<int>(std::ceil(length / step_ - 1e-9)));
}

int32_t MeshBuilder::add_vertex(const Vec3d& p, uint16_t mat) {
  vertices_.push_back(p.cast<float>());
  vertex_material_.push_back(mat);
  return static_cast<int32_t>(vertices_.size() - 1);
}

void MeshBuilder::add_face(int32_t a, int32_t b, int32_t c, uint16_t mat) {
  faces_.push_back({a, b, c});
  face_material_.push_back(mat);
}

void MeshBuilder::add_quad(const Vec3d& p0, const Vec3d& e1, const Vec3d& e2, uint16_t mat) {
  const int n1 = segments(e1.norm()), n2 = segments(e2.norm());
  const int32_t first = static_cast<int32_t>(vertices_.size());
  for (int j = 0; j <= n2; ++j) {
    const double b = static_cast<double>(j) / n2;
    for (int i = 0; i <= n1; ++i) {
      const double a = static_cast<double>(i) / n1;
      add_vertex(p0 + a * e1 + b * e2, mat);
    }
  }
  auto id = [&](int i, int j) { return first + j * (n1 + 1) + i; };
  for (int j = 0; j < n2; ++j)
    for (int i = 0; i < n1; ++i) {
      add_face(id(i, j), id(i + 1, j), id(i + 1, j + 1), mat);
      add_face(id(i, j), id(i + 1, j + 1), id(i, j + 1), mat);
    }
}

void MeshBuilder::add_box(const SE3d& world_from_box, const Vec3d& half, uint16_t mat, bool inward) {
  const Mat3d r = world_from_box.linear();
  const Vec3d t = world_from_box.translation();
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const Vec3d ea = r.col(a) * half[a], eb = r.col(b) * half[b], ec = r.col(c) * half[c];
    for (int s = -1; s <= 1; s += 2) {
      const Vec3d p0 = t + s * ea - eb - ec;
      Vec3d e1 = 2.0 * eb, e2 = 2.0 * ec;  // normal e1 x e2 = +e_a
      if ((s < 0) != inward) std::swap(e1, e2);
      add_quad(p0, e1, e2, mat);
    }
  }
}

void MeshBuilder::add_aabb(const Vec3d& lo, const Vec3d& hi, uint16_t mat) {
  SE3d pose = SE3d::Identity();
  pose.translation() = 0.5 * (lo + hi);
  add_box(pose, 0.5 * (hi - lo), mat);
}

void MeshBuilder::add_disk(const Vec3d& c, const Vec3d& n, double radius, uint16_t mat) {
  Vec3d u, v;
  basis_for(n.normalized(), &u, &v);
  const int m = segments(2.0 * kPi * radius, 12), nr = segments(radius);
  const int32_t centre = add_vertex(c, mat);
  std::vector<int32_t> prev;
  for (int k = 1; k <= nr; ++k) {
    const double rho = radius * (static_cast<double>(k) / nr);
    std::vector<int32_t> ring(m);
    for (int j = 0; j < m; ++j) ring[j] = add_vertex(ring_point(c, u, v, rho, j, m), mat);
    for (int j = 0; j < m; ++j) {
      const int jn = (j + 1) % m;
      if (k == 1) {
        add_face(centre, ring[j], ring[jn], mat);
      } else {
        add_face(prev[j], ring[j], ring[jn], mat);
        add_face(prev[j], ring[jn], prev[jn], mat);
      }
    }
    prev = std::move(ring);
  }
}

void MeshBuilder::add_cylinder(const Vec3d& a, const Vec3d& b, double radius, uint16_t mat, bool caps) {
  const Vec3d axis = b - a;
  const double len = axis.norm();
  UNISLAM_CHECK(len > 0 && radius > 0, "add_cylinder: degenerate cylinder");
  const Vec3d n = axis / len;
  Vec3d u, v;
  basis_for(n, &u, &v);
  const int m = segments(2.0 * kPi * radius, 12), nl = segments(len);
  const int32_t first = static_cast<int32_t>(vertices_.size());
  for (int k = 0; k <= nl; ++k) {
    const double s = static_cast<double>(k) / nl;
    const Vec3d c = a * (1.0 - s) + b * s;
    for (int j = 0; j < m; ++j) add_vertex(ring_point(c, u, v, radius, j, m), mat);
  }
  auto id = [&](int k, int j) { return first + k * m + (j % m); };
  // e1 along the circle, e2 along the axis: (tangent x axis) points outward.
  for (int k = 0; k < nl; ++k)
    for (int j = 0; j < m; ++j) {
      add_face(id(k, j), id(k, j + 1), id(k + 1, j + 1), mat);
      add_face(id(k, j), id(k + 1, j + 1), id(k + 1, j), mat);
    }
  if (caps) {
    add_disk(a, -n, radius, mat);
    add_disk(b, n, radius, mat);
  }
}

void MeshBuilder::add_sphere(const Vec3d& c, double radius, uint16_t mat) {
  const int nt = segments(kPi * radius, 6), np = segments(2.0 * kPi * radius, 12);
  const int32_t north = add_vertex(c + Vec3d(0, 0, radius), mat);
  const int32_t first = static_cast<int32_t>(vertices_.size());
  for (int k = 1; k < nt; ++k) {
    const double theta = kPi * k / nt;
    for (int j = 0; j < np; ++j) {
      const double phi = 2.0 * kPi * j / np;
      add_vertex(c + radius * Vec3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                    std::cos(theta)), mat);
    }
  }
  const int32_t south = add_vertex(c - Vec3d(0, 0, radius), mat);
  auto id = [&](int k, int j) { return first + (k - 1) * np + (j % np); };  // k in [1, nt-1]
  for (int j = 0; j < np; ++j) {
    add_face(north, id(1, j), id(1, j + 1), mat);
    add_face(south, id(nt - 1, j + 1), id(nt - 1, j), mat);
  }
  // e1 along theta (down), e2 along phi: (e_theta x e_phi) points outward.
  for (int k = 1; k < nt - 1; ++k)
    for (int j = 0; j < np; ++j) {
      add_face(id(k, j), id(k + 1, j), id(k + 1, j + 1), mat);
      add_face(id(k, j), id(k + 1, j + 1), id(k, j + 1), mat);
    }
}

void MeshBuilder::add_revolution(const Vec3d& base, const std::vector<Eigen::Vector2d>& profile_zr, uint16_t mat) {
  UNISLAM_CHECK(profile_zr.size() >= 2, "add_revolution: profile needs two points");
  // Resample the profile so that each segment is at most one grid step.
  std::vector<Eigen::Vector2d> prof;
  double r_max = 0;
  for (size_t i = 0; i + 1 < profile_zr.size(); ++i) {
    const int n = segments((profile_zr[i + 1] - profile_zr[i]).norm());
    for (int k = 0; k < n; ++k) {
      const double s = static_cast<double>(k) / n;
      prof.push_back(profile_zr[i] * (1.0 - s) + profile_zr[i + 1] * s);
    }
  }
  prof.push_back(profile_zr.back());
  for (const auto& p : prof) r_max = std::max(r_max, p.y());
  const int m = segments(2.0 * kPi * r_max, 16);
  const Vec3d u = Vec3d::UnitX(), v = Vec3d::UnitY();
  const int32_t first = static_cast<int32_t>(vertices_.size());
  for (const auto& p : prof)
    for (int j = 0; j < m; ++j) add_vertex(ring_point(base + Vec3d(0, 0, p.x()), u, v, p.y(), j, m), mat);
  auto id = [&](size_t k, int j) { return first + static_cast<int32_t>(k) * m + (j % m); };
  for (size_t k = 0; k + 1 < prof.size(); ++k)
    for (int j = 0; j < m; ++j) {
      add_face(id(k, j), id(k, j + 1), id(k + 1, j + 1), mat);
      add_face(id(k, j), id(k + 1, j + 1), id(k + 1, j), mat);
    }
  // Caps: the start is closed as if the profile came from the axis (normal -z), the end as if it
  // went back to the axis (normal +z); the disk's rim uses the same ring formula.
  auto cap = [&](const Eigen::Vector2d& p, double sign) {
    if (p.y() <= 0) return;
    const Vec3d c = base + Vec3d(0, 0, p.x());
    const int nr = segments(p.y());
    const int32_t centre = add_vertex(c, mat);
    std::vector<int32_t> prev;
    for (int k = 1; k <= nr; ++k) {
      const double rho = p.y() * (static_cast<double>(k) / nr);
      std::vector<int32_t> ring(m);
      for (int j = 0; j < m; ++j) ring[j] = add_vertex(ring_point(c, u, v, rho, j, m), mat);
      for (int j = 0; j < m; ++j) {
        const int jn = (j + 1) % m;
        int32_t a0 = k == 1 ? centre : prev[j], a1 = ring[j], a2 = ring[jn], a3 = k == 1 ? -1 : prev[jn];
        // u x v = +z: (a0, a1, a2) is counter-clockwise seen from +z.
        if (sign > 0) {
          add_face(a0, a1, a2, mat);
          if (a3 >= 0) add_face(a0, a2, a3, mat);
        } else {
          add_face(a0, a2, a1, mat);
          if (a3 >= 0) add_face(a0, a3, a2, mat);
        }
      }
      prev = std::move(ring);
    }
  };
  cap(prof.front(), -1.0);
  cap(prof.back(), +1.0);
}

TriangleMesh MeshBuilder::mesh() const {
  TriangleMesh out;
  out.vertices = vertices_;
  out.faces = faces_;
  out.colors.resize(vertices_.size());
  for (size_t i = 0; i < vertices_.size(); ++i) {
    const Vec3f c = shade(materials_[vertex_material_[i]], vertices_[i]) * 255.0f;
    for (int k = 0; k < 3; ++k)
      out.colors[i][k] = static_cast<uint8_t>(std::clamp(std::lround(c[k]), 0l, 255l));
  }
  return out;
}

}  // namespace unislam::synth
