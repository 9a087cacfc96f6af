// Whole sequences on disk: byte-identical output for the same options (any thread count), depth
// re-cast against the written mesh.ply at the written poses, the texture colour at a known pixel,
// TUM and Replica layouts agreeing, and the degraded variant's invalid fraction and noise.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/mesh.h"
#include "core/parallel.h"
#include "core/raycaster.h"
#include "core/trajectory.h"
#include "datasets/synth/render.h"
#include "datasets/synth/sequence.h"
#include "tests/datasets/synth/synth_test_util.h"

namespace unislam::synth {
namespace {
using test::TempDir;

SequenceOptions small(const std::string& scene, bool degraded, OutputFormat format) {
  SequenceOptions o;
  o.scene = scene;
  o.seed = 2;
  o.frames = 30;
  o.width = 160;
  o.height = 120;
  o.degraded = degraded;
  o.format = format;
  if (degraded) o.path.burst_frames = 8;
  return o;
}

nlohmann::json read_json(const std::string& path) { return nlohmann::json::parse(read_file(path).value()); }

PinholeCamera camera_from_json(const std::string& path) {
  const auto j = read_json(path);
  PinholeCamera c;
  c.width = j.at("width");
  c.height = j.at("height");
  c.fx = j.at("fx");
  c.fy = j.at("fy");
  c.cx = j.at("cx");
  c.cy = j.at("cy");
  return c;
}

std::string numbered(const char* fmt, int k) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, k);
  return buf;
}
std::string replica_depth(int k) { return numbered("results/depth%06d.png", k); }
std::string replica_color(int k) { return numbered("results/frame%06d.jpg", k); }

TEST(SynthSequence, SameOptionsGiveByteIdenticalFilesForAnyThreadCount) {
  // Clean in the Replica layout, degraded in the TUM layout: both variants and both writers.
  for (const auto& [degraded, f] : {std::pair{false, OutputFormat::kReplica}, std::pair{true, OutputFormat::kTum}}) {
    {
      const SequenceOptions o = small("thin", degraded, f);
      TempDir a, b;
      set_num_threads(1);
      ASSERT_TRUE(write_sequence(o, a.path()).ok());
      set_num_threads(2);
      ASSERT_TRUE(write_sequence(o, b.path()).ok());
      set_num_threads(0);
      const auto ha = test::hash_tree(a.path()), hb = test::hash_tree(b.path());
      EXPECT_EQ(ha.size(), static_cast<size_t>(2 * o.frames + (f == OutputFormat::kTum ? 7 : 5)));
      EXPECT_EQ(ha, hb) << "degraded " << degraded;
    }
  }
  // And another seed gives another scene.
  TempDir a, c;
  SequenceOptions o = small("room", false, OutputFormat::kReplica);
  ASSERT_TRUE(write_sequence(o, a.path()).ok());
  o.seed = 3;
  ASSERT_TRUE(write_sequence(o, c.path()).ok());
  EXPECT_NE(sha256_file(a.file("mesh.ply")).value(), sha256_file(c.file("mesh.ply")).value());
}

TEST(SynthSequence, WrittenDepthMatchesRecastAgainstWrittenMesh) {
  for (const char* scene : {"room", "thin"}) {
    const SequenceOptions o = small(scene, false, OutputFormat::kReplica);
    TempDir dir;
    ASSERT_TRUE(write_sequence(o, dir.path()).ok());
    // Only what is on disk: mesh.ply, traj.txt, cam.json, the depth PNGs.
    const TriangleMesh mesh = read_ply(dir.file("mesh.ply")).value();
    const Trajectory traj = read_trajectory(dir.file("traj.txt"), TrajectoryFormat::kReplica).value();
    const PinholeCamera cam = camera_from_json(dir.file("cam.json"));
    const double scale = read_json(dir.file("cam.json")).at("depth_scale");
    EXPECT_EQ(scale, 6553.5);
    ASSERT_EQ(traj.size(), static_cast<size_t>(o.frames));
    RayCaster caster(mesh);
    size_t total = 0, within = 0, valid = 0;
    for (int k = 0; k < o.frames; ++k) {
      const DepthImage written = read_depth_png(dir.file(replica_depth(k)), scale).value();
      const CameraRender r = caster.render(cam, traj.world_from_cam[k]);
      ASSERT_EQ(written.width, cam.width);
      for (size_t i = 0; i < written.data.size(); ++i) {
        ++total;
        valid += written.data[i] > 0;
        // Rounded to the nearest unit: within half a quantisation step (plus float slack).
        within += std::abs(written.data[i] - r.depth_m.data[i]) <= 0.5 / scale + 1e-6;
      }
    }
    EXPECT_EQ(valid, total) << scene;  // a closed room: every pixel sees a surface
    EXPECT_GE(static_cast<double>(within), 0.9999 * total) << scene;
  }
}

TEST(SynthSequence, KnownPixelHasTheTextureColour) {
  // TUM colour is lossless PNG: with one colour ray per pixel the written pixel is the texture at
  // the exact hit, rounded.
  SequenceOptions o = small("office", false, OutputFormat::kTum);
  o.pixel_samples = 1;
  TempDir dir;
  ASSERT_TRUE(write_sequence(o, dir.path()).ok());
  const SequencePlan plan = plan_sequence(o).value();  // for the per-face materials
  const TriangleMesh mesh = read_ply(dir.file("mesh.ply")).value();
  ASSERT_EQ(mesh.faces, plan.scene.mesh.faces);
  const Trajectory gt = read_trajectory(dir.file("groundtruth.txt"), TrajectoryFormat::kTum).value();
  const PinholeCamera cam = camera_from_json(dir.file("cam.json"));
  RayCaster caster(mesh);
  CameraRenderOptions ro;
  ro.want_prim_id = true;
  ro.want_barycentrics = true;
  for (int k : {0, 17}) {
    const CameraRender r = caster.render(cam, gt.world_from_cam[k], ro);
    const ImageU8 rgb = read_rgb8(dir.path() + "/rgb/" + (k == 0 ? "0.000000" : "0.566667") + ".png").value();
    for (const auto& [j, i] : {std::pair{80, 60}, std::pair{3, 4}, std::pair{150, 111}}) {
      const int32_t prim = r.prim_id.at(j, i);
      ASSERT_GE(prim, 0);
      const float u = r.barycentrics.at(j, i, 0), v = r.barycentrics.at(j, i, 1);
      const auto& f = mesh.faces[prim];
      const Vec3f p = (1 - u - v) * mesh.vertices[f[0]] + u * mesh.vertices[f[1]] + v * mesh.vertices[f[2]];
      // Independent of the renderer's barycentrics: the hit also lies on the camera ray at depth t.
      const Vec3d ray = gt.world_from_cam[k].linear() * cam.pixel_center_ray(j, i);
      const Vec3d p_ray = gt.world_from_cam[k].translation() + r.depth_m.at(j, i) * ray;
      EXPECT_LT((p.cast<double>() - p_ray).norm(), 1e-4);
      const Vec3f c = plan.scene.color_at(prim, p) * 255.0f;
      // Rounded to 8 bits (0.5), plus the colour change over the <= 0.1 mm between the two
      // constructions of the hit point.
      for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(rgb.at(j, i, ch), c[ch], 0.6) << k << " " << j << "," << i;
    }
  }
}

TEST(SynthSequence, KnownPixelIsTheMeanTextureOverItsArea) {
  // The default: 3 x 3 colour rays per pixel. Oracle: one ray cast by hand through each sub-pixel
  // centre (j + (s + 1/2)/3 - 1/2, i + (t + 1/2)/3 - 1/2), the texture at its hit, averaged.
  const SequenceOptions o = small("office", false, OutputFormat::kTum);
  ASSERT_EQ(o.pixel_samples, 3);
  TempDir dir;
  ASSERT_TRUE(write_sequence(o, dir.path()).ok());
  const SequencePlan plan = plan_sequence(o).value();
  const Trajectory gt = read_trajectory(dir.file("groundtruth.txt"), TrajectoryFormat::kTum).value();
  const PinholeCamera cam = camera_from_json(dir.file("cam.json"));
  const ImageU8 rgb = read_rgb8(dir.path() + "/rgb/0.000000.png").value();
  const SE3d& pose = gt.world_from_cam[0];
  int differs_from_centre = 0;
  for (const auto& [j, i] : {std::pair{80, 60}, std::pair{3, 4}, std::pair{150, 111}, std::pair{40, 90}}) {
    std::vector<Ray> rays;
    for (int t = 0; t < 3; ++t)
      for (int u = 0; u < 3; ++u) {
        const double x = j + (u + 0.5) / 3 - 0.5, y = i + (t + 0.5) / 3 - 0.5;
        Ray ray;
        ray.origin = pose.translation().cast<float>();
        ray.direction = (pose.linear() * Vec3d((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0)).cast<float>();
        ray.t_near = 0.01f;
        ray.t_far = 20.0f;
        rays.push_back(ray);
      }
    const std::vector<RayHit> hits = plan.caster->cast(rays);
    Vec3f mean = Vec3f::Zero();
    for (size_t k = 0; k < hits.size(); ++k) {
      ASSERT_TRUE(hits[k].hit());
      mean += plan.scene.color_at(hits[k].prim_id, rays[k].origin + hits[k].t * rays[k].direction) / 9.0f;
    }
    const Vec3f centre = plan.scene.color_at(hits[4].prim_id, rays[4].origin + hits[4].t * rays[4].direction);
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(rgb.at(j, i, ch), 255.0f * mean[ch], 0.6) << j << "," << i;
    if ((255.0f * (centre - mean)).cwiseAbs().maxCoeff() > 1.0f) ++differs_from_centre;
  }
  EXPECT_GT(differs_from_centre, 0);  // somewhere the area colour is not the centre ray's
}

TEST(SynthSequence, ReplicaJpegIsCloseToTheExactColour) {
  const SequenceOptions o = small("room", false, OutputFormat::kReplica);
  TempDir dir;
  ASSERT_TRUE(write_sequence(o, dir.path()).ok());
  const SequencePlan plan = plan_sequence(o).value();
  const RgbdImage exact = render_sequence_frame(plan, 5);
  const ImageU8 jpg = read_rgb8(dir.file(replica_color(5))).value();
  double err = 0;
  for (size_t i = 0; i < jpg.data.size(); ++i) err += std::abs(jpg.data[i] / 255.0 - exact.color.data[i]);
  EXPECT_LT(err / jpg.data.size(), 0.03);
}

TEST(SynthSequence, TumAndReplicaLayoutsAgree) {
  const SequenceOptions rep = small("room", false, OutputFormat::kReplica);
  const SequenceOptions tum = small("room", false, OutputFormat::kTum);
  TempDir dr, dt;
  ASSERT_TRUE(write_sequence(rep, dr.path()).ok());
  ASSERT_TRUE(write_sequence(tum, dt.path()).ok());
  const Trajectory a = read_trajectory(dr.file("traj.txt"), TrajectoryFormat::kReplica).value();
  const Trajectory b = read_trajectory(dt.file("groundtruth.txt"), TrajectoryFormat::kTum).value();
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_LT((a.world_from_cam[k].matrix() - b.world_from_cam[k].matrix()).norm(), 1e-9);
    EXPECT_NEAR(b.timestamps[k], k / 30.0, 1e-6);
  }
  EXPECT_EQ(read_json(dt.file("cam.json")).at("depth_scale"), 5000.0);
  EXPECT_EQ(sha256_file(dr.file("mesh.ply")).value(), sha256_file(dt.file("mesh.ply")).value());
  // rgb.txt and depth.txt list every frame at its 30 Hz stamp, and the files exist.
  for (const char* list : {"rgb.txt", "depth.txt"}) {
    std::istringstream in(read_file(dt.file(list)).value());
    std::string line;
    int k = 0;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ls(line);
      double t;
      std::string rel;
      ls >> t >> rel;
      EXPECT_NEAR(t, k / 30.0, 1e-6);
      EXPECT_TRUE(std::filesystem::exists(dt.file(rel))) << rel;
      ++k;
    }
    EXPECT_EQ(k, tum.frames);
  }
  // Same depth in both: TUM units are 5000 per metre.
  const ImageU16 raw = read_u16(dt.file("depth/0.000000.png")).value();
  const DepthImage d = read_depth_png(dr.file(replica_depth(0)), 6553.5).value();
  for (size_t i = 0; i < raw.data.size(); i += 37) EXPECT_NEAR(raw.data[i] / 5000.0, d.data[i], 1.0 / 5000 + 1.0 / 6553.5);
  // bounds.json holds the mesh with a margin and the room box.
  const auto bj = read_json(dr.file("bounds.json"));
  const TriangleMesh mesh = read_ply(dr.file("mesh.ply")).value();
  Vec3f lo, hi;
  mesh.bounds(&lo, &hi);
  for (int ax = 0; ax < 3; ++ax) {
    EXPECT_LT(bj["bounds"][ax][0].get<double>(), lo[ax]);
    EXPECT_GT(bj["bounds"][ax][1].get<double>(), hi[ax]);
    EXPECT_NEAR(bj["bounds"][ax][1].get<double>() - hi[ax], 0.1, 1e-5);
  }
  EXPECT_NEAR(bj["room"][2][1].get<double>(), hi.z(), 1e-5);
}

TEST(SynthSequence, DegradedVariantHasTheStatedInvalidFractionAndNoise) {
  const SequenceOptions o = small("thin", true, OutputFormat::kReplica);
  TempDir dir;
  ASSERT_TRUE(write_sequence(o, dir.path()).ok());
  const auto sj = read_json(dir.file("synth.json"));
  const int b0 = sj["path"]["burst_begin"], b1 = sj["path"]["burst_end"];
  EXPECT_EQ(b1 - b0, 8);
  const TriangleMesh mesh = read_ply(dir.file("mesh.ply")).value();
  const Trajectory traj = read_trajectory(dir.file("traj.txt"), TrajectoryFormat::kReplica).value();
  const PinholeCamera cam = camera_from_json(dir.file("cam.json"));
  RayCaster caster(mesh);
  const int border = 2, w = cam.width, h = cam.height;
  const double border_frac = 1.0 - static_cast<double>((w - 2 * border) * (h - 2 * border)) / (w * h);
  const double expected = border_frac + (1 - border_frac) * (0.05 + 0.95 * 0.01);
  double invalid = 0, z2 = 0, n_valid = 0;
  int recast_misses = 0;
  for (int k = 0; k < o.frames; ++k) {
    const DepthImage d = read_depth_png(dir.file(replica_depth(k)), 6553.5).value();
    const CameraRender clean = caster.render(cam, traj.world_from_cam[k]);
    for (size_t i = 0; i < d.data.size(); ++i) {
      if (d.data[i] == 0) {
        ++invalid;
        continue;
      }
      const double z = clean.depth_m.data[i], sigma = 0.0012 * z * z;
      if (z == 0) {  // the re-cast slipped through a triangle edge (the writer re-casts those)
        ++recast_misses;
        continue;
      }
      z2 += (d.data[i] - z) * (d.data[i] - z) / (sigma * sigma);
      ++n_valid;
    }
  }
  const double frac = invalid / (static_cast<double>(o.frames) * w * h);
  EXPECT_NEAR(frac, expected, 0.005) << "expected " << expected;
  // Residuals against the clean depth at the same pose are N(0, sigma(z)) (plus quantisation).
  EXPECT_NEAR(std::sqrt(z2 / n_valid), 1.0, 0.05);
  EXPECT_LE(recast_misses, 10);
}

TEST(SynthSequence, BurstFramesAreMotionBlurred) {
  const SequenceOptions o = small("room", true, OutputFormat::kTum);
  const SequencePlan plan = plan_sequence(o).value();
  ASSERT_GT(plan.path.burst_begin, 0);
  auto blur_of = [&](int k) {
    const RgbdImage deg = render_sequence_frame(plan, k);
    const ImageF sharp = render_color_area(plan.scene, *plan.caster, plan.camera, plan.path.world_from_cam[k],
                                           o.pixel_samples);
    double e = 0;
    for (size_t i = 0; i < deg.color.data.size(); ++i) e += std::abs(deg.color.data[i] - sharp.data[i]);
    return e / deg.color.data.size();
  };
  EXPECT_EQ(blur_of(plan.path.burst_begin - 1), 0.0);      // before the burst: sharp
  EXPECT_GT(blur_of(plan.path.burst_begin + 2), 0.01);     // inside: blurred
}

TEST(SynthSequence, BadOptionsNameTheField) {
  SequenceOptions o = small("room", false, OutputFormat::kReplica);
  o.frames = 1;
  TempDir dir;
  auto r = write_sequence(o, dir.path());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("frames"), std::string::npos);
  o = small("attic", false, OutputFormat::kReplica);
  r = write_sequence(o, dir.path());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("attic"), std::string::npos);
  o = small("room", false, OutputFormat::kReplica);
  o.width = 4;
  EXPECT_NE(o.Check().message().find("size"), std::string::npos);
  o = small("room", true, OutputFormat::kReplica);
  o.degrade.dropout = -1;
  EXPECT_NE(o.Check().message().find("dropout"), std::string::npos);
}

TEST(SynthSequence, DefaultCameraFollowsTheOpenCvConvention) {
  const PinholeCamera c = default_camera(640, 480);
  EXPECT_EQ(c.fx, 525.0);
  EXPECT_EQ(c.fy, 525.0);
  EXPECT_EQ(c.cx, 319.5);
  EXPECT_EQ(c.cy, 239.5);
  EXPECT_EQ(c.Check().message(), "");
}

}  // namespace
}  // namespace unislam::synth
