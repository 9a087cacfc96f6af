// ATE and RPE (docs/evaluation.md, Trajectory): Horn/Umeyama alignment SE(3) / Sim(3) / none of
// the associated estimated positions to ground truth, then per-pair errors and their statistics.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/se3.h"
#include "core/status.h"
#include "core/trajectory.h"
#include "eval/association.h"
#include "eval/stats.h"

namespace unislam::eval {

enum class Alignment { kSE3, kSim3, kNone };
bool parse_alignment(const std::string& name, Alignment* out);  // se3|sim3|none
std::string to_string(Alignment a);

// p_gt ~ scale * rotation * p_est + translation.
struct Similarity3 {
  Mat3d rotation = Mat3d::Identity();
  Vec3d translation = Vec3d::Zero();
  double scale = 1.0;
  Vec3d apply(const Vec3d& p) const { return scale * (rotation * p) + translation; }
  // The pose world_from_cam mapped into the ground-truth world (rotation composed, centre mapped).
  SE3d apply(const SE3d& pose) const;
  Mat4d matrix() const;
};

// Umeyama (Eigen::umeyama) of est -> gt; needs >= 3 points with non-degenerate spread for
// SE(3)/Sim(3) (else an error status), any count for kNone.
Result<Similarity3> align_points(const std::vector<Vec3d>& est, const std::vector<Vec3d>& gt,
                                 Alignment alignment);

// What the RPE delta counts (evo_rpe's --delta_unit f|m|d): associated pairs (frames under
// index association), metres of ground-truth path, or degrees of ground-truth rotation.
enum class RpeDeltaUnit { kFrames, kMetres, kDegrees };
// Parses f|m|d (evo's letters) or frames|metres|degrees.
bool parse_rpe_delta_unit(const std::string& name, RpeDeltaUnit* out);
std::string to_string(RpeDeltaUnit u);  // frames|metres|degrees

// Error unless `delta` fits `unit`: a whole number >= 1 of frames, or a finite length or angle
// > 0.
Status check_rpe_delta(double delta, RpeDeltaUnit unit);

// The RPE pairs (k, j), k < j, over the poses `gt` (the ground truth of the associated pairs, in
// order), one for every start k that has a partner: frames: j = k + delta; metres: the first j
// whose path length from k (the sum of |t_{m+1} - t_m| for m = k .. j - 1) is >= delta;
// degrees: the first j whose accumulated rotation from k (the sum of the angles of
// R_m^T R_{m+1}) is >= delta. `delta` must pass check_rpe_delta.
std::vector<std::pair<size_t, size_t>> rpe_pairs(const std::vector<SE3d>& gt, double delta, RpeDeltaUnit unit);

struct TrajectoryEvalOptions {
  AssociationOptions association;
  Alignment alignment = Alignment::kSE3;
  double rpe_delta = 1;  // in rpe_delta_unit
  RpeDeltaUnit rpe_delta_unit = RpeDeltaUnit::kFrames;
};

struct TrajectoryEvaluation {
  Association association;
  Similarity3 gt_from_est;          // the alignment used (identity for kNone)
  std::vector<double> ate_errors_m; // one per associated pair, in pair order
  ErrorStats ate_m;
  ErrorStats rpe_translation_m, rpe_rotation_deg;
  double rpe_delta = 1;
  RpeDeltaUnit rpe_delta_unit = RpeDeltaUnit::kFrames;
  // The pairs RPE scored, as positions in association.pairs (rpe_pairs).
  std::vector<std::pair<size_t, size_t>> rpe_pairs;
};

// Error when no pair could be associated, the alignment is degenerate or the RPE delta does not
// fit its unit; RPE statistics have count 0 when no pair is delta apart.
Result<TrajectoryEvaluation> evaluate_trajectory(const Trajectory& gt, const Trajectory& est,
                                                 const TrajectoryEvalOptions& opt);

}  // namespace unislam::eval
