// Summary statistics of a list of errors (ATE, RPE, per-view Depth L1), as the TUM tools and evo
// report them: RMSE, mean, median, population std, min, max and count.
#pragma once

#include <cstddef>
#include <vector>

namespace unislam::eval {

struct ErrorStats {
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0;
  size_t count = 0;  // 0 means "no values": every other field is then 0, never NaN
};

// Non-finite values are a contract violation of the caller (filtered before).
ErrorStats compute_stats(std::vector<double> values);

}  // namespace unislam::eval
