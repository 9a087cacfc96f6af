// Losses and the whole backward chain (double precision): central finite differences of each
// loss term w.r.t. decoder weights, table entries and beta; of the tracking loss w.r.t. the
// camera pose (quaternion + translation through sample positions and ray directions); the
// confidence mask and outlier drop against independent recomputation; empty sets; determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/parallel.h"
#include "core/rng.h"
#include "slam/render/renderer.h"
#include "slam/render/robust_loss.h"
#include "slam/tracking/pose.h"
#include "tests/support/gradient_check.h"

namespace unislam::render {
namespace {

using field::SceneField;
using field::SceneFieldConfig;

SceneFieldConfig test_field_config() {
  SceneFieldConfig c;
  c.bounds_min_m = {-1, -1, -1};
  c.bounds_max_m = {1, 1, 1};
  c.voxel_m = 0.05;  // finest resolution 40
  c.levels = 8;
  c.log2_table_geometry = 12;
  c.log2_table_appearance = 12;
  c.hidden_width = 16;
  c.init_range = 0.5;  // large features, so every path carries a visible gradient
  c.beta_init = 4.0;
  return c;
}

// Camera-frame directions (z = 1) of n pixels and targets.
struct Pixels {
  std::vector<double> dcx, dcy, dcz, r, g, b, depth;
};

Pixels make_pixels(int n, Rng& rng) {
  Pixels p;
  for (int i = 0; i < n; ++i) {
    p.dcx.push_back(rng.uniform(-0.4, 0.4));
    p.dcy.push_back(rng.uniform(-0.3, 0.3));
    p.dcz.push_back(1.0);
    p.r.push_back(rng.uniform());
    p.g.push_back(rng.uniform());
    p.b.push_back(rng.uniform());
    p.depth.push_back(rng.uniform(0.5, 1.2));
  }
  return p;
}

RayBatch<double> make_rays(const PoseParams& pose, const Pixels& px) {
  RayBatch<double> rays;
  const int64_t n = static_cast<int64_t>(px.dcx.size());
  rays.resize(n);
  rays_from_pose(pose, px.dcx.data(), px.dcy.data(), px.dcz.data(), n, &rays);
  rays.r = px.r;
  rays.g = px.g;
  rays.b = px.b;
  rays.depth = px.depth;
  return rays;
}

// A field whose SDF leans positive (free space), so termination probabilities spread over (0, 1)
// instead of saturating at 1.
SceneField<double> uncertain_field(uint64_t seed) {
  SceneField<double> f(test_field_config(), seed);
  const auto& mlp = f.geometry_mlp();
  f.params()[f.geometry_mlp_offset() + mlp.bias_offset(mlp.num_layers() - 1)] = 1.0;
  return f;
}

PoseParams test_pose() {
  PoseParams p;
  const double n = std::sqrt(0.9 * 0.9 + 0.1 * 0.1 + 0.3 * 0.3 + 0.05 * 0.05);
  p.q = {0.9 / n, 0.1 / n, -0.3 / n, 0.05 / n};
  p.t = {0.1, -0.05, -0.6};
  return p;
}

LossConfig only(int term) {
  LossConfig c = LossConfig::mapping();
  c.weights.rgb = term == 0;
  c.weights.depth = term == 1;
  c.weights.center = term == 2;
  c.weights.tail = term == 3;
  c.weights.free_space = term == 4;
  c.pixel_uncertainty_threshold = 1.0;  // every ray confident: the mask cannot flip under perturbation
  return c;
}

// Central differences of the mapping loss `lc` w.r.t. decoder weights, beta and touched rows of
// both encodings (one when shared) against the mapping step's gradients.
// With `some_without_depth`, every third ray has no valid depth (0 or NaN): such a ray's
// importance samples are placed from its stratified pass's weights, which move with the
// parameters (the analytic gradient holds the samples fixed), so that case needs
// `render.n_surface` = 0 to be checked by differences.
void expect_parameter_gradients_match(SceneField<double> field, const LossConfig& lc, const std::string& what,
                                      bool some_without_depth = false, const RenderOptions& ro = {}) {
  Rng rng(8);
  Pixels px = make_pixels(40, rng);
  if (some_without_depth)
    for (int i = 0; i < 40; i += 3) px.depth[i] = (i % 2 == 0) ? 0.0 : std::nan("");
  const RayBatch<double> rays = make_rays(test_pose(), px);
  Renderer<double> renderer(ro);
  const uint64_t seed = 99;
  const StepStats st = renderer.mapping_step(&field, rays, lc, seed);
  ASSERT_GT(st.loss, 0.0);
  const std::vector<double> grads = field.grads();
  // Indices to check: decoder weights, beta, and touched table rows of both grids.
  std::vector<int64_t> idx;
  for (int k = 0; k < 40; ++k) idx.push_back(field.geometry_mlp_offset() + rng.uniform_int(field.geometry_mlp().num_params()));
  for (int k = 0; k < 40; ++k) idx.push_back(field.appearance_mlp_offset() + rng.uniform_int(field.appearance_mlp().num_params()));
  idx.push_back(field.beta_offset());
  const int groups = field.shares_encoding() ? 1 : 2;
  for (int gi = 0; gi < groups; ++gi) {
    const bool geo = gi == 0;
    const field::TouchedRows& touched = geo ? field.geometry_touched() : field.appearance_touched();
    const int64_t off = geo ? field.geometry_grid_offset() : field.appearance_grid_offset();
    const int row = (geo ? field.geometry_grid() : field.appearance_grid()).row_size();
    for (int l = 0; l < touched.num_levels(); ++l) {
      const std::vector<uint32_t> level = touched.level_rows(l);
      for (size_t j = 0; j < level.size(); j += std::max<size_t>(1, level.size() / 3))
        idx.push_back(off + int64_t{level[j]} * row);
    }
  }
  double max_abs = 0;
  for (int64_t k : idx) max_abs = std::max(max_abs, std::abs(grads[k]));
  ASSERT_GT(max_abs, 0.0);
  int nonzero = 0;
  for (int64_t k : idx) nonzero += grads[k] != 0;
  EXPECT_GT(nonzero, 10);
  test::GradientCheckOptions fd;
  fd.indices = idx;
  fd.step = 1e-6;
  fd.relative_step = true;  // h = 1e-6 max(1, |param|)
  fd.abs_tol = 1e-6 * max_abs;
  fd.rel_tol = 1e-5;
  SceneField<double> f = field;  // moved one entry at a time and put back
  const test::GradientCheckResult check = test::check_partials(
      field.num_params(),
      [&](int64_t k, double delta) {
        f.params()[k] = field.params()[k] + delta;
        const double loss = renderer.evaluate_loss(f, rays, lc, seed, false).loss;
        f.params()[k] = field.params()[k];
        return loss;
      },
      [&](int64_t k) { return grads[k]; }, fd, field.params().data());
  EXPECT_TRUE(test::GradientMatches(check)) << what << " param " << check.worst_index;
  EXPECT_EQ(check.checked, static_cast<int64_t>(idx.size()));
}

class LossTermGrad : public ::testing::TestWithParam<int> {};

TEST_P(LossTermGrad, ParametersMatchFiniteDifferences) {
  const int term = GetParam();
  expect_parameter_gradients_match(SceneField<double>(test_field_config(), 21), only(term),
                                   "term " + std::to_string(term));
}

INSTANTIATE_TEST_SUITE_P(Terms, LossTermGrad, ::testing::Values(0, 1, 2, 3, 4));

// The model-design ablation's fields (docs/field.md, "Encodings"): a tri-plane for either decoder
// or both, and one hash grid shared by both decoders (field.decoupled false), where the colour
// term's gradient reaches the geometry grid through the colour decoder too. The colour term
// (through the colour decoder and the weights) and the centre SDF term (geometry only).
struct FieldVariant {
  const char* name;
  field::EncodingKind geo, app;
  bool decoupled;
};
constexpr field::EncodingKind kH = field::EncodingKind::kHash, kT = field::EncodingKind::kTriPlane;
constexpr FieldVariant kVariants[] = {
    {"h-t", kH, kT, true}, {"t-h", kT, kH, true}, {"t-t", kT, kT, true}, {"shared hash", kH, kH, false}};

SceneFieldConfig variant_config(const FieldVariant& v) {
  SceneFieldConfig c = test_field_config();
  c.geometry_encoding = v.geo;
  c.appearance_encoding = v.app;
  c.decoupled = v.decoupled;
  c.triplane_channels = 8;  // 2 x 8 = 16 decoder inputs, as the 8-level hash grid's
  c.triplane_coarse_m = 0.5;
  c.triplane_fine_m = 0.2;
  return c;
}

TEST(Losses, EncodingVariantsParametersMatchFiniteDifferences) {
  for (const FieldVariant& v : kVariants)
    for (int term : {0, 2}) {
      SCOPED_TRACE(std::string(v.name) + ", term " + std::to_string(term));
      const SceneFieldConfig c = variant_config(v);
      SceneField<double> f(c, 21);
      EXPECT_EQ(f.geometry_grid().feature_dim(), 16);
      EXPECT_EQ(f.appearance_grid().feature_dim(), 16);
      expect_parameter_gradients_match(f, only(term), v.name);
    }
}

// With one shared grid the colour decoder's gradient lands in the geometry grid too: against a
// decoupled field whose appearance grid holds the same values, the shared grid's gradient of the
// colour term is the sum of the decoupled geometry and appearance grids' gradients.
TEST(Losses, SharedGridTakesTheColourDecodersGradient) {
  FieldVariant shared = kVariants[3];
  SceneField<double> one(variant_config(shared), 21);
  shared.decoupled = true;
  SceneField<double> two(variant_config(shared), 21);
  // The decoupled field's appearance grid (same layout) holds its geometry grid's values: both
  // fields then compute the same function.
  const int64_t G = two.geometry_grid().num_params();
  ASSERT_EQ(two.appearance_grid().num_params(), G);
  std::copy_n(two.params().begin(), G, two.params().begin() + two.appearance_grid_offset());
  Rng rng(8);
  const RayBatch<double> rays = make_rays(test_pose(), make_pixels(40, rng));
  Renderer<double> renderer;
  renderer.mapping_step(&one, rays, only(0), 99);
  renderer.mapping_step(&two, rays, only(0), 99);
  // The decoupled field: colour gradients split between its geometry grid (weights) and its
  // appearance grid (colour decoder); the shared grid carries both: their sum, entry by entry.
  double max_diff = 0, max_abs = 0;
  for (int64_t i = 0; i < G; ++i) {
    const double want = two.grads()[i] + two.grads()[two.appearance_grid_offset() + i];
    max_diff = std::max(max_diff, std::abs(one.grads()[i] - want));
    max_abs = std::max(max_abs, std::abs(want));
  }
  ASSERT_GT(max_abs, 0.0);
  EXPECT_LE(max_diff, 1e-12 * max_abs);
}

TEST(Losses, TotalMatchesWeightedTermsAndSetDefinitions) {
  SceneField<double> field(test_field_config(), 3);
  Rng rng(1);
  const Pixels px = make_pixels(30, rng);
  const RayBatch<double> rays = make_rays(test_pose(), px);
  Renderer<double> renderer;
  LossConfig lc = LossConfig::mapping();
  lc.pixel_uncertainty_threshold = 1.0;
  const uint64_t seed = 5;
  const StepStats st = renderer.evaluate_loss(field, rays, lc, seed, false);
  EXPECT_NEAR(st.loss, 5 * st.rgb + 0.1 * st.depth + 200 * st.center + 10 * st.tail + 5 * st.fs, 1e-12);
  // Independent recomputation of the depth and colour terms from the rendered rays.
  RayRenders<double> out;
  renderer.render_rays(field, rays, &out, &seed);
  double dep = 0, rgb = 0;
  for (int i = 0; i < 30; ++i) {
    dep += (out.depth[i] - px.depth[i]) * (out.depth[i] - px.depth[i]);
    rgb += (out.r[i] - px.r[i]) * (out.r[i] - px.r[i]) + (out.g[i] - px.g[i]) * (out.g[i] - px.g[i]) +
           (out.b[i] - px.b[i]) * (out.b[i] - px.b[i]);
  }
  EXPECT_NEAR(st.depth, dep / 30, 1e-12);
  EXPECT_NEAR(st.rgb, rgb / 90, 1e-12);
  EXPECT_EQ(st.depth_rays, 30);
  EXPECT_GT(st.center_samples, 0);
  EXPECT_GT(st.tail_samples, 0);
  EXPECT_GT(st.fs_samples, 0);
  EXPECT_LE(st.center_samples + st.tail_samples + st.fs_samples, 30 * 42);
}

TEST(Losses, ConfidenceMaskSelectsRaysByUncertainty) {
  SceneField<double> field = uncertain_field(4);
  Rng rng(2);
  const Pixels px = make_pixels(60, rng);
  const RayBatch<double> rays = make_rays(test_pose(), px);
  Renderer<double> renderer;
  const uint64_t seed = 6;
  RayRenders<double> out;
  renderer.render_rays(field, rays, &out, &seed);
  std::vector<double> bm = out.beta_m;
  std::nth_element(bm.begin(), bm.begin() + 30, bm.end());
  LossConfig lc = LossConfig::tracking();
  lc.drop_depth_outliers = false;
  lc.pixel_uncertainty_threshold = bm[30];
  const StepStats st = renderer.evaluate_loss(field, rays, lc, seed, true);
  int64_t conf = 0;
  double dep = 0, rgb = 0;
  for (int i = 0; i < 60; ++i) {
    if (out.beta_m[i] > lc.pixel_uncertainty_threshold) continue;
    ++conf;
    dep += (out.depth[i] - px.depth[i]) * (out.depth[i] - px.depth[i]);
    rgb += (out.r[i] - px.r[i]) * (out.r[i] - px.r[i]) + (out.g[i] - px.g[i]) * (out.g[i] - px.g[i]) +
           (out.b[i] - px.b[i]) * (out.b[i] - px.b[i]);
  }
  ASSERT_GT(conf, 10);
  ASSERT_LT(conf, 60);
  EXPECT_EQ(st.confident_rays, conf);
  EXPECT_EQ(st.masked_rays, 60 - conf);  // every unconfident ray leaves the tracking loss
  EXPECT_EQ(st.depth_rays, conf);
  EXPECT_EQ(st.rgb_rays, conf);  // tracking reweights colour too
  EXPECT_NEAR(st.depth, dep / conf, 1e-12);
  EXPECT_NEAR(st.rgb, rgb / (3 * conf), 1e-12);
  double mean_bm = 0;
  for (double v : out.beta_m) mean_bm += v;
  EXPECT_NEAR(st.mean_pixel_uncertainty, mean_bm / 60, 1e-12);
  // Mapping leaves colour unmasked (YYN).
  LossConfig lm = LossConfig::mapping();
  lm.pixel_uncertainty_threshold = lc.pixel_uncertainty_threshold;
  const StepStats sm = renderer.evaluate_loss(field, rays, lm, seed, false);
  EXPECT_EQ(sm.rgb_rays, 60);
  EXPECT_EQ(sm.depth_rays, conf);
  EXPECT_EQ(sm.masked_rays, 60 - conf);  // out of the depth and SDF terms, colour kept
  // No reweighting: nothing is masked, whatever the confidence.
  LossConfig none = lc;
  none.reweight = {false, false, false};
  EXPECT_EQ(renderer.evaluate_loss(field, rays, none, seed, true).masked_rays, 0);
}

TEST(Losses, EmptySetsGiveZeroNotNaN) {
  SceneField<double> field = uncertain_field(5);
  Rng rng(3);
  Pixels px = make_pixels(20, rng);
  Renderer<double> renderer;
  // Nothing confident: tracking loss is exactly 0 and so are its gradients.
  LossConfig lc = LossConfig::tracking();
  lc.pixel_uncertainty_threshold = 0.0;
  RayBatch<double> rays = make_rays(test_pose(), px);
  RayGrads<double> rg;
  StepStats st = renderer.tracking_step(field, rays, lc, 1, &rg);
  EXPECT_EQ(st.loss, 0.0);
  for (double v : rg.d_ox) EXPECT_EQ(v, 0.0);
  // No valid depth at all: tracking skips every ray; mapping keeps colour only.
  for (auto& d : px.depth) d = 0.0;
  rays = make_rays(test_pose(), px);
  st = renderer.tracking_step(field, rays, LossConfig::tracking(), 1, &rg);
  EXPECT_EQ(st.loss, 0.0);
  EXPECT_EQ(st.valid_depth_rays, 0);
  st = renderer.mapping_step(&field, rays, LossConfig::mapping(), 1);
  EXPECT_TRUE(std::isfinite(st.loss));
  EXPECT_GT(st.rgb, 0.0);
  EXPECT_EQ(st.depth, 0.0);
  EXPECT_EQ(st.center_samples + st.tail_samples + st.fs_samples, 0);
  double gsum = 0;
  for (double g : field.grads()) {
    ASSERT_TRUE(std::isfinite(g));
    gsum += std::abs(g);
  }
  EXPECT_GT(gsum, 0.0);
  EXPECT_EQ(field.geometry_touched().count() > 0, true);  // colour flows into geometry (weights)
}

TEST(Losses, TrackingDropsDepthOutliers) {
  SceneField<double> field(test_field_config(), 6);
  Rng rng(4);
  Pixels px = make_pixels(30, rng);
  px.depth[7] = 40.0;  // residual far above 10x the median
  const RayBatch<double> rays = make_rays(test_pose(), px);
  Renderer<double> renderer;
  LossConfig lc = LossConfig::tracking();
  lc.pixel_uncertainty_threshold = 1.0;
  const StepStats st = renderer.evaluate_loss(field, rays, lc, 2, true);
  EXPECT_EQ(st.dropped_rays, 1);
  EXPECT_EQ(st.depth_rays, 29);
}

// The pose gradient of a tracking step (its ray gradients `rg` through pose_backward, into *dq
// and *dt) against central differences of the tracking loss in q and t; returns the gradient's
// largest entry (the tolerance's scale).
double expect_pose_gradient_matches(const SceneField<double>& field, Renderer<double>& renderer, const Pixels& px,
                                    const PoseParams& pose, const LossConfig& lc, uint64_t seed,
                                    const RayGrads<double>& rg, std::array<double, 4>* dq, std::array<double, 3>* dt) {
  const int64_t n = static_cast<int64_t>(px.dcx.size());
  pose_backward(pose, px.dcx.data(), px.dcy.data(), px.dcz.data(), rg, 0, n, dq, dt);
  double scale = 0;
  for (double v : *dq) scale = std::max(scale, std::abs(v));
  for (double v : *dt) scale = std::max(scale, std::abs(v));
  EXPECT_GT(scale, 0.0);
  // Entries 0-3: q, 4-6: t.
  test::GradientCheckOptions fd;
  fd.step = 1e-6;
  fd.abs_tol = 2e-3 * scale;
  const test::GradientCheckResult check = test::check_partials(
      7,
      [&](int64_t k, double delta) {
        PoseParams p = pose;
        (k < 4 ? p.q[k] : p.t[k - 4]) += delta;
        return renderer.evaluate_loss(field, make_rays(p, px), lc, seed, true).loss;
      },
      [&](int64_t k) { return k < 4 ? (*dq)[k] : (*dt)[k - 4]; }, fd);
  EXPECT_TRUE(test::GradientMatches(check)) << (check.worst_index < 4 ? "q " : "t ") << check.worst_index % 4;
  return scale;
}

// Also through the tri-plane's spatial Jacobian (t-t) and a shared grid.
TEST(Losses, PoseChainMatchesFiniteDifferences) {
  for (const auto& [name, cfg] : {std::pair{"h-h", test_field_config()}, std::pair{"t-t", variant_config(kVariants[2])},
                                  std::pair{"shared hash", variant_config(kVariants[3])}}) {
    SCOPED_TRACE(name);
    SceneField<double> field(cfg, 7);
    Rng rng(5);
    const Pixels px = make_pixels(50, rng);
    const PoseParams pose = test_pose();
    Renderer<double> renderer;
    LossConfig lc = LossConfig::tracking();
    lc.pixel_uncertainty_threshold = 1.0;
    const uint64_t seed = 17;
    RayBatch<double> rays = make_rays(pose, px);
    RayGrads<double> rg;
    const StepStats st = renderer.tracking_step(field, rays, lc, seed, &rg);
    ASSERT_GT(st.loss, 0.0);
    std::array<double, 4> dq;
    std::array<double, 3> dt;
    const double scale = expect_pose_gradient_matches(field, renderer, px, pose, lc, seed, rg, &dq, &dt);
    // The normalisation makes the loss invariant to the quaternion's scale: d L / d q . q = 0.
    EXPECT_NEAR(dq[0] * pose.q[0] + dq[1] * pose.q[1] + dq[2] * pose.q[2] + dq[3] * pose.q[3], 0.0, 1e-9 * scale);
    // The mapping step's ray gradients (bundle adjustment) equal the tracking ones for the same
    // loss configuration.
    RayGrads<double> rg_map;
    SceneField<double> f2 = field;
    LossConfig lm = lc;
    renderer.mapping_step(&f2, rays, lm, seed, &rg_map);
    // Mapping counts invalid-depth rays for colour, tracking does not; all rays are valid here.
    for (int64_t i = 0; i < rays.size(); ++i) EXPECT_NEAR(rg_map.d_dx[i], rg.d_dx[i], 1e-12 * (1 + std::abs(rg.d_dx[i])));
  }
}

// 40 pixels, the even ones without valid depth (0 or NaN, alternately).
Pixels pixels_half_without_depth() {
  Rng rng(13);
  Pixels px = make_pixels(40, rng);
  for (int i = 0; i < 40; i += 2) px.depth[i] = (i % 4 == 0) ? 0.0 : std::nan("");
  return px;
}

// tracking.rays_without_depth: a tracking ray without valid depth takes the colour loss (its
// samples to the box exit, as mapping draws them) and nothing else; off, it takes no loss at all.
// Oracles: the rendered colours of the same samples, the mapping step's ray gradients (mapping
// always gives such rays L_rgb) and central finite differences of the pose.
TEST(Losses, TrackingRaysWithoutDepthTakeOnlyTheColourLoss) {
  SceneField<double> field(test_field_config(), 12);
  const Pixels px = pixels_half_without_depth();
  const PoseParams pose = test_pose();
  const RayBatch<double> rays = make_rays(pose, px);
  Renderer<double> renderer;
  const uint64_t seed = 21;
  LossConfig lc = LossConfig::tracking();
  lc.pixel_uncertainty_threshold = 1.0;  // every ray confident: the sets are the depth-validity ones
  lc.drop_depth_outliers = false;
  RayGrads<double> off_grads;
  const StepStats off = renderer.tracking_step(field, rays, lc, seed, &off_grads);
  EXPECT_EQ(off.rgb_rays, 20);
  EXPECT_EQ(off.depth_rays, 20);
  for (int i = 0; i < 40; i += 2) EXPECT_EQ(off_grads.d_ox[i], 0.0) << i;

  lc.tracking_rays_without_depth = true;
  RayGrads<double> on_grads;
  const StepStats on = renderer.tracking_step(field, rays, lc, seed, &on_grads);
  EXPECT_EQ(on.rgb_rays, 40);
  EXPECT_EQ(on.depth_rays, 20);
  EXPECT_EQ(on.center_samples + on.tail_samples + on.fs_samples,
            off.center_samples + off.tail_samples + off.fs_samples);  // no SDF sample of a colour-only ray
  RayRenders<double> out;
  renderer.render_rays(field, rays, &out, &seed);
  double rgb = 0, bm = 0;
  for (int i = 0; i < 40; ++i) {
    rgb += (out.r[i] - px.r[i]) * (out.r[i] - px.r[i]) + (out.g[i] - px.g[i]) * (out.g[i] - px.g[i]) +
           (out.b[i] - px.b[i]) * (out.b[i] - px.b[i]);
    bm += out.beta_m[i];
  }
  EXPECT_NEAR(on.rgb, rgb / 120, 1e-12);
  EXPECT_NEAR(on.mean_pixel_uncertainty, bm / 40, 1e-12);
  double colour_only_grad = 0;
  for (int i = 0; i < 40; i += 2) colour_only_grad += std::abs(on_grads.d_ox[i]) + std::abs(on_grads.d_dx[i]);
  EXPECT_GT(colour_only_grad, 0.0);
  // The same loss configuration in mapping gives the same ray gradients.
  RayGrads<double> map_grads;
  SceneField<double> f2 = field;
  renderer.mapping_step(&f2, rays, lc, seed, &map_grads);
  for (int64_t i = 0; i < rays.size(); ++i) {
    EXPECT_NEAR(map_grads.d_dx[i], on_grads.d_dx[i], 1e-12 * (1 + std::abs(on_grads.d_dx[i]))) << i;
    EXPECT_NEAR(map_grads.d_oz[i], on_grads.d_oz[i], 1e-12 * (1 + std::abs(on_grads.d_oz[i]))) << i;
  }
  // The pose chain through the colour-only rays against central differences.
  std::array<double, 4> dq;
  std::array<double, 3> dt;
  expect_pose_gradient_matches(field, renderer, px, pose, lc, seed, on_grads, &dq, &dt);
}

// mapping.rgb_weight_without_depth: the colour error of a mapping ray without valid depth is
// weighted by w in L_rgb (the mean still over every colour ray); at w = 0 such a ray takes no loss
// and no gradient. Oracles: the rendered colours of the same samples, and central finite
// differences of the weighted loss.
TEST(Losses, MappingColourWeightOfRaysWithoutDepth) {
  SceneField<double> field(test_field_config(), 12);
  const Pixels px = pixels_half_without_depth();
  const PoseParams pose = test_pose();
  const RayBatch<double> rays = make_rays(pose, px);
  Renderer<double> renderer;
  uint64_t seed = 21;
  RayRenders<double> out;
  renderer.render_rays(field, rays, &out, &seed);
  double e_valid = 0, e_missing = 0;
  for (int i = 0; i < 40; ++i) {
    const double e = (out.r[i] - px.r[i]) * (out.r[i] - px.r[i]) + (out.g[i] - px.g[i]) * (out.g[i] - px.g[i]) +
                     (out.b[i] - px.b[i]) * (out.b[i] - px.b[i]);
    (i % 2 == 0 ? e_missing : e_valid) += e;
  }
  ASSERT_GT(e_missing, 0.0);
  LossConfig lc = LossConfig::mapping();
  lc.pixel_uncertainty_threshold = 1.0;  // every ray confident
  for (double w : {1.0, 0.3, 0.0}) {
    lc.rgb_weight_without_depth = w;
    SceneField<double> f = field;
    RayGrads<double> g;
    const StepStats st = renderer.mapping_step(&f, rays, lc, seed, &g);
    const int rgb_rays = w > 0 ? 40 : 20;
    EXPECT_EQ(st.rgb_rays, rgb_rays) << "w " << w;
    EXPECT_NEAR(st.rgb, (e_valid + w * e_missing) / (3.0 * rgb_rays), 1e-12) << "w " << w;
    double missing_grad = 0;
    for (int i = 0; i < 40; i += 2) missing_grad += std::abs(g.d_ox[i]) + std::abs(g.d_dx[i]);
    if (w > 0)
      EXPECT_GT(missing_grad, 0.0) << "w " << w;
    else
      EXPECT_EQ(missing_grad, 0.0);
  }
  LossConfig rgb_only = only(0);
  rgb_only.rgb_weight_without_depth = 0.3;
  RenderOptions stratified_only;
  stratified_only.n_surface = 0;  // fixed sample positions (see expect_parameter_gradients_match)
  expect_parameter_gradients_match(SceneField<double>(test_field_config(), 21), rgb_only,
                                   "rgb, weight 0.3 without depth", true, stratified_only);
  lc.rgb_weight_without_depth = 1.5;
  EXPECT_FALSE(lc.Check().ok());
}

// Bundle adjustment with some poses fixed: rays not flagged in pose_rays get zero gradients,
// flagged rays exactly those of a run that flags every ray, and the parameter gradients do not
// depend on the flags.
TEST(Losses, PoseRayFlagsSelectWhichRaysGetGradients) {
  SceneField<double> field(test_field_config(), 9);
  Rng rng(8);
  const Pixels px = make_pixels(80, rng);
  const RayBatch<double> rays = make_rays(test_pose(), px);
  LossConfig lc = LossConfig::mapping();
  lc.pixel_uncertainty_threshold = 1.0;
  std::vector<uint8_t> flags(rays.size(), 0);
  for (int64_t i = 0; i < rays.size(); ++i) flags[i] = (i / 20) % 2;  // runs of 20: off, on, ...
  Renderer<double> renderer;
  SceneField<double> fa = field, fb = field;
  RayGrads<double> all, some;
  renderer.mapping_step(&fa, rays, lc, 5, &all);
  renderer.mapping_step(&fb, rays, lc, 5, &some, flags.data());
  int nonzero = 0;
  for (int64_t i = 0; i < rays.size(); ++i) {
    const double g[6] = {some.d_ox[i], some.d_oy[i], some.d_oz[i], some.d_dx[i], some.d_dy[i], some.d_dz[i]};
    const double a[6] = {all.d_ox[i], all.d_oy[i], all.d_oz[i], all.d_dx[i], all.d_dy[i], all.d_dz[i]};
    for (int k = 0; k < 6; ++k) {
      if (flags[i])
        EXPECT_EQ(g[k], a[k]) << "ray " << i;
      else
        EXPECT_EQ(g[k], 0.0) << "ray " << i;
      nonzero += a[k] != 0.0;
    }
  }
  EXPECT_GT(nonzero, 0);
  for (size_t k = 0; k < fa.grads().size(); ++k) ASSERT_EQ(fa.grads()[k], fb.grads()[k]) << k;
}

TEST(Losses, DeterministicForAnyThreadCount) {
  Rng rng(6);
  const Pixels px = make_pixels(300, rng);
  const RayBatch<double> rays = make_rays(test_pose(), px);
  std::vector<double> g1, g2;
  for (int threads : {1, 2}) {
    set_num_threads(threads);
    SceneField<double> field(test_field_config(), 8);
    Renderer<double> renderer;
    renderer.mapping_step(&field, rays, LossConfig::mapping(), 3);
    (threads == 1 ? g1 : g2) = field.grads();
  }
  set_num_threads(0);
  ASSERT_EQ(g1.size(), g2.size());
  for (size_t k = 0; k < g1.size(); ++k) ASSERT_EQ(g1[k], g2[k]) << k;
}

}  // namespace
}  // namespace unislam::render

namespace unislam::render {
namespace {

// LossConfig::huber_depth / huber_rgb (tracking.huber_*): the pose gradient of the Huber form
// against central differences with residuals on both sides of the thresholds; thresholds above
// every residual give the squared loss bit for bit; and each Huber term is at most its square
// (rho(e) <= e^2, equality below the threshold), so the total drops when residuals exceed it.
TEST(Losses, HuberTrackingTermsMatchFiniteDifferencesAndBoundTheSquare) {
  SceneField<double> field(test_field_config(), 21);
  Rng rng(22);
  Pixels px = make_pixels(50, rng);
  for (int i = 0; i < 50; i += 5) px.depth[i] += 0.3;  // some large depth residuals
  const PoseParams pose = test_pose();
  Renderer<double> renderer;
  LossConfig plain = LossConfig::tracking();
  plain.pixel_uncertainty_threshold = 1.0;
  plain.drop_depth_outliers = false;  // the Huber form alone bounds their pull
  const uint64_t seed = 23;
  const StepStats sq = renderer.evaluate_loss(field, make_rays(pose, px), plain, seed, true);
  ASSERT_GT(sq.depth, 0.0);
  ASSERT_GT(sq.rgb, 0.0);

  LossConfig wide = plain;
  wide.huber_depth = 1e3;
  wide.huber_rgb = 1e3;
  const StepStats same = renderer.evaluate_loss(field, make_rays(pose, px), wide, seed, true);
  EXPECT_EQ(same.loss, sq.loss);

  LossConfig hub = plain;
  hub.huber_depth = 0.05;  // below the 0.3 m residuals, above most of the others
  hub.huber_rgb = 0.1;
  const StepStats h = renderer.evaluate_loss(field, make_rays(pose, px), hub, seed, true);
  EXPECT_LT(h.depth, sq.depth);
  EXPECT_LE(h.rgb, sq.rgb);
  EXPECT_EQ(h.center, sq.center);  // the SDF terms are not touched
  RayBatch<double> rays = make_rays(pose, px);
  RayGrads<double> rg;
  renderer.tracking_step(field, rays, hub, seed, &rg);
  std::array<double, 4> dq;
  std::array<double, 3> dt;
  expect_pose_gradient_matches(field, renderer, px, pose, hub, seed, rg, &dq, &dt);
}

TEST(Losses, HuberFormAndHalfSlopeFollowTheirDefinition) {
  // rho(e) = e^2 inside, 2 d |e| - d^2 outside; rho'(e) / 2 = e inside, d sign(e) outside;
  // continuous at |e| = d; d = 0 is the square.
  EXPECT_DOUBLE_EQ(huber_value(0.3, 0.5), 0.09);
  EXPECT_DOUBLE_EQ(huber_value(-2.0, 0.5), 2 * 0.5 * 2.0 - 0.25);
  EXPECT_DOUBLE_EQ(huber_half_slope(-2.0, 0.5), -0.5);
  EXPECT_DOUBLE_EQ(huber_half_slope(0.3, 0.5), 0.3);
  EXPECT_NEAR(huber_value(0.5 + 1e-12, 0.5), 0.25, 1e-11);
  EXPECT_DOUBLE_EQ(huber_value(7.0, 0.0), 49.0);
  EXPECT_DOUBLE_EQ(huber_half_slope(7.0, 0.0), 7.0);
  const double e = 1.7, d = 0.4, step = 1e-6;
  EXPECT_NEAR((huber_value(e + step, d) - huber_value(e - step, d)) / (2 * step), 2 * huber_half_slope(e, d), 1e-8);
}

}  // namespace
}  // namespace unislam::render
