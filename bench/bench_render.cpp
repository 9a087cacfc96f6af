// One tracking iteration (2000 rays x 42 samples, pose gradient only, map frozen) and one mapping
// iteration (4000 rays x 42 samples, all gradients + sparse Adam) on 1 and 2 threads
// (performance.md targets on 2 threads: <= 40 ms and <= 90 ms). Replica-like field: a 5 x 4 x 3 m
// box at 1 cm, geometry table 2^16, appearance 2^19. The confidence threshold is set to 1 so
// that every ray carries gradient (a random field is otherwise "uncertain" everywhere).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "core/parallel.h"
#include "core/rng.h"
#include "slam/render/renderer.h"
#include "slam/tracking/pose.h"

namespace unislam::render {
namespace {

field::SceneFieldConfig replica_like() {
  field::SceneFieldConfig c;
  c.bounds_min_m = {-2.5, -2.0, -1.5};
  c.bounds_max_m = {2.5, 2.0, 1.5};
  c.voxel_m = 0.01;
  c.log2_table_geometry = 16;
  c.log2_table_appearance = 19;
  return c;
}

struct Pixels {
  std::vector<float> dcx, dcy, dcz;
};

// Camera-frame directions of a 640x480 camera (fx 600) and targets at 1-3 m.
void make_batch(int64_t n, uint64_t seed, const PoseParams& pose, Pixels* px, RayBatch<float>* rays) {
  Rng rng(seed);
  px->dcx.resize(n), px->dcy.resize(n), px->dcz.assign(n, 1.0f);
  rays->resize(n);
  for (int64_t i = 0; i < n; ++i) {
    px->dcx[i] = static_cast<float>((rng.uniform(0, 639) - 319.5) / 600.0);
    px->dcy[i] = static_cast<float>((rng.uniform(0, 479) - 239.5) / 600.0);
  }
  rays_from_pose(pose, px->dcx.data(), px->dcy.data(), px->dcz.data(), n, rays);
  for (int64_t i = 0; i < n; ++i) {
    rays->r[i] = rng.uniformf();
    rays->g[i] = rng.uniformf();
    rays->b[i] = rng.uniformf();
    rays->depth[i] = static_cast<float>(rng.uniform(1.0, 3.0));
  }
}

PoseParams bench_pose() {
  PoseParams p;
  p.q = {0.98, 0.1, -0.15, 0.05};
  p.t = {0.2, -0.1, 0.0};
  return p;
}

void BM_TrackingIteration(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(0)));
  field::SceneField<float> field(replica_like(), 1);
  Renderer<float> renderer;
  const int64_t n = 2000;
  Pixels px;
  RayBatch<float> rays;
  const PoseParams pose = bench_pose();
  make_batch(n, 7, pose, &px, &rays);
  LossConfig lc = LossConfig::tracking();
  lc.cf_threshold = 1.0;
  RayGrads<float> rg;
  uint64_t seed = 0;
  for (auto _ : state) {
    renderer.tracking_step(field, rays, lc, ++seed, &rg);
    std::array<double, 4> dq;
    std::array<double, 3> dt;
    pose_backward(pose, px.dcx.data(), px.dcy.data(), px.dcz.data(), rg, 0, n, &dq, &dt);
    benchmark::DoNotOptimize(dq);
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(n) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["samples_per_s"] = benchmark::Counter(42.0 * n * state.iterations(), benchmark::Counter::kIsRate);
  set_num_threads(0);
}
BENCHMARK(BM_TrackingIteration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MappingIteration(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(0)));
  field::SceneField<float> field(replica_like(), 1);
  field::FieldOptimizer<float> opt(field, field::FieldOptimizerConfig());
  Renderer<float> renderer;
  const int64_t n = 4000;
  Pixels px;
  RayBatch<float> rays;
  make_batch(n, 8, bench_pose(), &px, &rays);
  LossConfig lc = LossConfig::mapping();
  lc.cf_threshold = 1.0;
  uint64_t seed = 0;
  for (auto _ : state) {
    renderer.mapping_step(&field, rays, lc, ++seed);
    opt.step(&field);
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(n) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["samples_per_s"] = benchmark::Counter(42.0 * n * state.iterations(), benchmark::Counter::kIsRate);
  set_num_threads(0);
}
BENCHMARK(BM_MappingIteration)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace unislam::render
