// Reconstruction metrics (docs/evaluation.md): accuracy, completion, completion ratio (strict <),
// Chamfer-L1, precision / recall / F-score, from two sample sets, in two variants:
//   sample-to-sample: distance to the nearest sample of the other mesh (the published numbers;
//                     has a sampling floor even for a perfect mesh),
//   point-to-mesh:    distance to the other mesh's surface (exact closest point; 0 when perfect).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/mesh.h"
#include "core/se3.h"

namespace unislam::eval {

struct ReconMetricsOptions {
  std::vector<double> completion_ratio_thresholds_m{0.05};
  double fscore_threshold_m = 0.05;
};

struct ReconMetrics {
  std::string variant;         // "sample-to-sample" or "point-to-mesh"
  double accuracy_m = 0;       // mean over reconstruction samples of the distance to GT
  double completion_m = 0;     // mean over GT samples of the distance to the reconstruction
  double chamfer_l1_m = 0;     // (accuracy + completion) / 2
  std::vector<std::pair<double, double>> completion_ratio;  // (threshold m, fraction in [0,1])
  double fscore_threshold_m = 0;
  double precision = 0, recall = 0, fscore = 0;  // fractions in [0,1]
  size_t rec_count = 0, gt_count = 0;
};

// From precomputed distances (rec -> gt and gt -> rec). Both must be non-empty.
ReconMetrics recon_metrics_from_distances(const std::vector<float>& rec_to_gt_m,
                                          const std::vector<float>& gt_to_rec_m,
                                          const ReconMetricsOptions& opt, const std::string& variant);

// Distances of `queries` to the nearest of `targets` (exact, KD-tree).
std::vector<float> nearest_point_distances(const std::vector<Vec3f>& queries, const std::vector<Vec3f>& targets);
// Distances of `queries` to the surface of `mesh` (core RayCaster::closest_point, exact).
// `upper_bounds_m` (optional, one per query): a known upper bound of each distance, e.g. the
// distance to the nearest sample of that mesh; it only speeds the search up.
std::vector<float> point_to_mesh_distances(const std::vector<Vec3f>& queries, const TriangleMesh& mesh,
                                           const std::vector<float>* upper_bounds_m = nullptr);

// Both variants from the two sample sets (and the two meshes for point-to-mesh).
ReconMetrics sample_to_sample_metrics(const std::vector<Vec3f>& rec_samples,
                                      const std::vector<Vec3f>& gt_samples, const ReconMetricsOptions& opt);
ReconMetrics point_to_mesh_metrics(const std::vector<Vec3f>& rec_samples, const TriangleMesh& rec_mesh,
                                   const std::vector<Vec3f>& gt_samples, const TriangleMesh& gt_mesh,
                                   const ReconMetricsOptions& opt);

}  // namespace unislam::eval
