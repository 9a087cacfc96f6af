// Unseen points: on a box room seen from one side they are the faces no camera sees (and the
// parts a sensor could not measure); Depth L1's views that would see them are redrawn, so a
// reconstruction lacking exactly those faces scores 0; the file round-trips its settings and bad
// files are refused with the file's name; the k-d tree's radius marking against brute force.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "core/rng.h"
#include "eval/depth_l1.h"
#include "eval/depth_pipeline.h"
#include "eval/knn.h"
#include "eval/protocol.h"
#include "eval/surface_sampling.h"
#include "eval/unseen_points.h"
#include "tests/eval/fixtures.h"
#include "tests/support/temp_dir.h"

namespace unislam::eval {
namespace {

// The room [0, 4] x [0, 3] x [0, 3]; the +x wall is the one the cameras look at.
constexpr float kWallX = 4.0f;
TriangleMesh room() { return testing::box(Vec3f(0, 0, 0), Vec3f(kWallX, 3, 3), 8); }

// A 101 x 101 camera whose outermost pixel rays reach the +x wall's edges exactly from 3 m
// (half width 50 px / f 100 px * 3 m = 1.5 m), so it sees the whole wall and no other face.
PinholeCamera wall_camera() {
  PinholeCamera k;
  k.width = k.height = 101;
  k.fx = k.fy = 100;
  k.cx = k.cy = 50;
  return k;
}

// Looking along +x from (x, 1.5, 1.5): camera x = -world y, camera y = -world z.
SE3d looking_plus_x(double x) {
  SE3d p = SE3d::Identity();
  p.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  p.translation() = Vec3d(x, 1.5, 1.5);
  return p;
}

SE3d looking_minus_x(double x) {
  SE3d p = SE3d::Identity();
  p.linear() << 0, 0, -1, 1, 0, 0, 0, -1, 0;
  p.translation() = Vec3d(x, 1.5, 1.5);
  return p;
}

using Key = std::array<float, 3>;
std::set<Key> as_set(const std::vector<Vec3f>& pts) {
  std::set<Key> s;
  for (const Vec3f& p : pts) s.insert({p.x(), p.y(), p.z()});
  return s;
}

UnseenOptions small_unseen() {
  UnseenOptions o;
  o.samples = 20000;
  o.seed = 3;
  o.frame_stride = 1;
  o.seen_radius_m = 0.05;
  return o;
}

TEST(EvalUnseen, BoxRoomSeenFromOneSideLeavesTheOtherFacesUnseen) {
  const TriangleMesh gt = room();
  CullingCameras cams;
  cams.camera = wall_camera();
  cams.world_from_cam = {looking_plus_x(1.0)};
  const UnseenOptions o = small_unseen();
  auto u = compute_unseen_points(gt, cams, o);
  ASSERT_TRUE(u.ok()) << u.status().message();
  EXPECT_EQ(u->frames_used, 1u);
  // The same samples, drawn independently: a sample farther than r from the +x wall is unseen;
  // one on the wall or within r - 2 cm of it (hits are 3 cm apart) is seen.
  auto samples = sample_surface(gt, o.samples, o.seed);
  ASSERT_TRUE(samples.ok());
  const std::set<Key> unseen = as_set(u->points);
  size_t must_unseen = 0;
  for (const Vec3f& s : *samples) {
    const bool found = unseen.count({s.x(), s.y(), s.z()}) > 0;
    if (s.x() < kWallX - o.seen_radius_m) {
      ++must_unseen;
      EXPECT_TRUE(found) << s.transpose();
    } else if (s.x() > kWallX - o.seen_radius_m + 0.02) {
      EXPECT_FALSE(found) << s.transpose();
    }
  }
  // Five of the six faces (all but the 3 x 3 m wall of 66 m^2), less the bands next to the wall.
  EXPECT_GT(must_unseen, o.samples * 55 / 66 * 9 / 10);
  EXPECT_LE(u->points.size(), o.samples - o.samples * 9 / 66 * 9 / 10);
}

TEST(EvalUnseen, EveryKthFrameCasts) {
  // Frame 1 looks at the -x wall: seen with k = 1, unseen with k = 2 (only frame 0 casts).
  const TriangleMesh gt = room();
  CullingCameras cams;
  cams.camera = wall_camera();
  cams.world_from_cam = {looking_plus_x(1.0), looking_minus_x(3.0)};
  UnseenOptions o = small_unseen();
  auto both = compute_unseen_points(gt, cams, o);
  o.frame_stride = 2;
  auto first = compute_unseen_points(gt, cams, o);
  ASSERT_TRUE(both.ok() && first.ok());
  EXPECT_EQ(both->frames_used, 2u);
  EXPECT_EQ(first->frames_used, 1u);
  size_t minus_wall_both = 0, minus_wall_first = 0;
  for (const Vec3f& p : both->points) minus_wall_both += p.x() < 1e-4f;
  for (const Vec3f& p : first->points) minus_wall_first += p.x() < 1e-4f;
  EXPECT_EQ(minus_wall_both, 0u);
  EXPECT_GT(minus_wall_first, o.samples * 9 / 66 * 8 / 10);
}

TEST(EvalUnseen, InvalidSensorDepthAndOccludersLeaveSurfacesUnseen) {
  // Sensor depth: none (0) in the upper half of the image (world z > 1.5), an occluder the mesh
  // lacks at 1 m in the columns u < 25 (world y > 2.25), elsewhere the wall at 3 m plus 2 cm.
  const TriangleMesh gt = room();
  CullingCameras cams;
  cams.camera = wall_camera();
  cams.world_from_cam = {looking_plus_x(1.0)};
  cams.sensor_depth = [](size_t) -> Result<DepthImage> {
    DepthImage d(101, 101, 1, 3.02f);
    for (int v = 0; v < 101; ++v)
      for (int u = 0; u < 101; ++u) {
        if (v < 50) d.at(u, v) = 0.0f;
        else if (u < 25) d.at(u, v) = 1.0f;
      }
    return d;
  };
  const UnseenOptions o = small_unseen();
  auto u = compute_unseen_points(gt, cams, o);
  ASSERT_TRUE(u.ok()) << u.status().message();
  auto samples = sample_surface(gt, o.samples, o.seed);
  ASSERT_TRUE(samples.ok());
  const std::set<Key> unseen = as_set(u->points);
  const float r = static_cast<float>(o.seen_radius_m);
  size_t checked_unseen = 0, checked_seen = 0;
  for (const Vec3f& s : *samples) {
    if (s.x() < kWallX - 1e-4f) continue;  // the +x wall only
    const bool found = unseen.count({s.x(), s.y(), s.z()}) > 0;
    if (s.z() > 1.5f + r || s.y() > 2.25f + r) {
      EXPECT_TRUE(found) << s.transpose();
      ++checked_unseen;
    } else if (s.z() < 1.5f - 0.02f && s.y() < 2.25f - 0.02f) {
      EXPECT_FALSE(found) << s.transpose();
      ++checked_seen;
    }
  }
  EXPECT_GT(checked_unseen, 100u);
  EXPECT_GT(checked_seen, 100u);
  // A depth image of the wrong size is an error that says so.
  cams.sensor_depth = [](size_t) -> Result<DepthImage> { return DepthImage(50, 50, 1, 1.0f); };
  auto bad = compute_unseen_points(gt, cams, o);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("50x50"), std::string::npos) << bad.status().message();
}

// The unseen points of the one-sided room, as Depth L1 would read them.
std::vector<Vec3f> one_sided_unseen(size_t samples) {
  CullingCameras cams;
  cams.camera = wall_camera();
  cams.world_from_cam = {looking_plus_x(1.0)};
  UnseenOptions o = small_unseen();
  o.samples = samples;
  auto u = compute_unseen_points(room(), cams, o);
  EXPECT_TRUE(u.ok());
  return u.ok() ? u->points : std::vector<Vec3f>{};
}

// A narrow Depth L1 camera (11 degrees), so views that see the +x wall alone exist.
DepthL1Options narrow_views() {
  DepthL1Options o;
  o.width = o.height = 40;
  o.focal_px = 200;
  o.principal_px = 19.5;
  o.views = 20;
  o.origin_shift_m = Vec3d::Zero();
  return o;
}

bool sees_a_point(const DepthL1Options& o, const SE3d& view, const std::vector<Vec3f>& pts) {
  const PinholeCamera k = o.camera();
  for (const Vec3f& p : pts) {
    const Vec3d pc = view.inverse() * p.cast<double>();
    if (!(pc.z() > 0)) continue;
    const double u = k.fx * pc.x() / pc.z() + k.cx, v = k.fy * pc.y() / pc.z() + k.cy;
    if (u >= 0 && u <= k.width - 1 && v >= 0 && v <= k.height - 1) return true;
  }
  return false;
}

TEST(EvalUnseen, ViewsThatSeeUnseenPointsAreRedrawn) {
  const std::vector<Vec3f> unseen = one_sided_unseen(50000);
  ASSERT_FALSE(unseen.empty());
  const TriangleMesh gt = room();
  const DepthL1Options o = narrow_views();
  DepthL1Redraws redraws;
  auto views = sample_depth_l1_views(gt, o, 11, unseen, &redraws);
  ASSERT_TRUE(views.ok()) << views.status().message();
  ASSERT_EQ(views->size(), 20u);
  for (const SE3d& v : *views) EXPECT_FALSE(sees_a_point(o, v, unseen));
  EXPECT_GT(redraws.views_redrawn, 0u);
  EXPECT_GE(redraws.draws_rejected, redraws.views_redrawn);
  // Without the points, the same seed's views do see them.
  auto plain = sample_depth_l1_views(gt, o, 11);
  ASSERT_TRUE(plain.ok());
  size_t seeing = 0;
  for (const SE3d& v : *plain) seeing += sees_a_point(o, v, unseen);
  EXPECT_GT(seeing, 0u);

  // A reconstruction that lacks the faces far from the +x wall (all vertices at x <= 3.5): the
  // redrawn views never see where it differs, the plain ones do.
  std::vector<bool> keep(gt.faces.size());
  for (size_t f = 0; f < gt.faces.size(); ++f) {
    float max_x = 0;
    for (int c = 0; c < 3; ++c) max_x = std::max(max_x, gt.vertices[gt.faces[f][c]].x());
    keep[f] = max_x > 3.5f + 1e-4f;
  }
  const TriangleMesh rec = gt.filter_faces(keep);
  auto with = depth_l1(gt, rec, *views, o), without = depth_l1(gt, rec, *plain, o);
  ASSERT_TRUE(with.ok() && without.ok());
  EXPECT_LT(with->depth_l1_m, 1e-4);
  EXPECT_GT(without->depth_l1_m, 0.05);
}

TEST(EvalUnseen, TooFewViewsIsAnErrorNotFewerViews) {
  // Unseen points all over the room: every pose from inside sees some.
  auto everywhere = sample_surface(room(), 20000, 1);
  ASSERT_TRUE(everywhere.ok());
  DepthL1Options o = narrow_views();
  o.max_rejections = 30;
  auto views = sample_depth_l1_views(room(), o, 4, *everywhere);
  ASSERT_FALSE(views.ok());
  const std::string& m = views.status().message();
  EXPECT_NE(m.find("found only 0 of the 20 views"), std::string::npos) << m;
  EXPECT_NE(m.find("max_rejections"), std::string::npos) << m;
}

TEST(EvalUnseen, FileRoundTripsPointsAndSettings) {
  UnseenPoints u;
  u.recorded = true;
  u.options = small_unseen();
  u.options.frame_stride = 7;
  u.options.seen_radius_m = 0.042;
  u.options.far_m = 6.5f;
  u.frames_used = 3;
  u.frames_total = 21;
  u.hits_seen = 12345;
  u.points = {{1.0f, 2.0f, 3.0f}, {-0.125f, 1e-3f, 7.5f}};
  const test::TempDir tmp;
  const std::string path = tmp.file("unseen.ply");
  ASSERT_TRUE(write_unseen_points(path, u).ok());
  auto back = read_unseen_points(path);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_TRUE(back->recorded);
  EXPECT_EQ(back->points, u.points);
  EXPECT_EQ(back->options.samples, 20000u);
  EXPECT_EQ(back->options.seed, 3u);
  EXPECT_EQ(back->options.frame_stride, 7);
  EXPECT_EQ(back->options.seen_radius_m, 0.042);
  EXPECT_EQ(back->options.far_m, 6.5f);
  EXPECT_EQ(back->frames_used, 3u);
  EXPECT_EQ(back->frames_total, 21u);
  // Every sample seen: an empty but recorded file is valid.
  u.points.clear();
  ASSERT_TRUE(write_unseen_points(path, u).ok());
  auto none = read_unseen_points(path);
  ASSERT_TRUE(none.ok()) << none.status().message();
  EXPECT_TRUE(none->points.empty());
}

void expect_refused(const std::string& path, const std::string& what) {
  auto r = read_unseen_points(path);
  ASSERT_FALSE(r.ok()) << path;
  EXPECT_NE(r.status().message().find(path), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find(what), std::string::npos) << r.status().message();
}

TEST(EvalUnseen, BadFilesAreRefusedNamingTheFile) {
  const test::TempDir tmp;
  expect_refused(tmp.file("missing.ply"), "missing.ply");
  std::ofstream(tmp.file("empty.ply")).close();
  expect_refused(tmp.file("empty.ply"), "empty.ply");
  std::ofstream(tmp.file("empty.txt")).close();
  expect_refused(tmp.file("empty.txt"), "no points");
  UnseenPoints u;
  u.recorded = true;
  u.options = small_unseen();
  u.points = {{1.0f, std::numeric_limits<float>::quiet_NaN(), 3.0f}};
  ASSERT_TRUE(write_unseen_points(tmp.file("nan.ply"), u).ok());
  expect_refused(tmp.file("nan.ply"), "not finite");
  // Truncated: the header promises one point, the data stops short.
  u.points = {{1.0f, 2.0f, 3.0f}};
  ASSERT_TRUE(write_unseen_points(tmp.file("cut.ply"), u).ok());
  ASSERT_TRUE(write_unseen_points(tmp.file("good.ply"), u).ok());
  std::filesystem::resize_file(tmp.file("cut.ply"), std::filesystem::file_size(tmp.file("cut.ply")) - 4);
  auto cut = read_unseen_points(tmp.file("cut.ply"));
  EXPECT_FALSE(cut.ok());
  // A recorded setting that is not a finite number.
  {
    std::ifstream in(tmp.file("good.ply"), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string from = "seen_radius_m 0.05\n";
    ASSERT_NE(bytes.find(from), std::string::npos);
    bytes.replace(bytes.find(from), from.size(), "seen_radius_m nan\n");
    std::ofstream(tmp.file("radius.ply"), std::ios::binary) << bytes;
  }
  expect_refused(tmp.file("radius.ply"), "seen_radius_m");
}

TEST(EvalUnseen, PipelineUsesTheFileBesideTheGroundTruthUnlessTurnedOff) {
  const test::TempDir tmp;
  const TriangleMesh gt = room();
  ASSERT_TRUE(write_ply(tmp.file("mesh.ply"), gt).ok());
  ASSERT_TRUE(write_ply(tmp.file("rec.ply"), gt).ok());
  EvalProtocol p = *protocol_preset("nice-slam");
  p.icp = false;
  p.depth_l1 = narrow_views();
  p.depth_l1.views = 5;
  DepthEvalInputs in{tmp.file("mesh.ply"), tmp.file("rec.ply")};
  // No unseen.ply yet: sampled without, and the result says why.
  auto plain = evaluate_depth_l1(in, p);
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_FALSE(plain->unseen.used);
  EXPECT_NE(to_json(*plain)["unseen_points"]["reason"].get<std::string>().find("no unseen.ply"), std::string::npos);

  UnseenPoints u;
  u.recorded = true;
  u.options = small_unseen();
  u.points = one_sided_unseen(20000);
  ASSERT_TRUE(write_unseen_points(tmp.file("unseen.ply"), u).ok());
  auto used = evaluate_depth_l1(in, p);
  ASSERT_TRUE(used.ok()) << used.status().message();
  const nlohmann::json j = to_json(*used);
  EXPECT_TRUE(j["unseen_points"]["used"].get<bool>());
  EXPECT_EQ(j["unseen_points"]["points"].get<size_t>(), u.points.size());
  EXPECT_EQ(j["unseen_points"]["sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(j["unseen_points"]["views_redrawn"].get<size_t>(), used->unseen.redraws.views_redrawn);
  EXPECT_GT(used->unseen.redraws.views_redrawn, 0u);
  EXPECT_EQ(j["unseen_points"]["recorded"]["seen_radius_m"].get<double>(), 0.05);
  for (const SE3d& v : used->views) EXPECT_FALSE(sees_a_point(p.depth_l1, v, u.points));
  EXPECT_NE(to_text(*used).find("unseen points: " + tmp.file("unseen.ply")), std::string::npos);

  p.depth_l1.use_unseen = false;
  auto off = evaluate_depth_l1(in, p);
  ASSERT_TRUE(off.ok());
  EXPECT_FALSE(off->unseen.used);
  EXPECT_NE(off->unseen.reason.find("use_unseen=false"), std::string::npos);
  // Naming a file while the protocol turns them off is a contradiction, not a silent choice.
  in.unseen_points = tmp.file("unseen.ply");
  EXPECT_FALSE(evaluate_depth_l1(in, p).ok());
  // A corrupt unseen.ply is an error naming it, not a run without.
  p.depth_l1.use_unseen = true;
  in.unseen_points.clear();
  std::ofstream(tmp.file("unseen.ply"), std::ios::trunc) << "not a ply\n";
  auto bad = evaluate_depth_l1(in, p);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("unseen.ply"), std::string::npos) << bad.status().message();
}

TEST(EvalKnn, MarkWithinMatchesBruteForce) {
  Rng rng(5);
  std::vector<Vec3f> pts(3000), queries(500);
  for (auto& p : pts) p = Vec3f(rng.uniformf(), rng.uniformf(), rng.uniformf());
  for (auto& q : queries) q = Vec3f(rng.uniformf(), rng.uniformf(), rng.uniformf());
  const PointKdTree tree(pts);
  std::vector<uint8_t> flags(pts.size(), 0);
  const float r = 0.04f;
  tree.mark_within(queries.data(), queries.size(), r, flags.data());
  size_t marked = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    bool expect = false;
    for (const Vec3f& q : queries) expect = expect || (pts[i] - q).squaredNorm() < r * r;
    EXPECT_EQ(flags[i] != 0, expect) << i;
    marked += expect;
  }
  EXPECT_GT(marked, 100u);
  EXPECT_LT(marked, pts.size());
}

}  // namespace
}  // namespace unislam::eval
