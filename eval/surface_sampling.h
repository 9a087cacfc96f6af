// Seeded area-weighted surface sampling (docs/evaluation.md, Reconstruction metrics): a face with
// probability proportional to its area, p = v0 + r1 e1 + r2 e2 with (r1, r2) reflected to
// (1 - r1, 1 - r2) when r1 + r2 > 1 (trimesh.sample.sample_surface's rule).
#pragma once

#include <cstdint>
#include <vector>

#include "core/mesh.h"
#include "core/status.h"

namespace unislam::eval {

// Deterministic for a seed regardless of thread count (fixed chunks, one forked stream each).
// Error when the mesh is invalid or has zero area.
Result<std::vector<Vec3f>> sample_surface(const TriangleMesh& mesh, size_t count, uint64_t seed);

}  // namespace unislam::eval
