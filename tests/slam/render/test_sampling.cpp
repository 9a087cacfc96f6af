// Ray sampling: sizes, ranges, ordering, jitter reproducibility, the surface band, the
// invalid-depth second pass concentrating where the weights are, and ray-box exits.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "slam/render/sampling.h"

namespace unislam::render {
namespace {

TEST(Sampling, DepthGuidedRangesAndOrder) {
  RenderOptions cfg;
  const int S = cfg.samples_per_ray();
  EXPECT_EQ(S, 42);
  const double d = 2.0;
  std::vector<double> t(S), t2(S), t3(S);
  Rng a(5), b(5), c(6);
  sample_depth_guided(cfg, d, &a, t.data());
  sample_depth_guided(cfg, d, &b, t2.data());
  sample_depth_guided(cfg, d, &c, t3.data());
  EXPECT_EQ(t, t2);
  EXPECT_NE(t, t3);
  EXPECT_TRUE(std::is_sorted(t.begin(), t.end()));
  int band = 0;
  for (double v : t) {
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, 1.2 * d + 1e-12);
    band += std::abs(v - d) <= 1.5 * 0.06 + 1e-12;
  }
  EXPECT_GE(band, 10);  // the N_imp surface samples (plus stratified ones that fall there)
  // Without jitter the stratified samples sit at the bin centres.
  std::vector<double> tc(S);
  sample_depth_guided(cfg, d, nullptr, tc.data());
  EXPECT_NEAR(tc[0], 1.2 * d / 32 * 0.5, 1e-12);
}

TEST(Sampling, SecondPassFollowsTheWeights) {
  RenderOptions cfg;
  std::vector<double> ts(cfg.n_stratified), w(cfg.n_stratified, 0.0), t(cfg.samples_per_ray());
  sample_stratified(cfg.n_stratified, 0.0, 4.0, nullptr, ts.data());
  w[20] = 1.0;  // all mass in bin 20 = [2.5, 2.625]
  Rng rng(3);
  sample_from_weights(cfg, ts.data(), w.data(), 0.0, 4.0, &rng, t.data());
  EXPECT_TRUE(std::is_sorted(t.begin(), t.end()));
  int in_bin = 0;
  for (double v : t) in_bin += v >= 2.5 && v <= 2.625;
  EXPECT_GE(in_bin, cfg.n_surface + 1 - 1);  // the importance samples (+ the stratified one there)
}

TEST(Sampling, RayBoxExit) {
  const double lo[3] = {-1, -1, -1}, hi[3] = {1, 1, 1};
  const double o[3] = {0, 0, 0}, d[3] = {0, 0.5, 1};
  EXPECT_NEAR(ray_box_exit(o, d, lo, hi), 1.0, 1e-12);
  const double o2[3] = {3, 3, 3}, d2[3] = {1, 0, 0};
  EXPECT_EQ(ray_box_exit(o2, d2, lo, hi), 0.0);
}

TEST(Sampling, ConfigValidation) {
  RenderOptions c;
  EXPECT_TRUE(c.Check().ok());
  c.far_factor = 0.5;
  EXPECT_FALSE(c.Check().ok());
  RenderOptions w;
  w.weight_threshold = 1.0;
  EXPECT_FALSE(w.Check().ok());
  w.weight_threshold = -1e-9;
  EXPECT_FALSE(w.Check().ok());
  w.weight_threshold = 0.5;
  EXPECT_TRUE(w.Check().ok());
}

}  // namespace
}  // namespace unislam::render
