// ATE / RPE as in the TUM benchmark tools (evaluate_ate.py, evaluate_rpe.py) and evo.
#include "eval/trajectory_metrics.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>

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

bool parse_rpe_delta_unit(const std::string& name, RpeDeltaUnit* out) {
  if (name == "f" || name == "frames") *out = RpeDeltaUnit::kFrames;
  else if (name == "m" || name == "metres") *out = RpeDeltaUnit::kMetres;
  else if (name == "d" || name == "degrees") *out = RpeDeltaUnit::kDegrees;
  else return false;
  return true;
}

std::string to_string(RpeDeltaUnit u) {
  switch (u) {
    case RpeDeltaUnit::kFrames: return "frames";
    case RpeDeltaUnit::kMetres: return "metres";
    case RpeDeltaUnit::kDegrees: return "degrees";
  }
  return "?";
}

Status check_rpe_delta(double delta, RpeDeltaUnit unit) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%g", delta);
  if (unit == RpeDeltaUnit::kFrames) {
    if (!(delta >= 1) || delta != std::floor(delta) || delta > 1e9)
      return Status::Error(std::string("rpe delta in frames must be a whole number >= 1, got ") + buf);
  } else if (!(delta > 0) || !std::isfinite(delta)) {
    return Status::Error("rpe delta in " + to_string(unit) + " must be finite and > 0, got " + buf);
  }
  return Status::Ok();
}

std::vector<std::pair<size_t, size_t>> rpe_pairs(const std::vector<SE3d>& gt, double delta, RpeDeltaUnit unit) {
  std::vector<std::pair<size_t, size_t>> out;
  if (unit == RpeDeltaUnit::kFrames) {
    const size_t d = static_cast<size_t>(delta);
    for (size_t k = 0; k + d < gt.size(); ++k) out.emplace_back(k, k + d);
    return out;
  }
  // step[m]: the path length or rotation angle from pose m to m + 1; cum its prefix sums.
  std::vector<double> cum(gt.size(), 0.0);
  for (size_t m = 1; m < gt.size(); ++m) {
    const double step = unit == RpeDeltaUnit::kMetres
                            ? (gt[m].translation() - gt[m - 1].translation()).norm()
                            : rotation_angle_between(gt[m - 1], gt[m]) * 180.0 / M_PI;
    cum[m] = cum[m - 1] + step;
  }
  // The partner of k only moves forward with k (the sums are monotonic).
  size_t j = 1;
  for (size_t k = 0; k + 1 < gt.size(); ++k) {
    j = std::max(j, k + 1);
    while (j < gt.size() && cum[j] - cum[k] < delta) ++j;
    if (j == gt.size()) break;
    out.emplace_back(k, j);
  }
  return out;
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
  if (Status d = check_rpe_delta(opt.rpe_delta, opt.rpe_delta_unit); !d.ok()) return d;
  if (opt.association.method != AssociationMethod::kIndex && (!gt.has_timestamps || !est.has_timestamps))
    return Status::Error("timestamp association (" + to_string(opt.association.method) +
                         ") needs timestamps in both trajectories (TUM format); use --assoc index");
  // An offset index association would ignore is refused rather than silently dropped.
  if (opt.association.method == AssociationMethod::kIndex && opt.association.est_time_offset_s != 0)
    return Status::Error("a time offset needs timestamp association (tum or nearest), the association is index");
  TrajectoryEvaluation ev;
  ev.rpe_delta = opt.rpe_delta;
  ev.rpe_delta_unit = opt.rpe_delta_unit;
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
  // RPE: E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j) over the pairs (k, l) that are delta apart on the
  // ground truth (aligned estimate, so that a Sim(3) alignment also fixes the scale of the
  // relative translations).
  std::vector<SE3d> gt_poses(pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) gt_poses[k] = gt.world_from_cam[pairs[k].first];
  ev.rpe_pairs = rpe_pairs(gt_poses, opt.rpe_delta, opt.rpe_delta_unit);
  std::vector<double> et, er;
  for (auto [k, l] : ev.rpe_pairs) {
    const SE3d e = inverse(inverse(gt_poses[k]) * gt_poses[l]) * (inverse(est_aligned[k]) * est_aligned[l]);
    et.push_back(e.translation().norm());
    er.push_back(rotation_angle(e.linear()) * 180.0 / M_PI);
  }
  ev.rpe_translation_m = compute_stats(et);
  ev.rpe_rotation_deg = compute_stats(er);
  return ev;
}

}  // namespace unislam::eval
