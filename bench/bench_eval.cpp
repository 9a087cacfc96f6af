// Evaluation kernels (docs/performance.md targets): culling of a ~1 M-vertex room seen by 1200x680
// cameras (rays/s, camera-vertex projections/s), reconstruction metrics on 200 k + 200 k samples
// (points/s), SSIM and MS-SSIM on 1200x680 RGB (pixels/s). Inputs prebuilt and seeded.
#include <benchmark/benchmark.h>

#include <cmath>

#include "core/rng.h"
#include "eval/culling.h"
#include "eval/image_metrics.h"
#include "eval/knn.h"
#include "eval/recon_metrics.h"
#include "eval/surface_sampling.h"

namespace unislam::eval {
namespace {

TriangleMesh grid(int axis, float value, const Vec3f& lo, const Vec3f& hi, int n) {
  TriangleMesh m;
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      Vec3f p;
      p[axis] = value;
      p[a1] = lo[a1] + (hi[a1] - lo[a1]) * j / n;
      p[a2] = lo[a2] + (hi[a2] - lo[a2]) * i / n;
      m.vertices.push_back(p);
    }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = a + 1, c = a + n + 1, d = c + 1;
      m.faces.push_back({a, b, d});
      m.faces.push_back({a, d, c});
    }
  return m;
}

// A 6 x 5 x 3 m room (6 walls of 401 x 401 vertices, ~0.97 M vertices) with two inner
// partitions that occlude part of it.
const TriangleMesh& room() {
  static const TriangleMesh mesh = [] {
    TriangleMesh m;
    const Vec3f lo(0, 0, 0), hi(6, 5, 3);
    for (int axis = 0; axis < 3; ++axis) {
      m.append(grid(axis, lo[axis], lo, hi, 400));
      m.append(grid(axis, hi[axis], lo, hi, 400));
    }
    m.append(grid(0, 2.0f, Vec3f(0, 0.5f, 0), Vec3f(0, 2.5f, 2.0f), 60));
    m.append(grid(1, 3.5f, Vec3f(3.5f, 0, 0.5f), Vec3f(5.5f, 0, 2.5f), 60));
    return m;
  }();
  return mesh;
}

CullingCameras replica_like_cameras(int count) {
  CullingCameras c;
  c.camera.width = 1200;
  c.camera.height = 680;
  c.camera.fx = c.camera.fy = 600;
  c.camera.cx = 599.5;
  c.camera.cy = 339.5;
  // A slow loop around the room, as a scanning trajectory.
  for (int i = 0; i < count; ++i) {
    const double th = 2 * M_PI * i / count;
    const Vec3d eye(3.0 + 1.5 * std::cos(th), 2.5 + 1.2 * std::sin(th), 1.4);
    const Vec3d z = Vec3d(std::cos(th + 1.2), std::sin(th + 1.2), -0.2).normalized();
    const Vec3d x = Vec3d(0, 0, -1).cross(z).normalized(), y = z.cross(x);
    SE3d p = SE3d::Identity();
    p.linear() << x, y, z;
    p.translation() = eye;
    c.world_from_cam.push_back(p);
  }
  return c;
}

void BM_CullingOcclusion(benchmark::State& state) {
  const TriangleMesh& mesh = room();
  const CullingCameras cams = replica_like_cameras(static_cast<int>(state.range(0)));
  CullingOptions opt;
  opt.mode = CullingMode::kOcclusion;
  opt.frame_stride = 1;
  uint64_t rays = 0, cams_done = 0;
  for (auto _ : state) {
    auto r = cull_mesh(mesh, cams, opt);
    benchmark::DoNotOptimize(r.ok());
    rays += r->rays_cast;
    cams_done += cams.world_from_cam.size();
  }
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
  state.counters["cameras/s"] = benchmark::Counter(static_cast<double>(cams_done), benchmark::Counter::kIsRate);
  state.counters["vertex_cameras/s"] = benchmark::Counter(static_cast<double>(cams_done) * mesh.vertices.size(),
                                                          benchmark::Counter::kIsRate);
  state.counters["rays_per_camera"] = static_cast<double>(rays) / cams_done;
  state.counters["vertices"] = static_cast<double>(mesh.vertices.size());
}
BENCHMARK(BM_CullingOcclusion)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CullingFrustum(benchmark::State& state) {
  const TriangleMesh& mesh = room();
  const CullingCameras cams = replica_like_cameras(static_cast<int>(state.range(0)));
  CullingOptions opt;
  opt.mode = CullingMode::kFrustum;
  uint64_t projections = 0, cams_done = 0;
  for (auto _ : state) {
    auto r = cull_mesh(mesh, cams, opt);
    benchmark::DoNotOptimize(r.ok());
    projections += r->projections;
    cams_done += cams.world_from_cam.size();
  }
  state.counters["projections/s"] = benchmark::Counter(static_cast<double>(projections), benchmark::Counter::kIsRate);
  state.counters["cameras/s"] = benchmark::Counter(static_cast<double>(cams_done), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CullingFrustum)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReconMetrics(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  const TriangleMesh& mesh = room();
  const std::vector<Vec3f> gt = *sample_surface(mesh, n, 1), rec = *sample_surface(mesh, n, 2);
  ReconMetricsOptions opt;
  opt.completion_ratio_thresholds_m = {0.01, 0.03, 0.05};
  for (auto _ : state) {
    const ReconMetrics m = sample_to_sample_metrics(rec, gt, opt);  // 2 KD-tree builds + 2n queries
    benchmark::DoNotOptimize(m.accuracy_m);
  }
  state.counters["points/s"] = benchmark::Counter(static_cast<double>(2 * n) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ReconMetrics)->Arg(200000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_KdTreeBuild(benchmark::State& state) {
  const std::vector<Vec3f> pts = *sample_surface(room(), 200000, 1);
  for (auto _ : state) {
    PointKdTree tree(pts);
    benchmark::DoNotOptimize(tree.size());
  }
  state.counters["points/s"] = benchmark::Counter(200000.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_KdTreeBuild)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_NearestQueries(benchmark::State& state) {
  const PointKdTree tree(*sample_surface(room(), 200000, 1));
  const std::vector<Vec3f> q = *sample_surface(room(), 200000, 2);
  for (auto _ : state) benchmark::DoNotOptimize(tree.nearest_distances(q).data());
  state.counters["queries/s"] = benchmark::Counter(200000.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_NearestQueries)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PointToMeshMetrics(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  const TriangleMesh& mesh = room();
  const std::vector<Vec3f> gt = *sample_surface(mesh, n, 1), rec = *sample_surface(mesh, n, 2);
  for (auto _ : state) benchmark::DoNotOptimize(point_to_mesh_metrics(rec, mesh, gt, mesh, {}).accuracy_m);
  state.counters["points/s"] = benchmark::Counter(2.0 * n * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PointToMeshMetrics)->Arg(200000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SurfaceSampling(benchmark::State& state) {
  const TriangleMesh& mesh = room();
  for (auto _ : state) benchmark::DoNotOptimize(sample_surface(mesh, 450000, 3).ok());
  state.counters["samples/s"] = benchmark::Counter(450000.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SurfaceSampling)->Unit(benchmark::kMillisecond)->UseRealTime();

ImageF noisy_image(int w, int h, uint64_t seed) {
  Rng rng(seed);
  ImageF img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        img.at(x, y, c) = static_cast<float>(0.5 + 0.3 * std::sin(0.05 * x + c) * std::cos(0.04 * y) + 0.1 * rng.uniform());
  return img;
}

void BM_Ssim(benchmark::State& state) {
  const ImageF a = noisy_image(1200, 680, 1), b = noisy_image(1200, 680, 2);
  for (auto _ : state) benchmark::DoNotOptimize(*ssim(a, b));
  state.counters["pixels/s"] = benchmark::Counter(1200.0 * 680 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Ssim)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MsSsim(benchmark::State& state) {
  const ImageF a = noisy_image(1200, 680, 1), b = noisy_image(1200, 680, 2);
  for (auto _ : state) benchmark::DoNotOptimize(*ms_ssim(a, b));
  state.counters["pixels/s"] = benchmark::Counter(1200.0 * 680 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MsSsim)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace unislam::eval
