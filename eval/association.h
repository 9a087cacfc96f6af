// Pairs ground-truth and estimated poses (docs/evaluation.md, Trajectory): by frame index
// (Replica, ScanNet, synthetic), TUM-tools greedy one-to-one by timestamp difference, or evo's
// nearest timestamp. Frames whose ground truth is non-finite are dropped and counted.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/status.h"
#include "core/trajectory.h"

namespace unislam::eval {

enum class AssociationMethod { kIndex, kTumGreedy, kNearest };
bool parse_association_method(const std::string& name, AssociationMethod* out);  // index|tum|nearest
std::string to_string(AssociationMethod m);

struct AssociationOptions {
  AssociationMethod method = AssociationMethod::kIndex;
  // Maximum |t_gt - (t_est + offset)| in seconds; < 0 picks the method's default
  // (TUM associate.py 0.02 s, strict <; evo 0.01 s, <=).
  double max_difference_s = -1.0;
  double est_time_offset_s = 0.0;  // added to estimated timestamps before matching
  double effective_max_difference() const;
};

struct Association {
  std::vector<std::pair<size_t, size_t>> pairs;  // (ground-truth index, estimate index), by gt time
  size_t gt_count = 0, est_count = 0;
  size_t skipped_non_finite_gt = 0;   // matched pairs dropped because the GT pose is not finite
  size_t skipped_non_finite_est = 0;  // ... because the estimate is not finite
};

// Never fails: an empty `pairs` is a valid answer that callers report as "no associated pairs".
Association associate(const Trajectory& gt, const Trajectory& est, const AssociationOptions& opt);

}  // namespace unislam::eval
