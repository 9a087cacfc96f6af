// Trajectory association: index, TUM associate.py (greedy by time difference) and evo
// (`matching_time_indices`: nearest stamp of the longer trajectory for each of the shorter).
#include "eval/association.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

namespace unislam::eval {

bool parse_association_method(const std::string& name, AssociationMethod* out) {
  if (name == "index") *out = AssociationMethod::kIndex;
  else if (name == "tum") *out = AssociationMethod::kTumGreedy;
  else if (name == "nearest") *out = AssociationMethod::kNearest;
  else return false;
  return true;
}

std::string to_string(AssociationMethod m) {
  switch (m) {
    case AssociationMethod::kIndex: return "index";
    case AssociationMethod::kTumGreedy: return "tum";
    case AssociationMethod::kNearest: return "nearest";
  }
  return "?";
}

double AssociationOptions::effective_max_difference() const {
  if (max_difference_s >= 0) return max_difference_s;
  return method == AssociationMethod::kNearest ? 0.01 : 0.02;
}

namespace {

std::vector<size_t> sorted_by_time(const std::vector<double>& t) {
  std::vector<size_t> order(t.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return t[a] < t[b]; });
  return order;
}

// TUM associate.py: every (gt, est) pair with |dt| < max is a candidate; candidates sorted by
// (|dt|, t_gt, t_est) are accepted greedily when neither side is used yet.
std::vector<std::pair<size_t, size_t>> associate_tum(const std::vector<double>& tg,
                                                     const std::vector<double>& te, double offset,
                                                     double max_dt) {
  std::vector<double> te_shift(te.size());
  for (size_t j = 0; j < te.size(); ++j) te_shift[j] = te[j] + offset;
  const std::vector<size_t> est_order = sorted_by_time(te_shift);
  std::vector<double> est_sorted(te.size());
  for (size_t k = 0; k < est_order.size(); ++k) est_sorted[k] = te_shift[est_order[k]];
  std::vector<std::tuple<double, double, double, size_t, size_t>> cand;
  for (size_t i = 0; i < tg.size(); ++i) {
    auto lo = std::lower_bound(est_sorted.begin(), est_sorted.end(), tg[i] - max_dt);
    for (auto it = lo; it != est_sorted.end() && *it <= tg[i] + max_dt; ++it) {
      const double d = std::abs(tg[i] - *it);
      if (d < max_dt) {
        const size_t j = est_order[it - est_sorted.begin()];
        cand.emplace_back(d, tg[i], te_shift[j], i, j);
      }
    }
  }
  std::sort(cand.begin(), cand.end());
  std::vector<bool> used_g(tg.size(), false), used_e(te.size(), false);
  std::vector<std::pair<size_t, size_t>> out;
  for (const auto& c : cand) {
    const size_t i = std::get<3>(c), j = std::get<4>(c);
    if (used_g[i] || used_e[j]) continue;
    used_g[i] = used_e[j] = true;
    out.emplace_back(i, j);
  }
  return out;
}

// Nearest stamp of `longer` (sorted copy) for each of `shorter`, accepted when |dt| <= max.
std::vector<std::pair<size_t, size_t>> nearest_matches(const std::vector<double>& shorter,
                                                       const std::vector<double>& longer,
                                                       double max_dt) {
  const std::vector<size_t> order = sorted_by_time(longer);
  std::vector<double> sorted(longer.size());
  for (size_t k = 0; k < order.size(); ++k) sorted[k] = longer[order[k]];
  std::vector<std::pair<size_t, size_t>> out;
  if (sorted.empty()) return out;
  for (size_t i = 0; i < shorter.size(); ++i) {
    auto it = std::lower_bound(sorted.begin(), sorted.end(), shorter[i]);
    size_t best = it == sorted.end() ? sorted.size() - 1 : static_cast<size_t>(it - sorted.begin());
    // numpy.argmin picks the first minimum: the earlier of two equally near stamps.
    if (best > 0 && std::abs(sorted[best - 1] - shorter[i]) <= std::abs(sorted[best] - shorter[i])) --best;
    if (std::abs(sorted[best] - shorter[i]) <= max_dt) out.emplace_back(i, order[best]);
  }
  return out;
}

}  // namespace

Association associate(const Trajectory& gt, const Trajectory& est, const AssociationOptions& opt) {
  Association a;
  a.gt_count = gt.size();
  a.est_count = est.size();
  std::vector<std::pair<size_t, size_t>> raw;
  const double max_dt = opt.effective_max_difference();
  switch (opt.method) {
    case AssociationMethod::kIndex:
      for (size_t i = 0; i < std::min(gt.size(), est.size()); ++i) raw.emplace_back(i, i);
      break;
    case AssociationMethod::kTumGreedy:
      raw = associate_tum(gt.timestamps, est.timestamps, opt.est_time_offset_s, max_dt);
      break;
    case AssociationMethod::kNearest: {
      std::vector<double> te(est.size());
      for (size_t j = 0; j < est.size(); ++j) te[j] = est.timestamps[j] + opt.est_time_offset_s;
      if (est.size() > gt.size()) {
        raw = nearest_matches(gt.timestamps, te, max_dt);
      } else {
        for (auto [j, i] : nearest_matches(te, gt.timestamps, max_dt)) raw.emplace_back(i, j);
      }
      break;
    }
  }
  std::sort(raw.begin(), raw.end());
  for (auto [i, j] : raw) {
    if (!is_finite(gt.world_from_cam[i])) {
      ++a.skipped_non_finite_gt;
    } else if (!is_finite(est.world_from_cam[j])) {
      ++a.skipped_non_finite_est;
    } else {
      a.pairs.emplace_back(i, j);
    }
  }
  return a;
}

}  // namespace unislam::eval
