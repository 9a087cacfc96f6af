// Microbenchmarks of core/'s hot kernels (house rule 8: inputs prebuilt and seeded, only the
// operation timed, throughput counters): a 640x480 camera render and single-ray casts against a
// ~100k-triangle mesh, closest-point queries, and reading a 1M-face binary PLY.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <memory>

#include "core/mesh.h"
#include "core/parallel.h"
#include "core/raycaster.h"
#include "core/rng.h"

namespace unislam {
namespace {

// A bumpy height field z = 2 + 0.15 sin(3x) cos(2y) + noise over [-2.5, 2.5]^2: an indoor-scale
// surface seen by a camera at the origin looking along +z; `cells` x `cells` quads, 2 triangles each.
TriangleMesh height_field(int cells, uint64_t seed) {
  Rng rng(seed);
  TriangleMesh m;
  m.vertices.reserve(static_cast<size_t>(cells + 1) * (cells + 1));
  for (int i = 0; i <= cells; ++i)
    for (int j = 0; j <= cells; ++j) {
      const double x = -2.5 + 5.0 * j / cells, y = -2.5 + 5.0 * i / cells;
      const double z = 2.0 + 0.15 * std::sin(3 * x) * std::cos(2 * y) + 0.002 * rng.normal();
      m.vertices.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    }
  m.faces.reserve(static_cast<size_t>(cells) * cells * 2);
  for (int i = 0; i < cells; ++i)
    for (int j = 0; j < cells; ++j) {
      const int a = i * (cells + 1) + j, b = a + 1, c = a + cells + 1, d = c + 1;
      m.faces.push_back({a, b, d});
      m.faces.push_back({a, d, c});
    }
  return m;
}

struct Scene {
  TriangleMesh mesh = height_field(224, 1);  // 100,352 triangles
  RayCaster caster{mesh};
  PinholeCamera cam = [] {
    PinholeCamera c;
    c.width = 640;
    c.height = 480;
    c.fx = c.fy = 525;
    c.cx = 319.5;
    c.cy = 239.5;
    return c;
  }();
  std::vector<Ray> rays;
  std::vector<Vec3f> queries;
  Scene() {
    Rng rng(2);
    rays.resize(1 << 14);
    for (auto& r : rays) {
      r.origin = Vec3f(static_cast<float>(rng.uniform(-0.5, 0.5)), static_cast<float>(rng.uniform(-0.5, 0.5)), 0);
      r.direction = Vec3f(static_cast<float>(rng.uniform(-0.6, 0.6)), static_cast<float>(rng.uniform(-0.45, 0.45)), 1);
    }
    queries.resize(1 << 14);
    for (auto& q : queries)  // points within ~0.3 m of the surface, as in mesh-accuracy metrics
      q = Vec3f(static_cast<float>(rng.uniform(-2.4, 2.4)), static_cast<float>(rng.uniform(-2.4, 2.4)),
                static_cast<float>(2.0 + rng.uniform(-0.3, 0.3)));
  }
};

Scene& scene() {
  static Scene s;
  return s;
}

// Worker count from the benchmark argument (0 = all cores).
void use_threads(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(0)));
  state.counters["threads"] = num_threads();
}

void BM_RenderCamera640x480(benchmark::State& state) {
  Scene& s = scene();
  use_threads(state);
  const SE3d world_from_cam = se3_from_quat_trans(Quatd(Eigen::AngleAxisd(0.05, Vec3d(1, 1, 0).normalized())),
                                                  Vec3d(0.1, -0.1, 0));
  size_t hit = 0;
  for (auto _ : state) {
    CameraRender r = s.caster.render(s.cam, world_from_cam);
    benchmark::DoNotOptimize(r.depth_m.data.data());
    hit = 0;
    for (float d : r.depth_m.data) hit += d > 0;
  }
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(state.iterations()) * s.cam.width * s.cam.height,
                                                benchmark::Counter::kIsRate);
  state.counters["hit_fraction"] = static_cast<double>(hit) / (s.cam.width * s.cam.height);
  state.counters["triangles"] = static_cast<double>(s.mesh.faces.size());
  set_num_threads(0);
}
BENCHMARK(BM_RenderCamera640x480)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CastSingleRay(benchmark::State& state) {
  Scene& s = scene();
  set_num_threads(1);
  size_t i = 0;
  RayHit h;
  for (auto _ : state) {
    s.caster.cast(&s.rays[i], 1, &h);
    benchmark::DoNotOptimize(h);
    i = (i + 1) & (s.rays.size() - 1);
  }
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  set_num_threads(0);
}
BENCHMARK(BM_CastSingleRay);

void BM_CastRayBatch(benchmark::State& state) {
  Scene& s = scene();
  use_threads(state);
  std::vector<RayHit> hits(s.rays.size());
  for (auto _ : state) {
    s.caster.cast(s.rays.data(), s.rays.size(), hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(state.iterations()) * s.rays.size(),
                                                benchmark::Counter::kIsRate);
  set_num_threads(0);
}
BENCHMARK(BM_CastRayBatch)->Arg(1)->Arg(0)->UseRealTime();

void BM_ClosestPoint(benchmark::State& state) {
  Scene& s = scene();
  size_t i = 0;
  for (auto _ : state) {
    ClosestPoint cp = s.caster.closest_point(s.queries[i]);
    benchmark::DoNotOptimize(cp);
    i = (i + 1) & (s.queries.size() - 1);
  }
  state.counters["queries/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosestPoint);

// A 1M-face binary PLY written once to a temp file (removed at exit).
struct PlyFile {
  std::string path = (std::filesystem::temp_directory_path() /
                      ("unislam_bench_core_" + std::to_string(::getpid()) + ".ply")).string();
  size_t faces = 0;
  PlyFile() {
    TriangleMesh m = height_field(708, 3);  // 1,002,528 triangles
    m.colors.assign(m.vertices.size(), {200, 100, 50});
    faces = m.faces.size();
    if (!write_ply(path, m).ok()) faces = 0;
  }
  ~PlyFile() {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
};

void BM_ReadPlyBinary1MFaces(benchmark::State& state) {
  static PlyFile file;
  if (file.faces == 0) {
    state.SkipWithError("could not write the benchmark PLY");
    return;
  }
  for (auto _ : state) {
    auto mesh = read_ply(file.path);
    if (!mesh.ok() || mesh->faces.size() != file.faces) {
      state.SkipWithError("read_ply failed");
      break;
    }
    benchmark::DoNotOptimize(mesh->faces.data());
  }
  state.counters["faces/s"] = benchmark::Counter(static_cast<double>(state.iterations()) * file.faces,
                                                 benchmark::Counter::kIsRate);
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(file.path)) / 1e6;
}
BENCHMARK(BM_ReadPlyBinary1MFaces)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace unislam
