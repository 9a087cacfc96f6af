// Tracking diagnosis plots (see tracking_report.h).
#include "reports/tracking_report.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "reports/svg_plot.h"

namespace unislam {
namespace {

const svg::Rgb kBurst{250, 224, 178};
const svg::Rgb kMoved{31, 119, 180}, kIcp{214, 39, 40}, kResidual{44, 160, 44}, kUnmapped{148, 103, 189},
    kIters{23, 23, 23}, kBeta{140, 86, 75};

struct Series {
  std::vector<double> frame, moved_cm, icp_cm, residual_cm, unmapped_pct, iterations;
};

Series series(const RunStats& stats) {
  Series s;
  for (const FrameStats& f : stats.frames) {
    if (!f.tracking || !f.tracking->handling.empty()) continue;
    const TrackingStats& t = *f.tracking;
    s.frame.push_back(static_cast<double>(f.frame));
    s.moved_cm.push_back(100 * t.pose_change_m);
    s.icp_cm.push_back(t.icp ? 100 * t.icp->shift_m : 0.0);
    s.residual_cm.push_back(100 * t.median_depth_residual_m);
    s.unmapped_pct.push_back(100 * t.unmapped_fraction);
    s.iterations.push_back(static_cast<double>(t.iterations));
  }
  return s;
}

double top_of(const std::vector<double>& a, const std::vector<double>& b = {}) {
  double t = 0;
  for (double v : a) t = std::max(t, v);
  for (double v : b) t = std::max(t, v);
  return t > 0 ? 1.45 * t : 1.0;  // room for the legend; an all-zero series still gets an axis
}

svg::Plot frame_plot(const RunStats& stats, const std::string& title, const std::string& y_label,
                     const std::optional<std::pair<int, int>>& burst) {
  svg::Plot p(560, 200);
  p.set_title(title);
  p.set_x_label("frame");
  p.set_y_label(y_label);
  if (!stats.frames.empty()) {
    const double lo = static_cast<double>(stats.frames.front().frame), hi = static_cast<double>(stats.frames.back().frame);
    p.set_x_range(lo - 0.5, std::max(hi, lo + 1) + 0.5);
  }
  // Burst steps [b, e) move the camera from frame b to frame e: the frames b + 1 .. e are reached
  // by a fast step.
  if (burst) p.add_bands({{burst->first + 0.5, burst->second + 0.5}}, kBurst, "fast-motion burst");
  return p;
}

// The field's sharpness beta on every read frame (frame 0 too); empty for files written before
// the key, which have none.
std::string sharpness_plot(const RunStats& stats, const std::optional<std::pair<int, int>>& burst) {
  std::vector<double> frame, beta;
  for (const FrameStats& f : stats.frames)
    if (f.field_beta) {
      frame.push_back(static_cast<double>(f.frame));
      beta.push_back(*f.field_beta);
    }
  if (beta.empty()) return "";
  svg::Plot p = frame_plot(stats, "The field's sharpness beta after each frame's mapping", "beta", burst);
  p.set_y_range(0, top_of(beta));
  p.add_line(frame, beta, kBeta, "beta", 1.2);
  return p.svg();
}

}  // namespace

Result<std::optional<std::pair<int, int>>> read_burst_steps(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::optional<std::pair<int, int>>{};
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Status::Error(path + ": not valid JSON");
  if (!j.is_object() || !j.contains("path") || !j["path"].is_object() || !j["path"].contains("burst_begin"))
    return std::optional<std::pair<int, int>>{};
  const nlohmann::json& p = j["path"];
  if (!p["burst_begin"].is_number_integer() || !p.contains("burst_end") || !p["burst_end"].is_number_integer())
    return Status::Error(path + ": path.burst_begin and path.burst_end must be integers");
  const int b = p["burst_begin"].get<int>(), e = p["burst_end"].get<int>();
  if (b < 0 || e < b) return Status::Error(path + ": path.burst_begin..burst_end must be an interval of frames >= 0");
  return std::optional<std::pair<int, int>>{std::pair{b, e}};
}

std::string tracking_diagnosis_plot(const RunStats& stats, const std::optional<std::pair<int, int>>& burst) {
  const Series s = series(stats);
  svg::Plot motion = frame_plot(stats, "Pose moved by tracking and by ICP; median depth residual", "cm", burst);
  motion.set_y_range(0, top_of(s.moved_cm, s.icp_cm) > top_of(s.residual_cm) ? top_of(s.moved_cm, s.icp_cm)
                                                                                : top_of(s.residual_cm));
  motion.add_line(s.frame, s.moved_cm, kMoved, "moved by the optimisation", 1.2);
  if (std::any_of(s.icp_cm.begin(), s.icp_cm.end(), [](double v) { return v > 0; }))
    motion.add_line(s.frame, s.icp_cm, kIcp, "ICP's shift of the prediction", 1.2);
  motion.add_line(s.frame, s.residual_cm, kResidual, "median depth residual", 1.2);
  svg::Plot unmapped = frame_plot(stats, "Tracking rays in unmapped space (accumulated weight < 0.5)", "rays [%]", burst);
  unmapped.set_y_range(0, top_of(s.unmapped_pct));
  unmapped.add_line(s.frame, s.unmapped_pct, kUnmapped, "unmapped share", 1.2);
  svg::Plot iters = frame_plot(stats, "Tracking iterations per frame", "iterations", burst);
  iters.set_y_range(0, top_of(s.iterations));
  iters.add_line(s.frame, s.iterations, kIters, "iterations", 1.2);
  return "<div class=\"stack\">" + motion.svg() + unmapped.svg() + iters.svg() + sharpness_plot(stats, burst) +
         "</div>\n";
}

std::string tracking_diagnosis_sentence(const RunStats& stats) {
  const RunTotals& t = stats.totals;
  return std::to_string(t.icp_starts) + " frames started from ICP, " + std::to_string(t.escalated_frames) +
         " had their budget raised, " + std::to_string(t.recovered_frames + t.unrecovered_frames) +
         " were tracked again from other starts (" + std::to_string(t.unrecovered_frames) +
         " not recovered: neither mapped nor keyframes), " + std::to_string(t.unmapped_mappings) +
         " were mapped for looking into unmapped space";
}

}  // namespace unislam
