// Scene field: layout of the flat buffer, bounds normalisation, queries against the parts, and
// the state file (round trip with optimiser, and every kind of bad file -> Status error).
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "core/fileutil.h"
#include "slam/field/scene_field.h"
#include "tests/support/temp_dir.h"

namespace unislam::field {
namespace {

SceneFieldConfig small_config() {
  SceneFieldConfig c;
  c.bounds_min_m = {-1.0, -0.5, 0.0};
  c.bounds_max_m = {1.0, 0.5, 2.0};
  c.voxel_m = 0.05;
  c.log2_table_geometry = 12;
  c.log2_table_appearance = 13;
  return c;
}

TEST(SceneField, LayoutAndInit) {
  SceneField<float> f(small_config(), 1);
  EXPECT_EQ(f.geometry_grid().config().finest_resolution, 40);  // ceil(2.0 / 0.05)
  EXPECT_EQ(f.geometry_grid().config().log2_table_size, 12);
  EXPECT_EQ(f.appearance_grid().config().log2_table_size, 13);
  EXPECT_EQ(f.geometry_mlp().config().output_dim, 1);
  EXPECT_EQ(f.appearance_mlp().config().output_dim, 3);
  EXPECT_EQ(f.appearance_grid_offset(), f.geometry_grid().num_params());
  EXPECT_EQ(f.num_params(), static_cast<int64_t>(f.params().size()));
  EXPECT_EQ(f.beta(), 10.0f);
  for (int64_t i = 0; i < f.geometry_mlp_offset(); ++i) ASSERT_LE(std::abs(f.params()[i]), 1e-4f);
  SceneField<float> g(small_config(), 1), h(small_config(), 2);
  EXPECT_EQ(f.params(), g.params());  // seeded
  EXPECT_NE(f.params(), h.params());
}

TEST(SceneField, QueriesMatchComposedParts) {
  SceneField<double> f(small_config(), 3);
  const int n = 50;
  std::vector<double> x(n), y(n), z(n), sdf(n), rgb(3 * n);
  Rng rng(2);
  for (int i = 0; i < n; ++i) x[i] = rng.uniform(-1, 1), y[i] = rng.uniform(-0.5, 0.5), z[i] = rng.uniform(0, 2);
  f.query_sdf(x.data(), y.data(), z.data(), n, sdf.data());
  f.query_color(x.data(), y.data(), z.data(), n, rgb.data());
  for (int i = 0; i < n; ++i) {
    double p[3] = {(x[i] + 1) / 2, (y[i] + 0.5) / 1, z[i] / 2};
    std::vector<double> feats(32), work(64), out(3);
    f.geometry_grid().forward(f.params().data(), &p[0], &p[1], &p[2], 1, feats.data(), 1);
    f.geometry_mlp().forward(f.params().data() + f.geometry_mlp_offset(), feats.data(), 1, work.data(), out.data());
    EXPECT_NEAR(sdf[i], out[0] * 0.06, 1e-12);
    f.appearance_grid().forward(f.params().data() + f.appearance_grid_offset(), &p[0], &p[1], &p[2], 1, feats.data(), 1);
    f.appearance_mlp().forward(f.params().data() + f.appearance_mlp_offset(), feats.data(), 1, work.data(), out.data());
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(rgb[c * n + i], out[c], 1e-12);
      EXPECT_GT(rgb[c * n + i], 0.0);
      EXPECT_LT(rgb[c * n + i], 1.0);
    }
  }
}

TEST(SceneField, SaveLoadRoundTripWithOptimizer) {
  const test::TempDir tmp;
  const std::string& dir = tmp.path();
  SceneField<float> f(small_config(), 4);
  FieldOptimizer<float> opt(f, FieldOptimizerConfig());
  // One optimiser step with some gradient so the state is non-trivial.
  f.grads()[f.geometry_mlp_offset() + 3] = 0.5f;
  f.grads()[5] = 1.0f;
  f.geometry_touched().mark(2);
  opt.step(&f);
  const std::string path = dir + "/field.bin";
  ASSERT_TRUE(save_field_state(path, f, &opt).ok());
  SceneField<float> g;
  FieldOptimizer<float> opt2;
  const Status s = load_field_state(path, &g, &opt2);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(f.params(), g.params());
  // Same state: one more identical step gives identical parameters.
  f.grads()[7] = 0.25f;
  g.grads()[7] = 0.25f;
  for (auto* fld : {&f, &g}) {
    fld->geometry_touched().mark(3);
  }
  opt.step(&f);
  opt2.step(&g);
  EXPECT_EQ(f.params(), g.params());
  // Field-only save/load.
  ASSERT_TRUE(f.save(dir + "/f2.bin").ok());
  Result<SceneField<float>> h = SceneField<float>::load(dir + "/f2.bin");
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_EQ(h->params(), f.params());
}

// The optimiser's finiteness test reads exactly what its step would read: the touched rows of
// both grids, the decoders and beta; discard drops those gradients and leaves parameters and
// state alone, so a skipped step leaves no trace.
TEST(SceneField, NonFiniteGradientsAreDetectedWhereTheStepReadsAndDiscarded) {
  SceneField<float> f(small_config(), 6);
  FieldOptimizer<float> opt(f, FieldOptimizerConfig());
  const int F = f.config().features_per_level;
  auto state = [&] {
    std::ostringstream os;
    opt.write(os);
    return os.str();
  };
  const std::string state0 = state();
  const std::vector<float> params0 = f.params();
  EXPECT_TRUE(opt.gradients_finite(f));  // all zero
  // An untouched grid row is not read by the step: a NaN there does not count.
  f.grads()[f.appearance_grid_offset() + 9 * F] = NAN;
  EXPECT_TRUE(opt.gradients_finite(f));
  f.grads()[f.appearance_grid_offset() + 9 * F] = 0.f;
  for (const float bad : {NAN, INFINITY, -INFINITY}) {
    // A touched row of either grid.
    for (const bool geometry : {true, false}) {
      const int64_t offset = geometry ? f.geometry_grid_offset() : f.appearance_grid_offset();
      TouchedRows& touched = geometry ? f.geometry_touched() : f.appearance_touched();
      f.grads()[offset + 4 * F] = 0.5f;
      touched.mark(4);
      f.grads()[offset + 9 * F + F - 1] = bad;
      touched.mark(9);
      EXPECT_FALSE(opt.gradients_finite(f)) << bad << (geometry ? " geometry" : " appearance");
      opt.discard(&f);
      EXPECT_EQ(touched.count(), 0);
      EXPECT_EQ(f.grads()[offset + 4 * F], 0.f);
      EXPECT_EQ(f.grads()[offset + 9 * F + F - 1], 0.f);
      EXPECT_TRUE(opt.gradients_finite(f));
    }
    // A word of the touched set with every row marked is read as one run: a NaN in any of its
    // rows counts, one just past it (row 128, unmarked) does not.
    for (const bool geometry : {true, false}) {
      const int64_t offset = geometry ? f.geometry_grid_offset() : f.appearance_grid_offset();
      TouchedRows& touched = geometry ? f.geometry_touched() : f.appearance_touched();
      for (uint32_t r = 64; r < 128; ++r) touched.mark(r);
      f.grads()[offset + 128 * F] = bad;
      EXPECT_TRUE(opt.gradients_finite(f)) << bad << (geometry ? " geometry" : " appearance");
      for (const int64_t r : {64, 100, 127}) {
        f.grads()[offset + r * F + F - 1] = bad;
        EXPECT_FALSE(opt.gradients_finite(f)) << bad << " row " << r;
        f.grads()[offset + r * F + F - 1] = 0.f;
      }
      f.grads()[offset + 128 * F] = 0.f;
      opt.discard(&f);
    }
    // A decoder weight and beta.
    for (const int64_t i : {f.geometry_mlp_offset() + 2, f.appearance_mlp_offset(), f.beta_offset()}) {
      f.grads()[i] = bad;
      EXPECT_FALSE(opt.gradients_finite(f)) << i;
      opt.discard(&f);
      EXPECT_EQ(f.grads()[i], 0.f);
    }
  }
  for (float g : f.grads()) ASSERT_EQ(g, 0.f);
  EXPECT_EQ(f.params(), params0);
  EXPECT_EQ(state(), state0);
}

// Gradients on a few rows of both grids, the decoders and beta (as a backward pass leaves them),
// scaled by `scale` so that successive steps see different gradients.
void put_gradients(SceneField<float>* f, float scale) {
  const int F = f->config().features_per_level;
  for (int r : {1, 4, 9}) {
    for (int k = 0; k < F; ++k) {
      f->grads()[f->geometry_grid_offset() + r * F + k] = scale * (0.1f * r + 0.01f * k);
      f->grads()[f->appearance_grid_offset() + r * F + k] = -scale * 0.2f * (r + k);
    }
    f->geometry_touched().mark(r);
    f->appearance_touched().mark(r);
  }
  f->grads()[f->geometry_mlp_offset() + 3] = scale * 0.5f;
  f->grads()[f->appearance_mlp_offset() + 7] = -scale * 0.3f;
  f->grads()[f->beta_offset()] = scale * 0.05f;
}

// mapping.field_optimizer = per_call: torch Adam's betas and eps, and every mapping call
// (begin_call) starts from zero moments and step counts, so the first step of a second call is
// exactly the first step of a fresh optimiser on the same parameters and gradient; the persistent
// optimiser's is not. The per-call state still round-trips through the checkpoint file.
TEST(SceneField, PerCallOptimizerStartsEveryMappingCallFresh) {
  FieldOptimizerConfig per_call;
  per_call.grids.lr = 0.05;
  per_call.use_per_call_adam();
  EXPECT_TRUE(per_call.reset_each_call);
  EXPECT_EQ(per_call.grids.lr, 0.05);  // learning rates stay
  for (const AdamGroupConfig* g : {&per_call.grids, &per_call.decoders, &per_call.beta}) {
    EXPECT_EQ(g->beta1, 0.9);
    EXPECT_EQ(g->beta2, 0.999);
    EXPECT_EQ(g->eps, 1e-8);
  }
  EXPECT_FALSE(FieldOptimizerConfig().reset_each_call);
  for (const bool reset : {true, false}) {
    const FieldOptimizerConfig cfg = reset ? per_call : FieldOptimizerConfig();
    SceneField<float> f(small_config(), 8);
    FieldOptimizer<float> opt(f, cfg);
    // Call 1: three steps.
    opt.begin_call();
    for (int k = 1; k <= 3; ++k) {
      put_gradients(&f, static_cast<float>(k));
      opt.step(&f);
    }
    // Call 2, first step, against a fresh optimiser from the same parameters.
    SceneField<float> g = f;
    FieldOptimizer<float> fresh(g, cfg);
    opt.begin_call();
    fresh.begin_call();
    put_gradients(&f, -2.0f);
    put_gradients(&g, -2.0f);
    opt.step(&f);
    fresh.step(&g);
    if (reset) {
      EXPECT_EQ(f.params(), g.params());
    } else {
      EXPECT_NE(f.params(), g.params());  // the persistent moments carry over
    }
  }
  // Round trip of the per-call state: the next step after loading equals the one without.
  const test::TempDir tmp;
  SceneField<float> f(small_config(), 9);
  FieldOptimizer<float> opt(f, per_call);
  opt.begin_call();
  put_gradients(&f, 1.0f);
  opt.step(&f);
  ASSERT_TRUE(save_field_state(tmp.path() + "/state.bin", f, &opt).ok());
  SceneField<float> g;
  FieldOptimizer<float> loaded(f, per_call);
  ASSERT_TRUE(load_field_state(tmp.path() + "/state.bin", &g, &loaded).ok());
  put_gradients(&f, 0.5f);
  put_gradients(&g, 0.5f);
  opt.step(&f);
  loaded.step(&g);
  EXPECT_EQ(f.params(), g.params());
}

TEST(SceneField, BadFilesGiveErrors) {
  const test::TempDir tmp;
  const std::string& dir = tmp.path();
  SceneField<float> f(small_config(), 5);
  const std::string path = dir + "/field.bin";
  ASSERT_TRUE(f.save(path).ok());
  const std::string good = read_file(path).value();
  auto expect_error = [&](const std::string& bytes, const std::string& what) {
    const std::string p = dir + "/bad.bin";
    ASSERT_TRUE(write_file_atomic(p, bytes).ok());
    Result<SceneField<float>> r = SceneField<float>::load(p);
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_NE(r.status().message().find(p), std::string::npos) << r.status().message();
  };
  expect_error("", "empty");
  expect_error("hello world, not a field state file at all......", "magic");
  expect_error(good.substr(0, good.size() - 10), "truncated");
  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 0x40;
  expect_error(flipped, "checksum");
  std::string version = good;
  version[8] = 9;
  expect_error(version, "version");
  EXPECT_FALSE(SceneField<float>::load(dir + "/missing.bin").ok());
  // Double state read as float.
  SceneField<double> d(small_config(), 5);
  ASSERT_TRUE(d.save(dir + "/d.bin").ok());
  EXPECT_FALSE(SceneField<float>::load(dir + "/d.bin").ok());
}

TEST(SceneField, ConfigValidationNamesTheKey) {
  SceneFieldConfig c = small_config();
  c.bounds_max_m[1] = c.bounds_min_m[1];
  EXPECT_NE(c.Check().message().find("bounds"), std::string::npos);
  c = small_config();
  c.voxel_m = 0;
  EXPECT_NE(c.Check().message().find("voxel"), std::string::npos);
  c = small_config();
  c.log2_table_geometry = 40;
  EXPECT_FALSE(c.Check().ok());
  EXPECT_TRUE(small_config().Check().ok());
}

}  // namespace
}  // namespace unislam::field
