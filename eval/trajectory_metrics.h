// ATE and RPE (docs/evaluation.md, Trajectory): Horn/Umeyama alignment SE(3) / Sim(3) / none of
// the associated estimated positions to ground truth, then per-pair errors and their statistics.
#pragma once

#include <string>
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

struct TrajectoryEvalOptions {
  AssociationOptions association;
  Alignment alignment = Alignment::kSE3;
  int rpe_delta = 1;  // in associated pairs (frames for index association)
};

struct TrajectoryEvaluation {
  Association association;
  Similarity3 gt_from_est;          // the alignment used (identity for kNone)
  std::vector<double> ate_errors_m; // one per associated pair, in pair order
  ErrorStats ate_m;
  ErrorStats rpe_translation_m, rpe_rotation_deg;
  int rpe_delta = 1;
};

// Error when no pair could be associated or the alignment is degenerate; RPE statistics have
// count 0 when fewer than delta + 1 pairs exist.
Result<TrajectoryEvaluation> evaluate_trajectory(const Trajectory& gt, const Trajectory& est,
                                                 const TrajectoryEvalOptions& opt);

}  // namespace unislam::eval
