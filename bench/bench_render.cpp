// One tracking iteration (2000 rays x 42 samples, pose gradient only, map frozen) and one mapping
// iteration (4000 rays x 42 samples, all gradients, BA pose gradients for every ray, sparse Adam)
// on 1 and 2 threads, each at weight threshold 0 (every sample evaluated) and 1e-3 (the skipping
// renderer). Replica-like field: a 5 x 4 x 3 m box at 1 cm, geometry table 2^16, appearance 2^19,
// first fitted to an analytic room (walls and a sphere, rays traced exactly) so that the weights
// are those of a trained map: a random field has no surface, and every ray would end at its
// first sample, which makes skipping look better than it is.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "core/parallel.h"
#include "core/rng.h"
#include "slam/render/renderer.h"
#include "slam/tracking/pose.h"

namespace unislam::render {
namespace {

constexpr double kHalf[3] = {2.4, 1.9, 1.4};  // room interior half sides (m)

field::SceneFieldConfig replica_like() {
  field::SceneFieldConfig c;
  c.bounds_min_m = {-2.5, -2.0, -1.5};
  c.bounds_max_m = {2.5, 2.0, 1.5};
  c.voxel_m = 0.01;
  c.log2_table_geometry = 16;
  c.log2_table_appearance = 19;
  return c;
}

// Depth and colour of the first hit of o + t d (camera-frame z of d = 1, so t is z-depth).
void trace(const Vec3d& o, const Vec3d& d, float* depth, float rgb[3]) {
  double t = 1e30;
  int axis = 0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) continue;
    const double ta = ((d[a] > 0 ? kHalf[a] : -kHalf[a]) - o[a]) / d[a];
    if (ta < t) t = ta, axis = a;
  }
  const Vec3d x = o + t * d;
  double c = 0.5 + 0.3 * std::sin(3 * x[(axis + 1) % 3]) * std::cos(2 * x[(axis + 2) % 3]);
  const Vec3d centre(0.6, -0.3, -0.6);
  const Vec3d oc = o - centre;
  const double b = oc.dot(d), cc = oc.dot(oc) - 0.5 * 0.5, disc = b * b - d.dot(d) * cc;
  if (disc > 0) {
    const double ts = (-b - std::sqrt(disc)) / d.dot(d);
    if (ts > 0 && ts < t) t = ts, c = 0.2 + 0.6 * (o + ts * d - centre).z();
  }
  *depth = static_cast<float>(t);
  rgb[0] = static_cast<float>(std::clamp(c, 0.0, 1.0));
  rgb[1] = static_cast<float>(std::clamp(0.8 - 0.5 * c, 0.0, 1.0));
  rgb[2] = static_cast<float>(0.2 + 0.1 * axis);
}

PoseParams view_pose(int k) {
  const double a = 0.5 * k;
  const Vec3d eye(0.8 * std::cos(a), 0.6 * std::sin(a), 0.1 * std::sin(2 * a));
  const Vec3d fwd = Vec3d(std::cos(a + 2.0), std::sin(a + 2.0), -0.2).normalized();
  const Vec3d x = fwd.cross(Vec3d(0, 0, 1)).normalized(), y = fwd.cross(x);
  SE3d T = SE3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = fwd;
  T.translation() = eye;
  return PoseParams::from_se3(T);
}

struct Batch {
  std::vector<float> dcx, dcy, dcz;
  RayBatch<float> rays;
};

// n pixels of a 640x480 camera (fx 600) at `pose`, targets traced exactly.
Batch make_batch(int64_t n, const PoseParams& pose, Rng& rng) {
  Batch b;
  b.dcx.resize(n), b.dcy.resize(n), b.dcz.assign(n, 1.0f);
  b.rays.resize(n);
  for (int64_t i = 0; i < n; ++i) {
    b.dcx[i] = static_cast<float>((rng.uniform(0, 639) - 319.5) / 600.0);
    b.dcy[i] = static_cast<float>((rng.uniform(0, 479) - 239.5) / 600.0);
  }
  rays_from_pose(pose, b.dcx.data(), b.dcy.data(), b.dcz.data(), n, &b.rays);
  for (int64_t i = 0; i < n; ++i) {
    float rgb[3];
    trace(Vec3d(b.rays.ox[i], b.rays.oy[i], b.rays.oz[i]), Vec3d(b.rays.dx[i], b.rays.dy[i], b.rays.dz[i]),
          &b.rays.depth[i], rgb);
    b.rays.r[i] = rgb[0], b.rays.g[i] = rgb[1], b.rays.b[i] = rgb[2];
  }
  return b;
}

// The fitted field, built once (about 150 mapping steps of 4000 rays over 12 views).
const field::SceneField<float>& fitted_field() {
  static std::unique_ptr<field::SceneField<float>> field;
  if (field) return *field;
  field = std::make_unique<field::SceneField<float>>(replica_like(), 1);
  field::FieldOptimizer<float> opt(*field, field::FieldOptimizerConfig());
  Renderer<float> renderer;
  Rng rng(3);
  for (int it = 0; it < 150; ++it) {
    Batch b = make_batch(4000, view_pose(it % 12), rng);
    renderer.mapping_step(field.get(), b.rays, LossConfig::mapping(), it);
    opt.step(field.get());
  }
  return *field;
}

RenderOptions sampling(double threshold) {
  RenderOptions c;
  c.weight_threshold = threshold;
  return c;
}

void BM_TrackingIteration(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(0)));
  const field::SceneField<float>& field = fitted_field();
  Renderer<float> renderer(sampling(state.range(1) * 1e-3));
  const int64_t n = 2000;
  Rng rng(7);
  const PoseParams pose = view_pose(5);
  Batch b = make_batch(n, pose, rng);
  RayGrads<float> rg;
  uint64_t seed = 0;
  StepStats st;
  for (auto _ : state) {
    st = renderer.tracking_step(field, b.rays, LossConfig::tracking(), ++seed, &rg);
    std::array<double, 4> dq;
    std::array<double, 3> dt;
    pose_backward(pose, b.dcx.data(), b.dcy.data(), b.dcz.data(), rg, 0, n, &dq, &dt);
    benchmark::DoNotOptimize(dq);
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(n) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["color_frac"] = static_cast<double>(st.color_samples) / static_cast<double>(st.samples);
  state.counters["backward_frac"] = static_cast<double>(st.backward_samples) / static_cast<double>(st.samples);
  set_num_threads(0);
}
// Args: threads, weight threshold in units of 1e-3.
BENCHMARK(BM_TrackingIteration)->Args({1, 0})->Args({2, 0})->Args({1, 1})->Args({2, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MappingIteration(benchmark::State& state) {
  set_num_threads(static_cast<int>(state.range(0)));
  field::SceneField<float> field = fitted_field();
  field::FieldOptimizer<float> opt(field, field::FieldOptimizerConfig());
  Renderer<float> renderer(sampling(state.range(1) * 1e-3));
  const int64_t n = 4000;
  Rng rng(8);
  Batch b = make_batch(n, view_pose(4), rng);
  RayGrads<float> rg;
  uint64_t seed = 0;
  StepStats st;
  // One step before the timing: the copied field's and the fresh optimiser's pages are touched
  // for the first time there (a few hundred ms), which would dominate short runs (a repetition
  // of the default minimum time holds only a few iterations).
  renderer.mapping_step(&field, b.rays, LossConfig::mapping(), ++seed, &rg);
  opt.step(&field);
  for (auto _ : state) {
    st = renderer.mapping_step(&field, b.rays, LossConfig::mapping(), ++seed, &rg);
    opt.step(&field);
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(n) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["color_frac"] = static_cast<double>(st.color_samples) / static_cast<double>(st.samples);
  state.counters["backward_frac"] = static_cast<double>(st.backward_samples) / static_cast<double>(st.samples);
  set_num_threads(0);
}
BENCHMARK(BM_MappingIteration)->Args({1, 0})->Args({2, 0})->Args({1, 1})->Args({2, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace unislam::render
