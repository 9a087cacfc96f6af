// ATE / RPE as in the TUM benchmark tools (evaluate_ate.py, evaluate_rpe.py) and evo.
#include "eval/trajectory_metrics.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

namespace unislam::eval {

bool parse_alignment(const std::string& name, Alignment* out) {
  if (name == "se3") *out = Alignment::kSE3;
  else if (name == "sim3") *out = Alignment::kSim3;
  else if (name == "none") *out = Alignment::kNone;
  else return false;
  return true;
}

std::string to_string(Alignment a) {
  switch (a) {
    case Alignment::kSE3: return "se3";
    case Alignment::kSim3: return "sim3";
    case Alignment::kNone: return "none";
  }
  return "?";
}

SE3d Similarity3::apply(const SE3d& pose) const {
  SE3d out = SE3d::Identity();
  out.linear() = rotation * pose.linear();
  out.translation() = apply(Vec3d(pose.translation()));
  return out;
}

Mat4d Similarity3::matrix() const {
  Mat4d m = Mat4d::Identity();
  m.topLeftCorner<3, 3>() = scale * rotation;
  m.topRightCorner<3, 1>() = translation;
  return m;
}

Result<Similarity3> align_points(const std::vector<Vec3d>& est, const std::vector<Vec3d>& gt,
                                 Alignment alignment) {
  Similarity3 s;
  if (alignment == Alignment::kNone) return s;
  if (est.size() != gt.size() || est.size() < 3)
    return Status::Error("alignment needs at least 3 associated poses, got " + std::to_string(est.size()));
  Eigen::Matrix3Xd src(3, est.size()), dst(3, gt.size());
  for (size_t i = 0; i < est.size(); ++i) {
    src.col(i) = est[i];
    dst.col(i) = gt[i];
  }
  // A trajectory that does not move (all positions equal) has no defined rotation or scale.
  const Vec3d mean = src.rowwise().mean();
  const double spread = (src.colwise() - mean).squaredNorm() / est.size();
  if (!(spread > 1e-18))
    return Status::Error("alignment is degenerate: the estimated positions do not move");
  const Mat4d t = Eigen::umeyama(src, dst, alignment == Alignment::kSim3);
  if (!t.allFinite()) return Status::Error("alignment failed (non-finite Umeyama result)");
  const Mat3d sr = t.topLeftCorner<3, 3>();
  s.scale = alignment == Alignment::kSim3 ? std::cbrt(sr.determinant()) : 1.0;
  s.rotation = sr / s.scale;
  s.translation = t.topRightCorner<3, 1>();
  return s;
}

Result<TrajectoryEvaluation> evaluate_trajectory(const Trajectory& gt, const Trajectory& est,
                                                 const TrajectoryEvalOptions& opt) {
  if (opt.rpe_delta < 1) return Status::Error("rpe delta must be >= 1, got " + std::to_string(opt.rpe_delta));
  if (opt.association.method != AssociationMethod::kIndex && (!gt.has_timestamps || !est.has_timestamps))
    return Status::Error("timestamp association (" + to_string(opt.association.method) +
                         ") needs timestamps in both trajectories (TUM format); use --assoc index");
  TrajectoryEvaluation ev;
  ev.rpe_delta = opt.rpe_delta;
  ev.association = associate(gt, est, opt.association);
  const auto& pairs = ev.association.pairs;
  if (pairs.empty())
    return Status::Error("no associated pose pairs (ground truth " + std::to_string(gt.size()) +
                         " poses, estimate " + std::to_string(est.size()) + ", " +
                         std::to_string(ev.association.skipped_non_finite_gt) + " non-finite GT)");
  std::vector<Vec3d> pe, pg;
  for (auto [i, j] : pairs) {
    pg.push_back(gt.world_from_cam[i].translation());
    pe.push_back(est.world_from_cam[j].translation());
  }
  auto al = align_points(pe, pg, opt.alignment);
  if (!al.ok()) return al.status();
  ev.gt_from_est = *al;
  std::vector<SE3d> est_aligned(pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) {
    est_aligned[k] = ev.gt_from_est.apply(est.world_from_cam[pairs[k].second]);
    ev.ate_errors_m.push_back((est_aligned[k].translation() - pg[k]).norm());
  }
  ev.ate_m = compute_stats(ev.ate_errors_m);
  // RPE: E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) over pairs k, k + delta (aligned estimate, so that a
  // Sim(3) alignment also fixes the scale of the relative translations).
  std::vector<double> et, er;
  const size_t d = static_cast<size_t>(opt.rpe_delta);
  for (size_t k = 0; k + d < pairs.size(); ++k) {
    const SE3d& qi = gt.world_from_cam[pairs[k].first];
    const SE3d& qj = gt.world_from_cam[pairs[k + d].first];
    const SE3d e = inverse(inverse(qi) * qj) * (inverse(est_aligned[k]) * est_aligned[k + d]);
    et.push_back(e.translation().norm());
    er.push_back(rotation_angle(e.linear()) * 180.0 / M_PI);
  }
  ev.rpe_translation_m = compute_stats(et);
  ev.rpe_rotation_deg = compute_stats(er);
  return ev;
}

}  // namespace unislam::eval
