// Area-weighted surface sampling with a cumulative-area table and binary search per sample.
#include "eval/surface_sampling.h"

#include <algorithm>

#include "core/parallel.h"
#include "core/rng.h"

namespace unislam::eval {

Result<std::vector<Vec3f>> sample_surface(const TriangleMesh& mesh, size_t count, uint64_t seed) {
  const std::string problem = mesh.Check().message();
  if (!problem.empty()) return Status::Error("cannot sample the mesh: " + problem);
  if (mesh.faces.empty()) return Status::Error("cannot sample an empty mesh (no faces)");
  std::vector<double> cdf(mesh.faces.size());
  double total = 0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>(), b = mesh.vertices[t[1]].cast<double>(),
                          c = mesh.vertices[t[2]].cast<double>();
    total += 0.5 * (b - a).cross(c - a).norm();
    cdf[f] = total;
  }
  if (!(total > 0)) return Status::Error("cannot sample a mesh with zero surface area");
  std::vector<Vec3f> out(count);
  const Rng base(seed);
  constexpr int64_t kGrain = 16384;
  parallel_for(0, static_cast<int64_t>(count), kGrain, [&](int64_t lo, int64_t hi, int64_t chunk) {
    Rng rng = base.fork(static_cast<uint64_t>(chunk));
    for (int64_t i = lo; i < hi; ++i) {
      const double pick = rng.uniform() * total;
      size_t f = static_cast<size_t>(std::upper_bound(cdf.begin(), cdf.end(), pick) - cdf.begin());
      f = std::min(f, cdf.size() - 1);
      double r1 = rng.uniform(), r2 = rng.uniform();
      if (r1 + r2 > 1.0) {
        r1 = 1.0 - r1;
        r2 = 1.0 - r2;
      }
      const auto& t = mesh.faces[f];
      const Eigen::Vector3d v0 = mesh.vertices[t[0]].cast<double>();
      const Eigen::Vector3d e1 = mesh.vertices[t[1]].cast<double>() - v0;
      const Eigen::Vector3d e2 = mesh.vertices[t[2]].cast<double>() - v0;
      out[i] = (v0 + r1 * e1 + r2 * e2).cast<float>();
    }
  });
  return out;
}

}  // namespace unislam::eval
