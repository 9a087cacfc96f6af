// Fitting: the field trained by mapping steps on rays rendered analytically from a known scene
// (a 2 m box room with a sphere) reproduces the depth and puts its zero level set on the
// surfaces; pose-only optimisation on the trained field recovers a perturbed camera.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/rng.h"
#include "core/se3.h"
#include "slam/render/renderer.h"
#include "slam/tracking/pose.h"
#include "tests/support/analytic_room.h"

namespace unislam::render {
namespace {

using field::FieldOptimizer;
using field::FieldOptimizerConfig;
using field::SceneField;
using field::SceneFieldConfig;
using test::look_at;

// ---- the analytic scene ---------------------------------------------------------------------
constexpr double kRoom = 1.0;                      // interior of [-1, 1]^3
const Vec3d kSphereCentre(0.1, 0.15, 0.1);
constexpr double kSphereRadius = 0.3;

struct Hit {
  double t = 0;  // ray parameter (= z-depth for camera directions with z = 1)
  Vec3d rgb = Vec3d::Zero();
};

Hit trace(const Vec3d& o, const Vec3d& d) {
  // Room walls from inside.
  double t_wall = 1e30;
  int axis = 0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) continue;
    const double t = ((d[a] > 0 ? kRoom : -kRoom) - o[a]) / d[a];
    if (t < t_wall) t_wall = t, axis = a;
  }
  Hit h;
  h.t = t_wall;
  const Vec3d x = o + t_wall * d;
  const int face = axis * 2 + (d[axis] > 0);
  const Vec3d base[6] = {{0.8, 0.3, 0.3}, {0.3, 0.8, 0.3}, {0.3, 0.3, 0.8},
                         {0.8, 0.8, 0.3}, {0.8, 0.3, 0.8}, {0.3, 0.8, 0.8}};
  const double pattern = 0.15 * std::sin(4 * x[(axis + 1) % 3]) * std::cos(3 * x[(axis + 2) % 3]);
  h.rgb = base[face] + Vec3d::Constant(pattern);
  // Sphere.
  const Vec3d oc = o - kSphereCentre;
  const double a = d.dot(d), b = 2 * oc.dot(d), c = oc.dot(oc) - kSphereRadius * kSphereRadius;
  const double disc = b * b - 4 * a * c;
  if (disc > 0) {
    const double t = (-b - std::sqrt(disc)) / (2 * a);
    if (t > 0 && t < h.t) {
      h.t = t;
      const Vec3d n = (o + t * d - kSphereCentre) / kSphereRadius;
      h.rgb = Vec3d::Constant(0.5) + 0.35 * n;
    }
  }
  return h;
}

// Exact signed distance of the scene (positive in free space).
double scene_sdf(const Vec3d& x) {
  const double wall = kRoom - x.cwiseAbs().maxCoeff();
  return std::min(wall, (x - kSphereCentre).norm() - kSphereRadius);
}

struct Scene {
  PinholeCamera cam;
  std::vector<SE3d> views;
};

Scene make_scene() {
  Scene s;
  s.cam.width = 80;
  s.cam.height = 60;
  s.cam.fx = s.cam.fy = 55;
  s.cam.cx = 39.5;
  s.cam.cy = 29.5;
  Rng rng(12);
  for (int k = 0; k < 12; ++k) {
    const double a = 2 * M_PI * k / 12;
    const Vec3d eye = kSphereCentre + Vec3d(0.6 * std::cos(a), 0.25 * std::sin(3 * a), 0.6 * std::sin(a));
    const Vec3d target = kSphereCentre + Vec3d(rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(-0.3, 0.3));
    s.views.push_back(look_at(eye, target));
  }
  return s;
}

// n random pixels of one view: camera directions (z = 1) and analytic targets.
struct PixelSet {
  std::vector<float> dcx, dcy, dcz, r, g, b, depth;
  void add(const PinholeCamera& cam, const SE3d& pose, double u, double v) {
    const Vec3d dc((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
    const Hit h = trace(pose.translation(), pose.linear() * dc);
    dcx.push_back(static_cast<float>(dc.x()));
    dcy.push_back(static_cast<float>(dc.y()));
    dcz.push_back(1.0f);
    r.push_back(static_cast<float>(h.rgb.x()));
    g.push_back(static_cast<float>(h.rgb.y()));
    b.push_back(static_cast<float>(h.rgb.z()));
    depth.push_back(static_cast<float>(h.t));
  }
};

void fill_rays(const PoseParams& pose, const PixelSet& px, int64_t offset, RayBatch<float>* rays) {
  const int64_t n = static_cast<int64_t>(px.dcx.size());
  rays_from_pose(pose, px.dcx.data(), px.dcy.data(), px.dcz.data(), n, rays, offset);
  for (int64_t i = 0; i < n; ++i) {
    rays->r[offset + i] = px.r[i];
    rays->g[offset + i] = px.g[i];
    rays->b[offset + i] = px.b[i];
    rays->depth[offset + i] = px.depth[i];
  }
}

SceneFieldConfig field_config() {
  SceneFieldConfig c;
  c.bounds_min_m = {-1.1, -1.1, -1.1};
  c.bounds_max_m = {1.1, 1.1, 1.1};
  c.voxel_m = 0.02;
  c.log2_table_geometry = 14;  // small tables keep the test fast; the layout is the same
  c.log2_table_appearance = 14;
  return c;
}

// Trains once for all tests of this file (a shared fixture keeps the suite under a minute).
class Fitting : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(make_scene());
    field_ = new SceneField<float>(field_config(), 1);
    FieldOptimizer<float> opt(*field_, FieldOptimizerConfig());
    Renderer<float> renderer;
    Rng rng(2);
    const int kRays = 1024, kIters = 300;
    RayBatch<float> rays;
    rays.resize(kRays);
    for (int it = 0; it < kIters; ++it) {
      // Rays from all views (global BA style), 128 per view-draw.
      for (int chunk = 0; chunk < kRays / 128; ++chunk) {
        const int v = static_cast<int>(rng.uniform_int(scene_->views.size()));
        PixelSet px;
        for (int k = 0; k < 128; ++k)
          px.add(scene_->cam, scene_->views[v], rng.uniform(0, scene_->cam.width - 1),
                 rng.uniform(0, scene_->cam.height - 1));
        fill_rays(PoseParams::from_se3(scene_->views[v]), px, chunk * 128, &rays);
      }
      const StepStats st = renderer.mapping_step(field_, rays, LossConfig::mapping(), 1000 + it);
      opt.step(field_);
      if (it % 50 == 0 || it == kIters - 1)
        std::fprintf(stderr, "iter %d loss %.5f depth %.5f rgb %.5f conf %lld beta %.2f\n", it, st.loss,
                     st.depth, st.rgb, static_cast<long long>(st.confident_rays), field_->beta());
    }
  }
  static void TearDownTestSuite() {
    delete field_;
    delete scene_;
  }
  static Scene* scene_;
  static SceneField<float>* field_;
};
Scene* Fitting::scene_ = nullptr;
SceneField<float>* Fitting::field_ = nullptr;

TEST_F(Fitting, RenderedDepthAndSurfaceSdfAreAccurate) {
  Renderer<float> renderer;
  Rng rng(77);
  // Held-out pixels of the training views (never the exact training rays).
  double depth_err = 0, depth_err_unguided = 0, sdf_err = 0, color_err = 0;
  std::vector<double> abs_errs;
  double signed_err = 0;
  int count = 0;
  std::vector<float> x, y, z;
  for (size_t v = 0; v < scene_->views.size(); ++v) {
    PixelSet px;
    for (int k = 0; k < 200; ++k)
      px.add(scene_->cam, scene_->views[v], rng.uniform(2, scene_->cam.width - 3), rng.uniform(2, scene_->cam.height - 3));
    RayBatch<float> rays;
    rays.resize(200);
    fill_rays(PoseParams::from_se3(scene_->views[v]), px, 0, &rays);
    std::vector<float> true_depth = rays.depth;
    // Depth-guided sampling (as in training) and, harder, the two-pass path without depth.
    RayRenders<float> guided, unguided;
    renderer.render_rays(*field_, rays, &guided);
    for (auto& d : rays.depth) d = 0;
    renderer.render_rays(*field_, rays, &unguided);
    for (int k = 0; k < 200; ++k) {
      abs_errs.push_back(std::abs(guided.depth[k] - true_depth[k]));
      signed_err += guided.depth[k] - true_depth[k];
      depth_err += std::abs(guided.depth[k] - true_depth[k]);
      depth_err_unguided += std::abs(unguided.depth[k] - true_depth[k]);
      color_err += std::abs(guided.r[k] - px.r[k]) + std::abs(guided.g[k] - px.g[k]) + std::abs(guided.b[k] - px.b[k]);
      x.push_back(rays.ox[k] + true_depth[k] * rays.dx[k]);
      y.push_back(rays.oy[k] + true_depth[k] * rays.dy[k]);
      z.push_back(rays.oz[k] + true_depth[k] * rays.dz[k]);
      ++count;
    }
  }
  std::vector<float> sdf(x.size());
  field_->query_sdf(x.data(), y.data(), z.data(), static_cast<int64_t>(x.size()), sdf.data());
  for (float s : sdf) sdf_err += std::abs(s);
  depth_err /= count;
  depth_err_unguided /= count;
  sdf_err /= count;
  color_err /= 3 * count;
  std::nth_element(abs_errs.begin(), abs_errs.begin() + abs_errs.size() / 2, abs_errs.end());
  const double depth_median = abs_errs[abs_errs.size() / 2];
  std::fprintf(stderr,
               "|depth err| mean %.4f m, median %.4f m, signed mean %.4f m (two-pass without "
               "depth: mean %.4f m), mean |sdf| at surface %.4f m, mean |rgb err| %.4f\n",
               depth_err, depth_median, signed_err / count, depth_err_unguided, sdf_err, color_err);
  // Tolerances: the density sigma = beta Sigmoid(-beta s) with beta ~ 10 starts terminating a
  // ray ~1-2 cm before the zero crossing and silhouette pixels mix two surfaces, so the mean
  // rendered depth error is a few cm even when the SDF itself is millimetre accurate.
  EXPECT_LT(depth_median, 0.025);        // 2.5 cm median over a 2 m room
  EXPECT_LT(depth_err, 0.04);            // 4 cm mean
  EXPECT_LT(depth_err_unguided, 0.05);   // 32 + 10 samples over the whole ray
  EXPECT_LT(sdf_err, 0.006);   // 6 mm mean at the analytic surface points
  EXPECT_LT(color_err, 0.05);
  // Off the surface the SDF has the right sign (free space positive) within the truncation.
  std::vector<float> fx, fy, fz, fs;
  std::vector<double> truth;
  for (int k = 0; k < 500; ++k) {
    const Vec3d p(rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6));
    const double s = scene_sdf(p);
    if (s < 0.03 || s > 0.05 || (p - kSphereCentre).norm() > 0.5) continue;  // near the sphere
    fx.push_back(p.x()), fy.push_back(p.y()), fz.push_back(p.z()), truth.push_back(s);
  }
  fs.resize(fx.size());
  field_->query_sdf(fx.data(), fy.data(), fz.data(), static_cast<int64_t>(fx.size()), fs.data());
  int positive = 0;
  for (float s : fs) positive += s > 0;
  EXPECT_GT(positive, static_cast<int>(0.9 * fs.size()));
}

TEST_F(Fitting, PoseOnlyOptimisationRecoversPerturbedCamera) {
  const SE3d truth = scene_->views[3];
  Rng rng(5);
  Vec3d axis(rng.normal(), rng.normal(), rng.normal());
  axis.normalize();
  Vec3d dir(rng.normal(), rng.normal(), rng.normal());
  dir.normalize();
  SE3d start = truth;
  start.linear() = so3_exp(axis * (2.0 * M_PI / 180.0)) * truth.linear();
  start.translation() += 0.03 * dir;
  ASSERT_NEAR(translation_between(truth, start), 0.03, 1e-9);
  ASSERT_NEAR(rotation_angle_between(truth, start) * 180 / M_PI, 2.0, 1e-6);

  PoseParams pose = PoseParams::from_se3(start);
  Renderer<float> renderer;
  const LossConfig lc = LossConfig::tracking();
  // Adam on (q, t) with separate learning rates (docs/method.md "Tracking").
  std::array<double, 7> m{}, v{};
  const double lr_t = 2e-3, lr_q = 1e-3, b1 = 0.9, b2 = 0.99;
  double best_loss = 1e30;
  PoseParams best = pose;
  const int kIters = 150, kRays = 2000;
  RayBatch<float> rays;
  rays.resize(kRays);
  RayGrads<float> rg;
  for (int it = 0; it < kIters; ++it) {
    PixelSet px;
    for (int k = 0; k < kRays; ++k)
      px.add(scene_->cam, truth, rng.uniform(2, scene_->cam.width - 3), rng.uniform(2, scene_->cam.height - 3));
    fill_rays(pose, px, 0, &rays);
    const StepStats st = renderer.tracking_step(*field_, rays, lc, 500 + it, &rg);
    if (st.loss < best_loss) best_loss = st.loss, best = pose;
    std::array<double, 4> dq;
    std::array<double, 3> dt;
    pose_backward(pose, px.dcx.data(), px.dcy.data(), px.dcz.data(), rg, 0, kRays, &dq, &dt);
    const double decay = 1.0 - 0.95 * it / kIters;  // linear decay to 5%
    for (int k = 0; k < 7; ++k) {
      const double g = k < 4 ? dq[k] : dt[k - 4];
      m[k] = b1 * m[k] + (1 - b1) * g;
      v[k] = b2 * v[k] + (1 - b2) * g * g;
      const double mh = m[k] / (1 - std::pow(b1, it + 1)), vh = v[k] / (1 - std::pow(b2, it + 1));
      const double step = (k < 4 ? lr_q : lr_t) * decay * mh / (std::sqrt(vh) + 1e-12);
      if (k < 4)
        pose.q[k] -= step;
      else
        pose.t[k - 4] -= step;
    }
  }
  const SE3d est = best.to_se3();
  const double t_err = translation_between(truth, est), r_err = rotation_angle_between(truth, est) * 180 / M_PI;
  std::fprintf(stderr, "pose error after tracking: %.2f mm, %.3f deg (start 30 mm, 2 deg)\n", t_err * 1e3, r_err);
  EXPECT_LT(t_err, 0.005);
  EXPECT_LT(r_err, 0.3);
}


// render_geometry skips the colour only: on the fitted field, with the depth guide and without
// it (the two-pass path), its depth, p, uncertainty and depth spread are render_rays' bit for bit,
// with both renderers' default weight threshold and the exact path (threshold 0); its colours
// are 0 where render_rays' are not.
TEST_F(Fitting, RenderingTheGeometryAloneGivesTheSameDepthAndOpacity) {
  Rng rng(41);
  const int kRays = 300;
  PixelSet px;
  const int view = 2;
  for (int k = 0; k < kRays; ++k)
    px.add(scene_->cam, scene_->views[view], rng.uniform(0, scene_->cam.width - 1),
           rng.uniform(0, scene_->cam.height - 1));
  RayBatch<float> rays;
  rays.resize(kRays);
  fill_rays(PoseParams::from_se3(scene_->views[view]), px, 0, &rays);
  for (int k = 0; k < kRays; k += 2) rays.depth[k] = 0;  // every other ray without the guide
  for (double threshold : {1e-3, 0.0}) {
    RenderOptions cfg;
    cfg.weight_threshold = threshold;
    Renderer<float> renderer(cfg);
    RayRenders<float> full, geometry;
    renderer.render_rays(*field_, rays, &full);
    renderer.render_geometry(*field_, rays, &geometry);
    double colour = 0;
    for (int k = 0; k < kRays; ++k) {
      EXPECT_EQ(geometry.depth[k], full.depth[k]) << k;
      EXPECT_EQ(geometry.p[k], full.p[k]) << k;
      EXPECT_EQ(geometry.beta_m[k], full.beta_m[k]) << k;
      EXPECT_EQ(geometry.depth_std[k], full.depth_std[k]) << k;
      EXPECT_EQ(geometry.r[k] + geometry.g[k] + geometry.b[k], 0.0f) << k;
      colour += full.r[k] + full.g[k] + full.b[k];
    }
    EXPECT_GT(colour, 0.1 * kRays);
  }
}

// The skipping renderer (RenderOptions::weight_threshold > 0) against the full evaluation
// (threshold 0) on the fitted field. Geometry is evaluated at every sample, so depth, p and
// uncertainty and the depth and SDF loss terms are identical; colour, the colour loss and every
// gradient (each parameter group and the pose) may differ only by what the skipped samples
// carry, within the tolerances below (docs/field.md "Samples that are skipped").
double relative_l2(const float* a, const float* b, int64_t n) {
  double num = 0, den = 0;
  for (int64_t i = 0; i < n; ++i) {
    num += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
    den += double(b[i]) * b[i];
  }
  return den > 0 ? std::sqrt(num / den) : std::sqrt(num);
}

TEST_F(Fitting, SkippingSamplesMatchesTheFullEvaluation) {
  constexpr double kThreshold = 1e-3;
  constexpr double kColorTol = 0.02;      // per channel, colours in [0, 1]
  constexpr double kRgbLossTol = 0.05;    // relative
  constexpr double kGradTol = 0.05;       // relative L2 per parameter group and for the pose
  // The appearance grid and decoder: free-space samples (w ~ beta Sigmoid(-beta) ~ 5e-4 each)
  // give the free-space colour entries a gradient in the full path; skipped, they get none (they
  // are never evaluated, so they change no output of the skipping renderer). That share of the
  // gradient norm is measured at 10-17 % on this fit.
  constexpr double kAppearanceGradTol = 0.25;
  RenderOptions skip_cfg;
  skip_cfg.weight_threshold = kThreshold;
  Renderer<float> full, skip(skip_cfg);
  Rng rng(31);
  const int kRays = 512;
  RayBatch<float> rays;
  rays.resize(kRays);
  std::vector<float> dcx, dcy, dcz;
  const int view = 5;
  PixelSet px;
  for (int k = 0; k < kRays; ++k)
    px.add(scene_->cam, scene_->views[view], rng.uniform(0, scene_->cam.width - 1),
           rng.uniform(0, scene_->cam.height - 1));
  const PoseParams pose = PoseParams::from_se3(scene_->views[view]);
  fill_rays(pose, px, 0, &rays);

  // Forward outputs.
  RayRenders<float> a, b;
  const uint64_t jitter = 9;
  full.render_rays(*field_, rays, &a, &jitter);
  skip.render_rays(*field_, rays, &b, &jitter);
  double max_color = 0;
  for (int k = 0; k < kRays; ++k) {
    EXPECT_EQ(a.depth[k], b.depth[k]);
    EXPECT_EQ(a.p[k], b.p[k]);
    EXPECT_EQ(a.beta_m[k], b.beta_m[k]);
    EXPECT_EQ(a.depth_std[k], b.depth_std[k]);
    max_color = std::max({max_color, double(std::abs(a.r[k] - b.r[k])), double(std::abs(a.g[k] - b.g[k])),
                          double(std::abs(a.b[k] - b.b[k]))});
  }
  EXPECT_LE(max_color, kColorTol);

  // Mapping step: loss terms and parameter gradients, group by group.
  SceneField<float> fa = *field_, fb = *field_;
  RayGrads<float> ga, gb;
  const StepStats sa = full.mapping_step(&fa, rays, LossConfig::mapping(), 41, &ga);
  const StepStats sb = skip.mapping_step(&fb, rays, LossConfig::mapping(), 41, &gb);
  EXPECT_EQ(sa.color_samples, sa.samples);  // threshold 0: nothing is skipped
  EXPECT_EQ(sa.backward_samples, sa.samples);
  EXPECT_LT(sb.color_samples, sa.samples / 4);  // at 1e-3 the free-space samples are skipped
  EXPECT_LT(sb.backward_samples, sa.samples);
  EXPECT_EQ(sa.depth, sb.depth);
  EXPECT_EQ(sa.center, sb.center);
  EXPECT_EQ(sa.tail, sb.tail);
  EXPECT_EQ(sa.fs, sb.fs);
  EXPECT_NEAR(sb.rgb, sa.rgb, kRgbLossTol * sa.rgb);
  // What the skipped samples carried: nothing at threshold 0; at 1e-3 the free-space floor
  // (~30 samples of ~4.5e-4 each, about 1.3 % of a ray), never more than a few per cent.
  EXPECT_EQ(sa.skipped_weight_mean, 0.0);
  EXPECT_EQ(sa.skipped_weight_max, 0.0);
  EXPECT_GT(sb.skipped_weight_mean, 1e-3);
  EXPECT_LT(sb.skipped_weight_max, 0.05);
  EXPECT_GE(sb.skipped_weight_max, sb.skipped_weight_mean);
  const struct { const char* name; int64_t begin, end; double tol; } groups[] = {
      {"geometry grid", fa.geometry_grid_offset(), fa.appearance_grid_offset(), kGradTol},
      {"appearance grid", fa.appearance_grid_offset(), fa.geometry_mlp_offset(), kAppearanceGradTol},
      {"geometry decoder", fa.geometry_mlp_offset(), fa.appearance_mlp_offset(), kGradTol},
      {"appearance decoder", fa.appearance_mlp_offset(), fa.beta_offset(), kAppearanceGradTol},
      {"beta", fa.beta_offset(), fa.num_params(), kGradTol}};
  for (const auto& g : groups) {
    const double e = relative_l2(fb.grads().data() + g.begin, fa.grads().data() + g.begin, g.end - g.begin);
    std::fprintf(stderr, "skipping at w > %g: %s gradient relative L2 difference %.2e\n", kThreshold, g.name, e);
    EXPECT_LE(e, g.tol) << g.name;
  }
  std::fprintf(stderr,
               "colour samples %lld of %lld, backward %lld; max colour difference %.2e; rgb loss %.5f vs "
               "%.5f; skipped weight per ray mean %.2e max %.2e\n",
               static_cast<long long>(sb.color_samples), static_cast<long long>(sb.samples),
               static_cast<long long>(sb.backward_samples), max_color, sb.rgb, sa.rgb,
               sb.skipped_weight_mean, sb.skipped_weight_max);

  // Measured depth in front of the mapped surface (an object the map has not seen): samples
  // between d + tau and the mapped surface have no SDF loss and no colour but transmittance
  // ~1, so their density still moves the rendered depth and they must keep their backward: the
  // geometry gradients of the depth term agree. (beta's is not compared: with the other terms
  // off it is a sum of large cancelling contributions.)
  {
    RayBatch<float> nearer = rays;
    for (auto& d : nearer.depth) d *= 0.7f;
    // The depth term alone (the one that reaches these samples, through compositing), on rays
    // whose colour is masked: the samples end before the mapped surface, so p is small, the rays
    // are not confident and no sample is kept for colour.
    LossConfig depth_only = LossConfig::mapping();
    depth_only.weights.rgb = depth_only.weights.center = depth_only.weights.tail = depth_only.weights.free_space = 0;
    depth_only.weights.depth = 1;
    depth_only.pixel_uncertainty_threshold = 0.5;
    depth_only.reweight.rgb = true;
    depth_only.reweight.depth = depth_only.reweight.sdf = false;
    SceneField<float> na = *field_, nb = *field_;
    full.mapping_step(&na, nearer, depth_only, 47);
    const StepStats snb = skip.mapping_step(&nb, nearer, depth_only, 47);
    EXPECT_LT(snb.rgb_rays, snb.rays / 2);  // the case this block is for: colour masked
    EXPECT_EQ(snb.backward_samples, snb.samples);  // transmittance ~1 everywhere: all kept
    for (const auto& g : groups) {
      if (g.tol != kGradTol || g.begin == fa.beta_offset()) continue;  // the geometry groups
      const double e = relative_l2(nb.grads().data() + g.begin, na.grads().data() + g.begin, g.end - g.begin);
      std::fprintf(stderr, "depth in front of the map: %s gradient relative L2 difference %.2e\n", g.name, e);
      EXPECT_LE(e, g.tol) << g.name;
    }
  }

  // Pose gradients: tracking step and the BA rays of the mapping step.
  RayGrads<float> ta, tb;
  full.tracking_step(*field_, rays, LossConfig::tracking(), 43, &ta);
  skip.tracking_step(*field_, rays, LossConfig::tracking(), 43, &tb);
  for (const auto* pair : {&ta, &ga}) {
    const RayGrads<float>& ref = *pair;
    const RayGrads<float>& got = pair == &ta ? tb : gb;
    std::array<double, 4> qa, qb;
    std::array<double, 3> ta3, tb3;
    pose_backward(pose, px.dcx.data(), px.dcy.data(), px.dcz.data(), ref, 0, kRays, &qa, &ta3);
    pose_backward(pose, px.dcx.data(), px.dcy.data(), px.dcz.data(), got, 0, kRays, &qb, &tb3);
    double num = 0, den = 0;
    for (int k = 0; k < 4; ++k) num += (qa[k] - qb[k]) * (qa[k] - qb[k]), den += qa[k] * qa[k];
    for (int k = 0; k < 3; ++k) num += (ta3[k] - tb3[k]) * (ta3[k] - tb3[k]), den += ta3[k] * ta3[k];
    const double e = std::sqrt(num / den);
    std::fprintf(stderr, "%s pose gradient relative difference %.2e\n", pair == &ta ? "tracking" : "mapping", e);
    EXPECT_LE(e, kGradTol);
  }
}

}  // namespace
}  // namespace unislam::render
