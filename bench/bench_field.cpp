// Hash grid, tri-plane and decoder throughput (docs/performance.md targets: forward >= 10 / 7 M samples/s per
// core at 2^16 / 2^19 (the 2^19 one 70 % of BM_GatherLimit), backward >= 6 M/s, MLP forward+backward >= 3 M samples/s per core).
// Single-threaded kernels: the counters are per core.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "core/parallel.h"
#include "core/rng.h"
#include "slam/field/adam.h"
#include "slam/field/hash_grid.h"
#include "slam/field/mlp.h"
#include "slam/field/triplane.h"

namespace unislam::field {
namespace {

// Replica-like grid: 3.2 m box at 1 cm -> finest resolution 320, 16 levels, F = 2.
HashGridConfig replica_grid(int log2) {
  HashGridConfig c;
  c.log2_table_size = log2;
  c.finest_resolution = finest_resolution_for(3.2, 0.01);
  return c;
}

// Positions as a SLAM batch has them: rays of 42 samples (coherent along each ray).
void make_positions(int64_t n, std::vector<float>* px, std::vector<float>* py, std::vector<float>* pz) {
  Rng rng(1);
  px->resize(n), py->resize(n), pz->resize(n);
  for (int64_t r = 0; r < n / 42; ++r) {
    const float ox = 0.5f, oy = 0.5f, oz = 0.5f;
    const float dx = rng.uniformf() - 0.5f, dy = rng.uniformf() - 0.5f, dz = rng.uniformf() - 0.5f;
    for (int k = 0; k < 42; ++k) {
      const float t = (k + rng.uniformf()) / 42.0f;
      (*px)[r * 42 + k] = ox + t * dx;
      (*py)[r * 42 + k] = oy + t * dy;
      (*pz)[r * 42 + k] = oz + t * dz;
    }
  }
}

constexpr int64_t kBatch = 672 * 64;  // 43008 samples (1024 rays)
constexpr int64_t kTile = 672;        // the renderer's tile (16 rays x 42 samples)

void BM_HashGridForward(benchmark::State& state) {
  HashGrid<float> grid(replica_grid(static_cast<int>(state.range(0))));
  Rng rng(2);
  std::vector<float> table(grid.num_params());
  grid.init_params(table.data(), rng);
  std::vector<float> px, py, pz;
  make_positions(kBatch, &px, &py, &pz);
  std::vector<float> feats(grid.feature_dim() * kBatch);
  for (auto _ : state) {
    // Level by level over the batch, tile-blocked output (as the renderer calls it).
    grid.forward_tiled(table.data(), px.data(), py.data(), pz.data(), kBatch, kTile, feats.data());
    benchmark::DoNotOptimize(feats.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(kBatch) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_HashGridForward)->Arg(16)->Arg(19)->Unit(benchmark::kMillisecond);

// The gather limit the forward is measured against, in the same run: for every sample, 8 independent
// loads of one 8-byte row (F = 2 floats) per level from uniformly random rows, indices streamed
// from a precomputed list, level by level over the batch as the forward goes; no interpolation and
// no hashing. Arg 1 = 0: each level's rows from that level's part of the grid's table (the same
// row counts and offsets as the grid, so the same footprint: at 2^19, 16 levels of up to 4 MB that
// do not stay cache resident together). Arg 1 = 1: every level's rows from one 2^19-row (4 MB)
// region, which stays cache resident from level to level (the "~10 M samples/s" roof of a single
// resident table). The counter is samples per second.
void BM_GatherLimit(benchmark::State& state) {
  HashGrid<float> grid(replica_grid(static_cast<int>(state.range(0))));
  const bool one_region = state.range(1) != 0;
  Rng rng(2);
  const int L = grid.num_levels();
  std::vector<uint32_t> rows(static_cast<size_t>(L) * kBatch * 8);
  for (int l = 0; l < L; ++l) {
    const int src = one_region ? L - 1 : l;
    for (int64_t i = 0; i < kBatch * 8; ++i)
      rows[l * kBatch * 8 + i] = static_cast<uint32_t>(
          grid.level_row_offset(src) + static_cast<int64_t>(rng.uniform_int(grid.level_rows(src))));
  }
  // The table's rows as 8-byte words (F = 2); their values do not matter to the loads.
  const std::vector<uint64_t> row_bits(grid.num_rows(), 1);
  const uint64_t* table_rows = row_bits.data();
  std::vector<uint64_t> sums(kBatch);
  for (auto _ : state) {
    for (int l = 0; l < L; ++l) {
      const uint32_t* r = rows.data() + static_cast<size_t>(l) * kBatch * 8;
      for (int64_t i = 0; i < kBatch; ++i, r += 8)  // 8 corner loads, combined so none is dead
        sums[i] += (table_rows[r[0]] ^ table_rows[r[1]]) + (table_rows[r[2]] ^ table_rows[r[3]]) +
                   (table_rows[r[4]] ^ table_rows[r[5]]) + (table_rows[r[6]] ^ table_rows[r[7]]);
    }
    benchmark::DoNotOptimize(sums.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(kBatch) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_GatherLimit)->Args({16, 0})->Args({19, 0})->Args({19, 1})->Unit(benchmark::kMillisecond);

void BM_HashGridForwardWithJacobian(benchmark::State& state) {
  HashGrid<float> grid(replica_grid(static_cast<int>(state.range(0))));
  Rng rng(2);
  std::vector<float> table(grid.num_params());
  grid.init_params(table.data(), rng);
  std::vector<float> px, py, pz;
  make_positions(kBatch, &px, &py, &pz);
  std::vector<float> feats(grid.feature_dim() * kBatch), jac(3 * grid.feature_dim() * kBatch);
  for (auto _ : state) {
    grid.forward_tiled(table.data(), px.data(), py.data(), pz.data(), kBatch, kTile, feats.data(), jac.data());
    benchmark::DoNotOptimize(jac.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(kBatch) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_HashGridForwardWithJacobian)->Arg(16)->Arg(19)->Unit(benchmark::kMillisecond);

// Arg 0: log2 table size; arg 1: record touched rows (1, as mapping does) or not (0).
void BM_HashGridBackward(benchmark::State& state) {
  HashGrid<float> grid(replica_grid(static_cast<int>(state.range(0))));
  const bool record = state.range(1) != 0;
  std::vector<float> px, py, pz;
  make_positions(kBatch, &px, &py, &pz);
  Rng rng(3);
  std::vector<float> d_feats(grid.feature_dim() * kBatch);
  for (auto& v : d_feats) v = rng.uniformf() - 0.5f;
  std::vector<float> grad(grid.num_params(), 0.0f);
  TouchedRows touched = grid.make_touched();
  for (auto _ : state) {
    // Level by level over the whole batch, as the renderer's per-level tasks do.
    for (int l = 0; l < grid.num_levels(); ++l)
      for (int64_t s = 0; s < kBatch; s += kTile)
        grid.backward(px.data() + s, py.data() + s, pz.data() + s, kTile, d_feats.data() + s * grid.feature_dim(), kTile, l, l + 1, grad.data(), record ? &touched : nullptr);
    touched.clear();
    benchmark::DoNotOptimize(grad.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(kBatch) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_HashGridBackward)->Args({16, 1})->Args({19, 1})->Args({16, 0})->Args({19, 0})->Unit(benchmark::kMillisecond);

// The sparse Adam step over the rows one mapping batch touches (4 x 1024 rays of 42 samples, the
// paper's 4000 mapping rays): arg 0 is the log2 table size. The touched set is recorded once and
// copied back before each step (outside the timing); the counter is touched rows per second.
void BM_SparseAdamStep(benchmark::State& state) {
  set_num_threads(1);
  HashGrid<float> grid(replica_grid(static_cast<int>(state.range(0))));
  const int64_t n = 4 * kBatch;
  std::vector<float> px, py, pz;
  make_positions(n, &px, &py, &pz);
  std::vector<float> d_feats(grid.feature_dim() * kTile, 1.0f);
  std::vector<float> params(grid.num_params(), 0.0f), grad(grid.num_params(), 0.0f);
  TouchedRows touched = grid.make_touched();
  for (int l = 0; l < grid.num_levels(); ++l)
    for (int64_t s = 0; s + kTile <= n; s += kTile)
      grid.backward(px.data() + s, py.data() + s, pz.data() + s, kTile, d_feats.data(), kTile, l, l + 1,
                    grad.data(), &touched);
  const std::vector<uint64_t> bits = touched.bits;
  const int64_t rows = touched.count();
  SparseAdam<float> adam(0, grid.num_rows(), grid.config().features_per_level, AdamGroupConfig{5e-2, 0.9, 0.99, 1e-15});
  for (auto _ : state) {
    state.PauseTiming();
    touched.bits = bits;
    state.ResumeTiming();
    adam.step(params.data(), grad.data(), &touched);
    benchmark::DoNotOptimize(params.data());
  }
  state.counters["touched_rows"] = static_cast<double>(rows);
  state.counters["rows_per_s"] = benchmark::Counter(static_cast<double>(rows) * state.iterations(), benchmark::Counter::kIsRate);
  set_num_threads(0);
}
BENCHMARK(BM_SparseAdamStep)->Arg(16)->Arg(19)->Unit(benchmark::kMillisecond);
// Tri-plane (the model-design ablation's encoding) with the defaults (16 channels, 0.24 / 0.06 m
// planes) on the same 3.2 m box: arg 0 = forward (0), forward with the Jacobian (1), backward
// with touched rows (2), all as the renderer calls them.
void BM_TriPlane(benchmark::State& state) {
  TriPlaneConfig c;
  c.extent_m = {3.2, 3.2, 3.2};
  TriPlane<float> planes(c);
  Rng rng(2);
  std::vector<float> params(planes.num_params()), grad(planes.num_params(), 0.0f);
  planes.init_params(params.data(), rng);
  std::vector<float> px, py, pz;
  make_positions(kBatch, &px, &py, &pz);
  const int K = planes.feature_dim();
  std::vector<float> feats(K * kBatch), jac(3 * K * kBatch), d_feats(K * kBatch);
  for (auto& v : d_feats) v = rng.uniformf() - 0.5f;
  TouchedRows touched = planes.make_touched();
  const int mode = static_cast<int>(state.range(0));
  for (auto _ : state) {
    if (mode < 2) {
      planes.forward_tiled(params.data(), px.data(), py.data(), pz.data(), kBatch, kTile, feats.data(),
                           mode == 1 ? jac.data() : nullptr);
    } else {
      for (int l = 0; l < planes.num_levels(); ++l)
        for (int64_t s = 0; s < kBatch; s += kTile)
          planes.backward(px.data() + s, py.data() + s, pz.data() + s, kTile, d_feats.data() + s * K, kTile, l, l + 1,
                          grad.data(), &touched);
      touched.clear();
    }
    benchmark::DoNotOptimize(feats.data());
    benchmark::DoNotOptimize(grad.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(kBatch) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TriPlane)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// Cache locality by sample order: the batch sorted by a Morton code of its cell at a coarse
// level (2^bits cells per axis) before the level-by-level gather. Arg 1: 0 = the renderer's
// order (rays of 42 samples), 1 = pre-sorted positions (an upper bound on what ordering can
// gain), 2 = sorted inside the timed loop, with the positions gathered into that order and the
// features scattered back (what the renderer would pay), 3 = pre-sorted at the finest cells
// (2^9 per axis).
uint64_t spread_bits(uint32_t v) {  // 21 bits -> every third bit
  uint64_t x = v & 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}
std::vector<uint32_t> morton_order(const std::vector<float>& px, const std::vector<float>& py,
                                   const std::vector<float>& pz, int bits) {
  const int64_t n = static_cast<int64_t>(px.size());
  std::vector<std::pair<uint64_t, uint32_t>> keys(n);
  const float cells = static_cast<float>(1 << bits);
  auto cell = [&](float p) { return static_cast<uint32_t>(std::min(std::max(p, 0.f), 0.999999f) * cells); };
  for (int64_t i = 0; i < n; ++i)
    keys[i] = {spread_bits(cell(px[i])) | spread_bits(cell(py[i])) << 1 | spread_bits(cell(pz[i])) << 2,
               static_cast<uint32_t>(i)};
  std::sort(keys.begin(), keys.end());
  std::vector<uint32_t> order(n);
  for (int64_t i = 0; i < n; ++i) order[i] = keys[i].second;
  return order;
}

void BM_HashGridForwardMorton(benchmark::State& state) {
  HashGrid<float> grid(replica_grid(static_cast<int>(state.range(0))));
  const int mode = static_cast<int>(state.range(1));
  Rng rng(2);
  std::vector<float> table(grid.num_params());
  grid.init_params(table.data(), rng);
  std::vector<float> px, py, pz;
  make_positions(kBatch, &px, &py, &pz);
  if (mode == 1 || mode == 3) {
    const std::vector<uint32_t> order = morton_order(px, py, pz, mode == 1 ? 6 : 9);
    std::vector<float> sx(kBatch), sy(kBatch), sz(kBatch);
    for (int64_t i = 0; i < kBatch; ++i) sx[i] = px[order[i]], sy[i] = py[order[i]], sz[i] = pz[order[i]];
    px.swap(sx), py.swap(sy), pz.swap(sz);
  }
  const int K = grid.feature_dim();
  std::vector<float> feats(K * kBatch), sorted_feats(K * kBatch), sx(kBatch), sy(kBatch), sz(kBatch);
  for (auto _ : state) {
    if (mode == 2) {
      const std::vector<uint32_t> order = morton_order(px, py, pz, 6);
      for (int64_t i = 0; i < kBatch; ++i) sx[i] = px[order[i]], sy[i] = py[order[i]], sz[i] = pz[order[i]];
      grid.forward(table.data(), sx.data(), sy.data(), sz.data(), kBatch, sorted_feats.data(), kBatch);
      for (int k = 0; k < K; ++k)
        for (int64_t i = 0; i < kBatch; ++i) feats[k * kBatch + order[i]] = sorted_feats[k * kBatch + i];
    } else {
      grid.forward(table.data(), px.data(), py.data(), pz.data(), kBatch, feats.data(), kBatch);
    }
    benchmark::DoNotOptimize(feats.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(kBatch) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_HashGridForwardMorton)->ArgsProduct({{16, 19}, {0, 1, 2, 3}})->Unit(benchmark::kMillisecond);

// The paper's decoder 32 -> 32 -> 32 -> out over a tile: forward, then backward with input and
// weight gradients (mapping) or input gradients only (tracking, arg 0).
void BM_MlpForwardBackward(benchmark::State& state) {
  const bool weight_grads = state.range(0) != 0;
  MlpConfig cfg;
  Mlp<float> mlp(cfg);
  Rng rng(4);
  std::vector<float> params(mlp.num_params()), d_params(mlp.num_params(), 0.0f);
  mlp.init_params(params.data(), rng);
  std::vector<float> x(32 * kTile), work(mlp.workspace_size(kTile)), out(kTile), d_out(kTile),
      d_x(32 * kTile), scratch(mlp.scratch_size(kTile));
  for (auto& v : x) v = rng.uniformf() - 0.5f;
  for (auto& v : d_out) v = rng.uniformf() - 0.5f;
  for (auto _ : state) {
    mlp.forward(params.data(), x.data(), kTile, work.data(), out.data());
    mlp.backward(params.data(), x.data(), work.data(), out.data(), d_out.data(), kTile, d_x.data(),
                 weight_grads ? d_params.data() : nullptr, scratch.data());
    benchmark::DoNotOptimize(d_x.data());
    benchmark::DoNotOptimize(d_params.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(kTile) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MlpForwardBackward)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

void BM_MlpForward(benchmark::State& state) {
  MlpConfig cfg;
  Mlp<float> mlp(cfg);
  Rng rng(4);
  std::vector<float> params(mlp.num_params());
  mlp.init_params(params.data(), rng);
  std::vector<float> x(32 * kTile), work(mlp.workspace_size(kTile)), out(kTile);
  for (auto& v : x) v = rng.uniformf() - 0.5f;
  for (auto _ : state) {
    mlp.forward(params.data(), x.data(), kTile, work.data(), out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(static_cast<double>(kTile) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MlpForward)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace unislam::field
