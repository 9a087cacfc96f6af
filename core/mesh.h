// Triangle meshes in metres with optional uchar vertex colours, and PLY I/O.
// Reader: ASCII and binary little/big endian; vertex x y z (float or double), optional
// red green blue (uchar or float), any other vertex/face/element properties skipped; face
// index lists with uchar/ushort/int/uint counts and int/uint indices (polygons fan-triangulated).
// Writer: binary little-endian (default) or ASCII.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/se3.h"
#include "core/status.h"

namespace unislam {

struct TriangleMesh {
  std::vector<Vec3f> vertices;
  std::vector<std::array<int32_t, 3>> faces;
  std::vector<std::array<uint8_t, 3>> colors;  // empty, or one per vertex

  bool has_colors() const { return !colors.empty() && colors.size() == vertices.size(); }
  bool empty() const { return vertices.empty() || faces.empty(); }
  // Empty when the mesh is usable: finite vertices, indices in range, colour count matching.
  Status Check() const;
  // Total surface area in m^2.
  double area() const;
  // Axis-aligned bounds; (inf, -inf) for an empty mesh.
  void bounds(Vec3f* lo, Vec3f* hi) const;
  // Appends another mesh (indices shifted; colours kept when both have them or filled white).
  void append(const TriangleMesh& other);
  // Removes vertices no face references (indices remapped).
  void remove_unreferenced_vertices();
  // Keeps faces whose flag is true, then removes unreferenced vertices.
  TriangleMesh filter_faces(const std::vector<bool>& keep) const;
  // Applies a rigid transform to every vertex.
  void transform(const SE3d& t);
};

enum class PlyEncoding { kBinaryLittleEndian, kAscii };

Result<TriangleMesh> read_ply(const std::string& path);
Status write_ply(const std::string& path, const TriangleMesh& mesh,
                 PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian);

}  // namespace unislam
