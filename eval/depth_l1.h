// Depth L1 (docs/evaluation.md): z-depth of the ground-truth and reconstructed meshes rendered from
// seeded virtual views inside the ground-truth mesh's oriented bounding box, compared per pixel.
//   all-pixels  mean |D_gt - D_rec| over every pixel, zeros included (NICE-SLAM, ESLAM, Uni-SLAM)
//   gt-valid    mean over pixels with 0 < D_gt < 19, views with <= 100 such pixels skipped (Co-SLAM)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/mesh.h"
#include "core/se3.h"
#include "core/status.h"
#include "eval/stats.h"

namespace unislam::eval {

enum class DepthL1Variant { kAllPixels, kGtValid };
bool parse_depth_l1_variant(const std::string& name, DepthL1Variant* out);  // all-pixels|gt-valid
std::string to_string(DepthL1Variant v);

struct DepthL1Options {
  int views = 1000;
  int width = 500, height = 500;
  double focal_px = 300.0;       // fx = fy
  double principal_px = 249.5;   // cx = cy
  Vec3d extent_scale{0.3, 0.7, 0.7};   // applied to the OBB extents sorted ascending
  Vec3d origin_shift_m{0.0, 0.0, 0.4}; // world-frame shift of the sampling box (Replica: +0.4 z)
  Vec3d up_hint{0.0, 0.0, -1.0};
  double target_range_m = 1e4;   // look-at target uniform in [-r, r]^3 (rounded to 0.01 as NICE-SLAM)
  DepthL1Variant variant = DepthL1Variant::kAllPixels;
  double gt_valid_max_m = 19.0;
  int gt_valid_min_pixels = 100; // a view needs more than this many valid pixels
  float near_m = 0.01f, far_m = 10.0f;
  // Poses drawn and rejected per view, at most, when unseen points reject poses. A rejection
  // usually stops at one of the first points it projects, so even 1e5 draws take well under a
  // second; a short sequence's unseen points can reject thousands of draws per accepted view.
  int max_rejections = 100000;
  bool use_unseen = true;        // use the dataset's unseen points when present (false: numbers
                                 // comparable with runs that had none)
  PinholeCamera camera() const;
};

// How often the view sampling redrew a pose because it saw an unseen point.
struct DepthL1Redraws {
  size_t views_redrawn = 0;   // views whose first pose was rejected
  size_t draws_rejected = 0;  // rejected poses, all views together
  size_t most_rejected = 0;   // the most rejected poses of one view (headroom to max_rejections)
};

// Seeded virtual views (camera-to-world) in `gt`'s OBB; poses that see any of `unseen_points`
// (in front of the camera and inside the image, occlusion ignored) are redrawn, up to
// `max_rejections` times per view. Error when a view exhausts them: never fewer views than asked.
Result<std::vector<SE3d>> sample_depth_l1_views(const TriangleMesh& gt, const DepthL1Options& opt, uint64_t seed,
                                                const std::vector<Vec3f>& unseen_points = {},
                                                DepthL1Redraws* redraws = nullptr);

struct DepthL1Result {
  double depth_l1_m = 0;           // mean over used views of the per-view mean
  ErrorStats per_view_m;
  size_t views_used = 0, views_skipped = 0;
  uint64_t rays_cast = 0;
  std::string variant;
};

// Error when no view can be used (all skipped), the poses are empty, or a mesh is invalid.
Result<DepthL1Result> depth_l1(const TriangleMesh& gt, const TriangleMesh& rec, const std::vector<SE3d>& views,
                               const DepthL1Options& opt);

// Reads "x y z" lines or a PLY's vertices (the unseen-points file).
Result<std::vector<Vec3f>> read_points(const std::string& path);

}  // namespace unislam::eval
