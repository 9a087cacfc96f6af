// The sensor variant (docs/synth.md, "Sensor variant"): each effect where it should be, checked
// against expectations the test computes itself (its own ray casts of the written ground truth,
// the cylinder's analytic intersection, its own pose interpolation), on small planned sequences,
// plus the depth rules on hand-made views, determinism and the files written.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "core/mesh.h"
#include "core/parallel.h"
#include "core/raycaster.h"
#include "datasets/synth/render.h"
#include "datasets/synth/sensor.h"
#include "datasets/synth/sequence.h"
#include "tests/datasets/synth/synth_test_util.h"

namespace unislam::synth {
namespace {
using test::TempDir;

// A sensor sequence whose depth carries only the sensor effects (no noise, holes, dropout,
// border) and whose colour has no drift or time offset, unless a test asks for them.
SequenceOptions isolated() {
  SequenceOptions o;
  o.scene = "room";
  o.seed = 2;
  o.frames = 120;
  o.width = 160;
  o.height = 120;
  o.degraded = o.sensor = true;
  o.degrade.noise_coeff = 0;
  o.degrade.hole_fraction = 0;
  o.degrade.dropout = 0;
  o.degrade.border_px = 0;
  o.sensor_options.edge_shift_px = 0;
  o.sensor_options.exposure_drift = 0;
  o.sensor_options.wb_drift = 0;
  o.sensor_options.color_offset_ms = 0;
  o.sensor_options.max_range_m = 3.0;  // the room is 4-6 m: enough pixels beyond it
  return o;
}

class SensorSequence : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One colour ray per pixel: the oracles below shade the centre ray's hit (the area mean is
    // SensorVariant.ColourDriftsSmoothlyAndIsTakenAfterTheDepth's and test_sequence.cpp's).
    SequenceOptions o = isolated();
    o.pixel_samples = 1;
    auto p = plan_sequence(o);
    ASSERT_TRUE(p.ok()) << p.status().message();
    plan_ = new SequencePlan(std::move(p).value());
    gt_ = new TriangleMesh(plan_->sensor->gt_mesh());
    gt_caster_ = new RayCaster(*gt_);
  }
  static void TearDownTestSuite() {
    delete gt_caster_;
    delete gt_;
    delete plan_;
  }
  static const SensorWorld& world() { return *plan_->sensor; }
  static double quantum() { return 1.0 / plan_->options.effective_depth_scale(); }
  // Frames without the moving object and not reached by a burst step (no blur).
  static bool quiet(int k) {
    const SynthPath& p = plan_->path;
    return !world().mover_in_frame(k) && !(k > 0 && k - 1 >= p.burst_begin && k - 1 < p.burst_end);
  }
  static CameraRender cast_gt(int k) {
    CameraRenderOptions ro;
    ro.far_m = 20.0f;
    ro.want_prim_id = true;
    return gt_caster_->render(plan_->camera, plan_->path.world_from_cam[k], ro);
  }
  static Vec3f hit_point(int k, int x, int y, float z) {
    const SE3d& pose = plan_->path.world_from_cam[k];
    return (pose * (plan_->camera.pixel_center_ray(x, y) * static_cast<double>(z))).cast<float>();
  }
  static SequencePlan* plan_;
  static TriangleMesh* gt_;
  static RayCaster* gt_caster_;
};
SequencePlan* SensorSequence::plan_ = nullptr;
TriangleMesh* SensorSequence::gt_ = nullptr;
RayCaster* SensorSequence::gt_caster_ = nullptr;

// The ground-truth faces are the statics' first faces, so a face id of the ground truth indexes
// the statics' face materials.
TEST_F(SensorSequence, DarkAndGlossyPartsHaveColourButNoDepth) {
  const SensorWorld& w = world();
  ASSERT_EQ(gt_->faces.size(), w.gt_faces);
  int64_t seen[2] = {0, 0};
  for (int k = 0; k < plan_->options.frames; k += 7) {
    if (!quiet(k)) continue;
    const CameraRender gt = cast_gt(k);
    SurfaceShares shares;
    const RgbdImage img = render_sequence_frame(*plan_, k, &shares);
    int64_t here[2] = {0, 0};
    for (int y = 0; y < plan_->camera.height; ++y)
      for (int x = 0; x < plan_->camera.width; ++x) {
        const int32_t f = gt.prim_id.at(x, y);
        if (f < 0) continue;
        const uint16_t m = w.statics.face_material[f];
        const Surface s = w.material_surface[m];
        if (s != Surface::kDark && s != Surface::kGlossy) continue;
        ++seen[s == Surface::kDark ? 0 : 1];
        ++here[s == Surface::kDark ? 0 : 1];
        EXPECT_EQ(img.depth_m.at(x, y), 0.0f) << k << " " << x << " " << y;
        const Vec3f c = shade(w.statics.materials[m], hit_point(k, x, y, gt.depth_m.at(x, y)));
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(img.color.at(x, y, ch), c[ch], 1e-4f) << k << " " << x << " " << y;
      }
    // The frame's recorded shares (synth.json "frame_surfaces") are these pixel counts.
    const double pixels = static_cast<double>(plan_->camera.width * plan_->camera.height);
    EXPECT_NEAR(shares.dark, here[0] / pixels, 1e-12) << k;
    EXPECT_NEAR(shares.glossy, here[1] / pixels, 1e-12) << k;
    EXPECT_EQ(shares.mover, 0.0) << k;
  }
  EXPECT_GT(seen[0], 100);
  EXPECT_GT(seen[1], 100);
  // Dark materials are dark in colour too: the clean scene's colours scaled by 0.2.
  int dark = 0;
  for (size_t m = 0; m < w.material_surface.size(); ++m) {
    if (w.material_surface[m] != Surface::kDark) continue;
    ++dark;
    EXPECT_TRUE(w.statics.materials[m].color_a.isApprox(plan_->scene.materials[m].color_a * 0.2f));
  }
  EXPECT_GT(dark, 0);
}

// Through the window the ground truth has nothing (the ray leaves the room): there the frames
// show the backdrop's texture and have no depth; and the rays really pass the opening.
TEST_F(SensorSequence, TheOpeningShowsABackdropWithColourAndNoDepth) {
  const SensorWorld& w = world();
  ASSERT_TRUE(w.has_opening);
  const Opening& op = w.opening;
  const int axis = op.wall < 2 ? 0 : 1;
  int64_t through = 0;
  int frames_seeing = 0;
  for (int k = 0; k < plan_->options.frames; k += 3) {
    if (!quiet(k)) continue;
    const CameraRender gt = cast_gt(k);
    int64_t here = 0;
    for (float z : gt.depth_m.data) here += z == 0.0f;
    if (here == 0) continue;
    ++frames_seeing;
    SurfaceShares shares;
    const RgbdImage img = render_sequence_frame(*plan_, k, &shares);
    // The ground truth misses exactly where the backdrop is seen (the room is closed elsewhere).
    EXPECT_NEAR(shares.backdrop, here / static_cast<double>(plan_->camera.width * plan_->camera.height), 1e-12) << k;
    const SE3d& pose = plan_->path.world_from_cam[k];
    for (int y = 0; y < plan_->camera.height; ++y)
      for (int x = 0; x < plan_->camera.width; ++x) {
        if (gt.depth_m.at(x, y) != 0.0f) continue;
        ++through;
        EXPECT_EQ(img.depth_m.at(x, y), 0.0f);
        const Vec3d d = pose.linear() * plan_->camera.pixel_center_ray(x, y);
        const Vec3d o = pose.translation();
        const double t = (op.lo[axis] - o[axis]) / d[axis];
        ASSERT_GT(t, 0);
        const Vec3d p = o + t * d;
        const int along = 1 - axis;
        EXPECT_GE(p[along], op.lo[along] - 1e-3);
        EXPECT_LE(p[along], op.hi[along] + 1e-3);
        EXPECT_GE(p.z(), op.lo.z() - 1e-3);
        EXPECT_LE(p.z(), op.hi.z() + 1e-3);
        EXPECT_GT(img.color.at(x, y, 0) + img.color.at(x, y, 1) + img.color.at(x, y, 2), 0.1f);
      }
  }
  EXPECT_GT(frames_seeing, 0);
  EXPECT_GT(through, 200);
  // The ground truth stays inside the room: no backdrop in mesh.ply.
  Vec3f lo, hi;
  gt_->bounds(&lo, &hi);
  EXPECT_GE(lo.minCoeff(), -1e-3f);
  EXPECT_LE(hi.x(), w.statics.room_hi.x() + 1e-3);
  EXPECT_LE(hi.y(), w.statics.room_hi.y() + 1e-3);
  EXPECT_LE(hi.z(), w.statics.room_hi.z() + 1e-3);
  EXPECT_LT(gt_->faces.size(), plan_->scene.mesh.faces.size());  // the window's faces went
}

// Beyond the range, and at an incidence above the limit (from the ground truth's face normal),
// the depth is invalid; every other plain pixel away from edges keeps its exact depth.
TEST_F(SensorSequence, DepthBeyondRangeAndAtGrazingIncidenceIsInvalid) {
  const SensorWorld& w = world();
  const double cos_max = std::cos(w.options.max_incidence_deg * M_PI / 180.0);
  int64_t far = 0, grazing = 0, kept = 0;
  for (int k = 0; k < plan_->options.frames; k += 11) {
    if (!quiet(k)) continue;
    const CameraRender gt = cast_gt(k);
    const RgbdImage img = render_sequence_frame(*plan_, k);
    const SE3d& pose = plan_->path.world_from_cam[k];
    for (int y = 1; y + 1 < plan_->camera.height; ++y)
      for (int x = 1; x + 1 < plan_->camera.width; ++x) {
        const int32_t f = gt.prim_id.at(x, y);
        if (f < 0 || w.material_surface[w.statics.face_material[f]] != Surface::kPlain) continue;
        const float z = gt.depth_m.at(x, y);
        const auto& t = gt_->faces[f];
        const Vec3d n = (gt_->vertices[t[1]] - gt_->vertices[t[0]]).cross(gt_->vertices[t[2]] - gt_->vertices[t[0]]).cast<double>().normalized();
        const Vec3d d = (pose.linear() * plan_->camera.pixel_center_ray(x, y)).normalized();
        const double c = std::abs(n.dot(d));
        if (z > w.options.max_range_m) {
          ++far;
          EXPECT_EQ(img.depth_m.at(x, y), 0.0f);
        } else if (c < cos_max - 1e-4) {
          ++grazing;
          EXPECT_EQ(img.depth_m.at(x, y), 0.0f);
        } else if (c > cos_max + 1e-4) {
          // Away from any depth edge (no flying pixel possible), the depth is the exact one.
          bool edge = false;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const float q = gt.depth_m.at(x + dx, y + dy);
              edge = edge || std::abs(q - z) > 0.5 * w.options.edge_jump * std::min(q, z);
            }
          if (edge) continue;
          ++kept;
          EXPECT_NEAR(img.depth_m.at(x, y), z, quantum());
        }
      }
  }
  EXPECT_GT(far, 100);
  EXPECT_GT(grazing, 20);
  EXPECT_GT(kept, 10000);
}

// A flying pixel lies strictly between its own surface and a 4-neighbour's across a depth jump.
TEST_F(SensorSequence, FlyingPixelsLieBetweenTheTwoSurfacesOfAnEdge) {
  const SensorWorld& w = world();
  int64_t flying = 0;
  for (int k = 0; k < plan_->options.frames; k += 13) {
    if (!quiet(k)) continue;
    const RgbdImage img = render_sequence_frame(*plan_, k);
    // The clean depth of the sensor world (ground truth plus the backdrop), its invalid pixels
    // those the other tests check.
    const SensorView v = render_sensor_view(w, plan_->camera, plan_->path.world_from_cam[k], -1.0);
    const DepthImage& z = v.rgbd.depth_m;
    for (int y = 1; y + 1 < z.height; ++y)
      for (int x = 1; x + 1 < z.width; ++x) {
        const float got = img.depth_m.at(x, y), own = z.at(x, y);
        if (got == 0.0f || std::abs(got - own) <= quantum()) continue;
        ++flying;
        bool between = false;
        for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
          const float q = z.at(x + dx, y + dy);
          if (std::abs(q - own) <= w.options.edge_jump * std::min(q, own)) continue;
          between = between || (got > std::min(q, own) && got < std::max(q, own));
        }
        EXPECT_TRUE(between) << "frame " << k << " pixel " << x << "," << y << ": " << got << " vs " << own;
      }
  }
  EXPECT_GT(flying, 50);
}

// The walking cylinder is in the frames' depth where it is in view, at the depth of the analytic
// ray-cylinder hit, and nowhere in the ground truth (there the ray ends farther, on the room).
TEST_F(SensorSequence, TheMovingObjectIsInTheDepthButNotInTheMesh) {
  const SensorWorld& w = world();
  ASSERT_TRUE(w.has_mover);
  const Mover& mv = w.mover;
  ASSERT_GT(mv.frames_in_view, 0);
  int64_t on_side = 0;
  for (int k = mv.frame_begin; k < mv.frame_end; k += 4) {
    const CameraRender gt = cast_gt(k);
    const RgbdImage img = render_sequence_frame(*plan_, k);
    const SE3d& pose = plan_->path.world_from_cam[k];
    const Vec3d axis = w.world_from_mover(k).translation();
    for (int y = 0; y < plan_->camera.height; ++y)
      for (int x = 0; x < plan_->camera.width; ++x) {
        // Ray against the vertical cylinder's side: |(o + t d - axis)_xy| = r.
        const Vec3d d = pose.linear() * plan_->camera.pixel_center_ray(x, y);  // z-depth parametrised
        const Vec3d o = pose.translation() - axis;
        const double a = d.x() * d.x() + d.y() * d.y(), b = 2 * (o.x() * d.x() + o.y() * d.y()),
                     c = o.x() * o.x() + o.y() * o.y() - mv.radius_m * mv.radius_m;
        const double disc = b * b - 4 * a * c;
        if (disc <= 0) continue;
        const double t = (-b - std::sqrt(disc)) / (2 * a);
        const double hz = o.z() + t * d.z();
        if (t <= 0 || hz < 0.05 || hz > mv.height_m - 0.05) continue;
        const float g = gt.depth_m.at(x, y);
        if (g > 0 && g < t + 0.1) continue;  // the room is in front of (or touching) the cylinder here
        const float got = img.depth_m.at(x, y);
        if (got == 0.0f) continue;  // grazing at the silhouette, beyond the range, or flying
        if (std::abs(got - t) > 0.01) continue;  // an edge pixel (flying)
        ++on_side;
        // Side faces are flat facets of the round cylinder: within a few mm of the analytic hit.
        EXPECT_NEAR(got, t, 0.01);
        EXPECT_TRUE(g == 0.0f || g > got + 0.05) << "the ground truth has the cylinder at " << x << "," << y;
      }
  }
  EXPECT_GT(on_side, 500);
  // Outside its frames there is no cylinder: where it stood last, the frame after its frames
  // has the room's depth, not the cylinder's.
  const int k = mv.frame_end;
  ASSERT_LT(k, plan_->options.frames);
  const SensorView last = render_sensor_view(w, plan_->camera, plan_->path.world_from_cam[k], k - 1.0);
  const CameraRender gt = cast_gt(k);
  const RgbdImage img = render_sequence_frame(*plan_, k);
  int64_t where = 0, still_there = 0;
  for (size_t i = 0; i < last.surface.data.size(); ++i) {
    if (last.surface.data[i] != static_cast<uint8_t>(Surface::kMover)) continue;
    const float cyl = last.rgbd.depth_m.data[i];
    if (gt.depth_m.data[i] > 0 && gt.depth_m.data[i] < cyl + 0.1f) continue;
    ++where;
    still_there += img.depth_m.data[i] > 0 && std::abs(img.depth_m.data[i] - cyl) < 0.01f;
  }
  EXPECT_GT(where, 0);
  EXPECT_EQ(still_there, 0);
}

// Exposure and white balance: gain 1 at frame 0, small steps between frames, a real drift over
// the sequence; each frame's colour is the render taken color_offset_ms after the depth's pose
// (interpolated here on SE(3)), times that frame's gain.
TEST(SensorVariant, ColourDriftsSmoothlyAndIsTakenAfterTheDepth) {
  SequenceOptions o = isolated();
  o.sensor_options.exposure_drift = 0.3;
  o.sensor_options.wb_drift = 0.1;
  o.sensor_options.color_offset_ms = 10;
  o.sensor_options.mover = false;
  auto planned = plan_sequence(o);
  ASSERT_TRUE(planned.ok()) << planned.status().message();
  const SequencePlan& plan = *planned;
  const SensorWorld& w = *plan.sensor;
  ASSERT_EQ(w.gains.size(), 120u);
  EXPECT_EQ(w.gains[0], Vec3f(1, 1, 1));
  float largest_step = 0, largest_drift = 0, wb = 0;
  for (size_t k = 0; k < w.gains.size(); ++k) {
    largest_drift = std::max(largest_drift, (w.gains[k] - Vec3f(1, 1, 1)).cwiseAbs().maxCoeff());
    wb = std::max(wb, std::abs(w.gains[k].x() - w.gains[k].y()));
    if (k > 0) largest_step = std::max(largest_step, (w.gains[k] - w.gains[k - 1]).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest_drift, 0.05f);
  EXPECT_GT(wb, 0.01f);
  EXPECT_LT(largest_step, 0.02f);
  const auto& poses = plan.path.world_from_cam;
  const double a = 10e-3 * o.fps;
  for (int k : {0, 10, 40}) {
    ASSERT_FALSE(k > 0 && k - 1 >= plan.path.burst_begin && k - 1 < plan.path.burst_end);
    const SE3d later = poses[k] * se3_exp(a * se3_log(inverse(poses[k]) * poses[k + 1]));
    // Colour over each pixel's area (the default 3 x 3 rays) of the scene without the moving object.
    ASSERT_EQ(o.pixel_samples, 3);
    const ImageF want = render_color_area(w.statics, *w.caster, plan.camera, later, o.pixel_samples);
    const ImageF at_depth = render_color_area(w.statics, *w.caster, plan.camera, poses[k], o.pixel_samples);
    const RgbdImage got = render_sequence_frame(plan, k);
    double moved = 0;
    for (size_t i = 0; i < got.color.data.size(); ++i) {
      const float g = w.gains[k][static_cast<int>(i % 3)];
      ASSERT_NEAR(got.color.data[i], std::clamp(want.data[i] * g, 0.0f, 1.0f), 2e-5f) << k << " " << i;
      moved += std::abs(std::clamp(at_depth.data[i] * g, 0.0f, 1.0f) - got.color.data[i]);
    }
    EXPECT_GT(moved / static_cast<double>(got.color.data.size()), 1e-3) << "the offset must show, frame " << k;
  }
}

// The depth rules on hand-made views: a near square (1 m) on a far plane (2 m), every surface
// plain and facing the camera.
SensorView two_planes(int w, int h) {
  SensorView v;
  v.rgbd.depth_m = DepthImage(w, h, 1, 2.0f);
  v.rgbd.color = ImageF(w, h, 3, 0.5f);
  v.surface = Image<uint8_t>(w, h, 1, static_cast<uint8_t>(Surface::kPlain));
  v.cos_incidence = ImageF(w, h, 1, 1.0f);
  for (int y = 5; y < 15; ++y)
    for (int x = 5; x < 15; ++x) v.rgbd.depth_m.at(x, y) = 1.0f;
  return v;
}
int chebyshev_to_square(int x, int y) {  // distance to the square [5, 15)^2 (0 inside)
  const int dx = x < 5 ? 5 - x : (x >= 15 ? x - 14 : 0), dy = y < 5 ? 5 - y : (y >= 15 ? y - 14 : 0);
  return std::max(dx, dy);
}
int chebyshev_to_outside(int x, int y) {  // distance from a square pixel to the nearest outside one
  return std::min({x - 4, 15 - x, y - 4, 15 - y});
}

TEST(SensorDepth, EdgesDilateOrErodeByTheShift) {
  SensorOptions o;
  o.flying_prob = 0;
  Rng rng(1);
  const SensorView v = two_planes(20, 20);
  o.edge_shift_px = 2;
  const DepthImage dil = sensor_depth(v, o, &rng);
  o.edge_shift_px = -2;
  const DepthImage ero = sensor_depth(v, o, &rng);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) {
      const bool inside = chebyshev_to_square(x, y) == 0;
      EXPECT_EQ(dil.at(x, y), inside || chebyshev_to_square(x, y) <= 2 ? 1.0f : 2.0f) << x << "," << y;
      EXPECT_EQ(ero.at(x, y), !inside ? 2.0f : (chebyshev_to_outside(x, y) <= 2 ? 0.0f : 1.0f)) << x << "," << y;
    }
}

TEST(SensorDepth, FlyingPixelsOnlyAtTheEdgeAndBetweenItsDepths) {
  SensorOptions o;
  o.edge_shift_px = 0;
  o.flying_prob = 1;
  Rng rng(4);
  const SensorView v = two_planes(20, 20);
  const DepthImage z = sensor_depth(v, o, &rng);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) {
      // Pixels with a 4-neighbour on the other surface: on either side of the square's border.
      const bool in = chebyshev_to_square(x, y) == 0;
      bool edge = false;
      for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        const int xx = x + dx, yy = y + dy;
        if (xx >= 0 && yy >= 0 && xx < 20 && yy < 20) edge = edge || (chebyshev_to_square(xx, yy) == 0) != in;
      }
      if (edge) {
        EXPECT_GT(z.at(x, y), 1.0f) << x << "," << y;
        EXPECT_LT(z.at(x, y), 2.0f) << x << "," << y;
      } else {
        EXPECT_EQ(z.at(x, y), in ? 1.0f : 2.0f) << x << "," << y;
      }
    }
}

TEST(SensorDepth, MaterialsRangeAndIncidenceInvalidate) {
  SensorOptions o;
  o.edge_shift_px = 0;
  o.flying_prob = 0;
  o.max_range_m = 1.5;
  o.max_incidence_deg = 60;
  SensorView v = two_planes(20, 20);
  v.surface.at(7, 7) = static_cast<uint8_t>(Surface::kDark);
  v.surface.at(8, 7) = static_cast<uint8_t>(Surface::kGlossy);
  v.surface.at(9, 7) = static_cast<uint8_t>(Surface::kBackdrop);
  v.surface.at(10, 7) = static_cast<uint8_t>(Surface::kMover);
  v.cos_incidence.at(11, 7) = static_cast<float>(std::cos(61 * M_PI / 180));
  v.cos_incidence.at(12, 7) = static_cast<float>(std::cos(59 * M_PI / 180));
  Rng rng(1);
  const DepthImage z = sensor_depth(v, o, &rng);
  EXPECT_EQ(z.at(0, 0), 0.0f);  // 2 m > 1.5 m
  EXPECT_EQ(z.at(7, 7), 0.0f);
  EXPECT_EQ(z.at(8, 7), 0.0f);
  EXPECT_EQ(z.at(9, 7), 0.0f);
  EXPECT_EQ(z.at(10, 7), 1.0f);  // the moving object has depth
  EXPECT_EQ(z.at(11, 7), 0.0f);
  EXPECT_EQ(z.at(12, 7), 1.0f);
  EXPECT_EQ(z.at(6, 6), 1.0f);
}

// The window is placed where the path looks: on room's default 200-frame loop the first free
// stretch of wall is never in view, the chosen window is, and the frames show its backdrop. On
// office the walls the path looks at are lined with desks and the free wall (x = 0) is never in
// view, so no window at sill height is seen; the high window above the desks is.
TEST(SensorVariant, TheWindowIsWhereThePathLooks) {
  for (const char* scene : {"room", "office"}) {
    SCOPED_TRACE(scene);
    SequenceOptions o;
    o.scene = scene;
    o.frames = 200;
    o.width = 160;
    o.height = 120;
    o.degraded = o.sensor = true;
    auto plan = plan_sequence(o);
    ASSERT_TRUE(plan.ok()) << plan.status().message();
    const Opening& op = plan->sensor->opening;
    EXPECT_GT(op.frames_in_view, 20);
    int frames_with_backdrop = 0;
    for (int k = 0; k < o.frames; k += 10) {
      SurfaceShares shares;
      render_sequence_frame(*plan, k, &shares);
      frames_with_backdrop += shares.backdrop > 0;
    }
    EXPECT_GE(frames_with_backdrop, 2);
    if (std::string(scene) == "room") {
      EXPECT_LT(op.lo.z(), 1.0 + 1e-3);  // a sill window
    } else {
      EXPECT_GE(op.lo.z(), 1.0 - 0.1);  // a high window (its sill snapped down to a grid line)
      EXPECT_NE(op.wall, 0);
    }
  }
}

TEST(SensorVariant, OptionsAreChecked) {
  SequenceOptions o = isolated();
  o.sensor_options.max_range_m = 0;
  EXPECT_EQ(o.Check().message(), "sensor: max_range_m must be in (0.1, 20] m");
  o = isolated();
  o.sensor_options.edge_shift_px = 6;
  EXPECT_EQ(o.Check().message(), "sensor: edge_shift_px must be in [-5, 5]");
  o = isolated();
  o.degraded = false;
  EXPECT_EQ(o.Check().message(), "the sensor variant includes the degraded one: set degraded too");
}

// Same options, any thread count: identical bytes; synth.json explains the effects and mesh.ply
// is the static ground truth (the window cut, no backdrop, no moving object).
TEST(SensorVariant, ByteIdenticalAndDescribedInSynthJson) {
  SequenceOptions o;
  o.scene = "office";
  o.seed = 5;
  o.frames = 16;
  o.width = 96;
  o.height = 72;
  o.degraded = o.sensor = true;
  o.path.burst_frames = 4;
  TempDir a, b;
  set_num_threads(1);
  auto sa = write_sequence(o, a.path());
  set_num_threads(2);
  auto sb = write_sequence(o, b.path());
  set_num_threads(0);
  ASSERT_TRUE(sa.ok()) << sa.status().message();
  ASSERT_TRUE(sb.ok());
  EXPECT_EQ(test::hash_tree(a.path()), test::hash_tree(b.path()));
  const auto j = nlohmann::json::parse(read_file(a.path() + "/synth.json").value());
  EXPECT_EQ(j.at("variant"), "sensor");
  const auto& s = j.at("sensor");
  EXPECT_EQ(s.at("max_range_m"), 4.0);
  EXPECT_EQ(s.at("color_gains").size(), 16u);
  EXPECT_EQ(s.at("opening_rect").at("lo").size(), 3u);
  EXPECT_EQ(s.at("moving_object").at("frames"), nlohmann::json::array({3, 9}));
  EXPECT_FALSE(s.at("materials").empty());
  // Per-frame surface shares; the moving object only in its frames [3, 9), seen in some of them.
  const auto& fs = s.at("frame_surfaces");
  double mover_seen = 0;
  for (const char* name : {"dark", "glossy", "backdrop", "mover"}) ASSERT_EQ(fs.at(name).size(), 16u) << name;
  for (int k = 0; k < 16; ++k) {
    const double mv = fs.at("mover")[k].get<double>();
    if (k < 3 || k >= 9) {
      EXPECT_EQ(mv, 0.0) << k;
    }
    mover_seen += mv;
  }
  EXPECT_GT(mover_seen, 0.0);
  auto mesh = read_ply(a.path() + "/mesh.ply");
  ASSERT_TRUE(mesh.ok());
  auto plan = plan_sequence(o);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(mesh->faces.size(), plan->sensor->gt_faces);
  EXPECT_EQ(j.at("triangles"), plan->sensor->gt_faces);
  EXPECT_LT(plan->sensor->gt_faces, plan->sensor->statics.mesh.faces.size());  // the backdrop is not in it
}

}  // namespace
}  // namespace unislam::synth
