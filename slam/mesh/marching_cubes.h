// Marching cubes over an implicit function (the geometry field's zero level set, docs/method.md
// "Mesh"), evaluating the function densely only in blocks near the surface.
#pragma once

#include <cstdint>
#include <functional>

#include "core/mesh.h"
#include "core/se3.h"
#include "core/status.h"

namespace unislam {

// Batched queries: xyz holds n points (x0 y0 z0 x1 ...) in world metres.
using SdfBatchFn = std::function<void(const float* xyz, size_t n, float* sdf_m)>;
using ColorBatchFn = std::function<void(const float* xyz, size_t n, float* rgb01)>;
// inside[k] = 1 when point k may be meshed, else 0.
using MaskBatchFn = std::function<void(const float* xyz, size_t n, uint8_t* inside)>;

struct MarchingCubesOptions {
  double voxel_m = 0.01;     // cell size; 1 cm for paper-comparable tables
  float iso = 0.0f;          // level set value (metres)
  int block_cells = 3;       // cells per block side for the coarse near-surface test
  // A block is evaluated densely when its coarse corners change sign or one of them is closer to
  // the surface than band_m. For a distance-like function the block diagonal suffices
  // (nothing farther can reach into the block); <= 0 means "block diagonal".
  double band_m = 0.0;
  // Points per batched query call (memory bound for the field's scratch buffers).
  size_t batch = 1 << 16;
  // When set, only grid points inside it are passed to the function; the others are no value,
  // like a non-finite one, so no cell touching them yields a vertex (mesh.observed_only: the space
  // the camera looked at, observed_space.h).
  MaskBatchFn within;
  // Empty when valid, else what is wrong.
  Status Check() const;
};

struct MarchingCubesStats {
  int64_t coarse_queries = 0;
  int64_t dense_queries = 0;
  int64_t active_blocks = 0;
  int64_t total_blocks = 0;
  int64_t outside_queries = 0;  // of coarse + dense, points outside `within` (not evaluated)
};

// Extracts the iso-surface inside the box [lo, hi]. Triangles are oriented with normals
// pointing towards increasing function values (outside). Vertex colours come from `color` when
// given. Shared cell edges produce one shared vertex, so a closed surface is watertight.
TriangleMesh marching_cubes(const Vec3d& lo, const Vec3d& hi, const SdfBatchFn& sdf,
                            const ColorBatchFn* color, const MarchingCubesOptions& opt,
                            MarchingCubesStats* stats = nullptr);

// The per-case triangle table (256 cases, up to 10 triangles of cube-edge indices, -1 ended),
// derived at start-up from the face rules in marching_cubes.cpp. Exposed for tests.
const int8_t (*marching_cubes_table())[32];

}  // namespace unislam
