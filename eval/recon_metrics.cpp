// Reconstruction metrics from nearest-neighbour distances (NICE-SLAM eval_recon.py definitions).
#include "eval/recon_metrics.h"

#include <cmath>

#include "core/parallel.h"
#include "core/raycaster.h"
#include "eval/knn.h"

namespace unislam::eval {

namespace {
double mean_of(const std::vector<float>& d) {
  double s = 0;
  for (float v : d) s += v;
  return d.empty() ? 0.0 : s / static_cast<double>(d.size());
}
double fraction_below(const std::vector<float>& d, double thr) {
  size_t n = 0;
  for (float v : d) n += static_cast<double>(v) < thr ? 1 : 0;
  return d.empty() ? 0.0 : static_cast<double>(n) / static_cast<double>(d.size());
}
}  // namespace

ReconMetrics recon_metrics_from_distances(const std::vector<float>& rec_to_gt_m,
                                          const std::vector<float>& gt_to_rec_m,
                                          const ReconMetricsOptions& opt, const std::string& variant) {
  ReconMetrics m;
  m.variant = variant;
  m.rec_count = rec_to_gt_m.size();
  m.gt_count = gt_to_rec_m.size();
  m.accuracy_m = mean_of(rec_to_gt_m);
  m.completion_m = mean_of(gt_to_rec_m);
  m.chamfer_l1_m = 0.5 * (m.accuracy_m + m.completion_m);
  for (double thr : opt.completion_ratio_thresholds_m) m.completion_ratio.emplace_back(thr, fraction_below(gt_to_rec_m, thr));
  m.fscore_threshold_m = opt.fscore_threshold_m;
  m.precision = fraction_below(rec_to_gt_m, opt.fscore_threshold_m);
  m.recall = fraction_below(gt_to_rec_m, opt.fscore_threshold_m);
  m.fscore = m.precision + m.recall > 0 ? 2 * m.precision * m.recall / (m.precision + m.recall) : 0.0;
  return m;
}

std::vector<float> nearest_point_distances(const std::vector<Vec3f>& queries, const std::vector<Vec3f>& targets) {
  PointKdTree tree(targets);
  return tree.nearest_distances(queries);
}

std::vector<float> point_to_mesh_distances(const std::vector<Vec3f>& queries, const TriangleMesh& mesh,
                                           const std::vector<float>* upper_bounds_m) {
  RayCaster rc(mesh);
  std::vector<float> d(queries.size());
  const std::vector<uint32_t> order = spatial_order(queries.data(), queries.size());
  parallel_for(0, static_cast<int64_t>(queries.size()), 4096, [&](int64_t lo, int64_t hi, int64_t) {
    for (int64_t k = lo; k < hi; ++k) {
      const size_t i = order[k];
      ClosestPoint c;
      if (upper_bounds_m && std::isfinite((*upper_bounds_m)[i])) {
        // A small slack keeps the true closest point inside the ball despite float round-off.
        const float bound = (*upper_bounds_m)[i];
        c = rc.closest_point(queries[i], bound * 1.001f + 1e-6f);
      }
      if (c.prim_id < 0) c = rc.closest_point(queries[i]);
      d[i] = c.distance;
    }
  });
  return d;
}

ReconMetrics sample_to_sample_metrics(const std::vector<Vec3f>& rec_samples,
                                      const std::vector<Vec3f>& gt_samples, const ReconMetricsOptions& opt) {
  return recon_metrics_from_distances(nearest_point_distances(rec_samples, gt_samples),
                                      nearest_point_distances(gt_samples, rec_samples), opt, "sample-to-sample");
}

ReconMetrics point_to_mesh_metrics(const std::vector<Vec3f>& rec_samples, const TriangleMesh& rec_mesh,
                                   const std::vector<Vec3f>& gt_samples, const TriangleMesh& gt_mesh,
                                   const ReconMetricsOptions& opt) {
  // The nearest sample of the other mesh lies on its surface, so its distance bounds the
  // point-to-mesh distance: the closest-point search starts with that radius (much faster than
  // an unbounded search).
  const std::vector<float> rec_bound = nearest_point_distances(rec_samples, gt_samples);
  const std::vector<float> gt_bound = nearest_point_distances(gt_samples, rec_samples);
  return recon_metrics_from_distances(point_to_mesh_distances(rec_samples, gt_mesh, &rec_bound),
                                      point_to_mesh_distances(gt_samples, rec_mesh, &gt_bound), opt, "point-to-mesh");
}

}  // namespace unislam::eval
