// report.html: the page, the per-run series it plots and where each comes from.
#include "reports/html_report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/trajectory.h"
#include "eval/metric_files.h"
#include "eval/traj_pipeline.h"
#include "reports/figures.h"
#include "reports/mask_report.h"
#include "reports/tracking_report.h"
#include "reports/pareto.h"
#include "reports/svg_plot.h"
#include "slam/system/run_stats.h"

namespace unislam {
namespace {
namespace fs = std::filesystem;
using svg::escape;
using svg::Rgb;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const Rgb kBlue{31, 119, 180}, kOrange{255, 127, 14}, kGreen{44, 160, 44}, kRed{214, 39, 40}, kPurple{148, 103, 189},
    kGrey{110, 110, 110}, kBlack{20, 20, 20};

// Display height of the map and render pictures (any image size reads at the same scale).
constexpr int kMapHeightPx = 240;

std::string missing(const std::string& what) { return "<p class=\"missing\">Not shown: " + escape(what) + "</p>\n"; }

std::string figure(const std::string& body, const std::string& caption) {
  return "<figure>\n" + body + "<figcaption>" + escape(caption) + "</figcaption>\n</figure>\n";
}

// Per-frame series of a run's stats.json (docs/slam.md, "Per frame"), indexed like `frame`.
struct FrameSeries {
  std::vector<double> frame, uncertainty, tracking_ms, mapping_ms;
  std::vector<double> local_ba, llco, global_ba;  // frames with that mapping event
};

FrameSeries frame_series(const RunStats& s) {
  FrameSeries f;
  for (const FrameStats& fr : s.frames) {
    const double n = static_cast<double>(fr.frame);
    f.frame.push_back(n);
    f.uncertainty.push_back(fr.uncertainty.value_or(kNaN));
    // The tracking thread's time of the frame, and its re-tracking in the threaded loop.
    double track = fr.tracking ? fr.tracking->ms : 0.0;
    if (fr.retracking) track += fr.retracking->ms;
    f.tracking_ms.push_back(track);
    double map = 0;
    if (fr.events) {
      for (const MappingEvent& e : *fr.events) {
        map += e.ms;
        if (e.type == MappingEventType::kLocalBa) f.local_ba.push_back(n);
        if (e.type == MappingEventType::kLlco) f.llco.push_back(n);
        if (e.type == MappingEventType::kGlobalBa) f.global_ba.push_back(n);
      }
    }
    f.mapping_ms.push_back(map);
  }
  return f;
}

// The estimate aligned to ground truth with per-frame ATE, from re-running the trajectory
// evaluation recorded in metrics/traj.json (same files, association and alignment).
struct AlignedTrajectory {
  std::vector<double> frame, ate_m, speed;  // per associated pair, by estimate index
  std::vector<Vec3d> gt, est;               // positions of the pairs (est aligned)
  std::string speed_unit;
  double rmse_m = 0;
};

Result<AlignedTrajectory> aligned_trajectory(const std::string& run_dir) {
  const std::string path = eval::metric_file_path(run_dir, eval::MetricKind::kTraj);
  if (!fs::exists(path)) return Status::Error("no " + path + " (unislam eval traj ... --json writes it)");
  auto text = read_file(path);
  if (!text) return text.status();
  eval::TrajEvalInputs in;
  eval::TrajEvalProtocol protocol;
  try {
    const auto j = nlohmann::json::parse(*text);
    for (const auto& input : j.at("inputs")) {
      const std::string role = input.at("role").get<std::string>();
      if (role == "gt") in.gt_path = input.at("path").get<std::string>();
      if (role == "est") in.est_path = input.at("path").get<std::string>();
    }
    const auto& o = j.at("options");
    if (!eval::parse_alignment(o.at("alignment").get<std::string>(), &protocol.options.alignment) ||
        !eval::parse_association_method(o.at("association").get<std::string>(),
                                        &protocol.options.association.method))
      return Status::Error(path + ": options: unknown alignment or association");
    protocol.auto_association = false;  // the method recorded is the one resolved
    protocol.options.association.max_difference_s = o.at("max_difference_s").get<double>();
    // `eval traj --t-offset` (files written before it existed have no key: no offset).
    protocol.options.association.est_time_offset_s = o.value("est_time_offset_s", 0.0);
  } catch (const std::exception& e) {
    return Status::Error(path + ": expected inputs (gt, est) and options of `unislam eval traj --json`: " +
                         std::string(e.what()));
  }
  if (in.gt_path.empty() || in.est_path.empty()) return Status::Error(path + ": inputs lack the gt or est file");
  auto r = eval::evaluate_trajectory_files(in, protocol);
  if (!r) return r.status();
  auto gt = eval::load_trajectory(in.gt_path, "auto");
  auto est = eval::load_trajectory(in.est_path, "auto");
  if (!gt) return gt.status();
  if (!est) return est.status();
  const eval::TrajectoryEvaluation& ev = r->evaluation;
  AlignedTrajectory a;
  a.rmse_m = ev.ate_m.rmse;
  a.speed_unit = gt->has_timestamps ? "m/s" : "m/frame";
  for (size_t i = 0; i < ev.association.pairs.size() && i < ev.ate_errors_m.size(); ++i) {
    const auto [gi, ei] = ev.association.pairs[i];
    a.frame.push_back(static_cast<double>(ei));
    a.ate_m.push_back(ev.ate_errors_m[i]);
    a.gt.push_back(gt->world_from_cam[gi].translation());
    a.est.push_back(ev.gt_from_est.apply(est->world_from_cam[ei].translation()));
    // Ground-truth speed between consecutive pairs.
    double v = kNaN;
    if (i > 0) {
      const auto [pg, pe] = ev.association.pairs[i - 1];
      const double d = (gt->world_from_cam[gi].translation() - gt->world_from_cam[pg].translation()).norm();
      const double dt = gt->has_timestamps ? gt->timestamps[gi] - gt->timestamps[pg]
                                           : static_cast<double>(ei) - static_cast<double>(pe);
      if (dt > 0) v = d / dt;
    }
    a.speed.push_back(v);
  }
  return a;
}

// The two coordinate axes along which the ground truth spreads most, in axis order.
std::pair<int, int> top_down_axes(const std::vector<Vec3d>& pts) {
  Vec3d mean = Vec3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= std::max<size_t>(1, pts.size());
  Vec3d var = Vec3d::Zero();
  for (const auto& p : pts) var += (p - mean).cwiseAbs2();
  int drop = 0;
  var.minCoeff(&drop);
  const int a = drop == 0 ? 1 : 0, b = drop == 2 ? 1 : 2;
  return {a, b};
}

std::string trajectory_plot(const AlignedTrajectory& t) {
  const auto [ax, ay] = top_down_axes(t.gt);
  const char* names = "xyz";
  std::vector<double> gx, gy, ex, ey, ate_cm;
  for (size_t i = 0; i < t.gt.size(); ++i) {
    gx.push_back(t.gt[i][ax]);
    gy.push_back(t.gt[i][ay]);
    ex.push_back(t.est[i][ax]);
    ey.push_back(t.est[i][ay]);
    ate_cm.push_back(100 * t.ate_m[i]);
  }
  svg::Plot p(560, 480);
  p.set_title("Trajectory, top-down (estimate aligned, coloured by ATE)");
  p.set_x_label(std::string(1, names[ax]) + " [m]");
  p.set_y_label(std::string(1, names[ay]) + " [m]");
  p.set_equal_aspect(true);
  p.add_line(gx, gy, kGrey, "ground truth", 1.5, true);
  p.add_line(ex, ey, Rgb{170, 170, 170}, "estimate", 0.8);
  double lo = 1e300, hi = -1e300;
  for (double v : ate_cm)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!(hi > lo)) hi = lo + 1e-6;
  p.add_scatter(ex, ey, ate_cm, svg::ColourScale{lo, hi, false}, "ATE [cm]", 3);
  if (!gx.empty()) p.add_points({gx.front()}, {gy.front()}, kBlack, "start", 4);
  return p.svg();
}

std::string ate_plot(const AlignedTrajectory& t) {
  std::vector<double> cm;
  for (double e : t.ate_m) cm.push_back(100 * e);
  svg::Plot p(560, 260);
  p.set_title("ATE over frames");
  p.set_x_label("frame");
  p.set_y_label("ATE [cm]");
  p.add_line(t.frame, cm, kBlue, "per-frame error");
  if (!t.frame.empty())
    p.add_line({t.frame.front(), t.frame.back()}, {100 * t.rmse_m, 100 * t.rmse_m}, kRed, "RMSE", 1, true);
  return p.svg();
}

// "RMSE a cm, largest b cm at frame n".
std::string ate_summary(const AlignedTrajectory& t) {
  size_t worst = 0;
  for (size_t i = 1; i < t.ate_m.size(); ++i)
    if (t.ate_m[i] > t.ate_m[worst]) worst = i;
  std::string s = "RMSE " + svg::tick_label(100 * t.rmse_m) + " cm";
  if (!t.ate_m.empty())
    s += ", largest " + svg::tick_label(100 * t.ate_m[worst]) + " cm at frame " +
         svg::tick_label(t.frame[worst]);
  return s;
}

std::string uncertainty_plot(const FrameSeries& f, double x_lo, double x_hi) {
  svg::Plot p(560, 260);
  p.set_title("Image uncertainty and mapping events");
  p.set_x_label("frame");
  p.set_y_label("uncertainty (log)");
  p.set_y_log(true);
  p.set_x_range(x_lo, x_hi);
  p.add_vlines(f.global_ba, kGreen, "global BA");
  p.add_vlines(f.llco, kPurple, "LLCO");
  p.add_vlines(f.local_ba, kRed, "local BA");
  p.add_line(f.frame, f.uncertainty, kBlue, "uncertainty", 1.6);
  return p.svg();
}

std::string speed_plot(const AlignedTrajectory& t, double x_lo, double x_hi) {
  svg::Plot p(560, 200);
  p.set_title("Camera speed (ground truth)");
  p.set_x_label("frame");
  p.set_y_label("speed [" + t.speed_unit + "]");
  p.set_x_range(x_lo, x_hi);
  // From zero: a near-constant speed should read as constant, not as noise blown up.
  double top = 0;
  for (double v : t.speed)
    if (std::isfinite(v)) top = std::max(top, v);
  if (top > 0) p.set_y_range(0, 1.08 * top);
  p.add_line(t.frame, t.speed, kOrange, "");
  return p.svg();
}

std::string timing_plot(const FrameSeries& f) {
  svg::Plot p(560, 260);
  p.set_title("Time per frame");
  p.set_x_label("frame");
  p.set_y_label("ms");
  p.add_stacked(f.frame, {f.tracking_ms, f.mapping_ms}, {kBlue, kOrange}, {"tracking", "mapping"});
  return p.svg();
}

// A name for a run's pictures: its position and scene, letters, digits, '-' and '_' only.
std::string slug(size_t index, const RunRecord& r) {
  std::string s = "run" + std::to_string(index + 1) + "-" + r.scene + "-" + r.label;
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  return s;
}

std::string img(const std::string& rel, const std::string& alt) {
  return "<img src=\"" + escape(rel) + "\" alt=\"" + escape(alt) + "\">\n";
}

// DIR/frameNNNNNN<suffix>: a rendered frame's file in a renders/ folder, or "" without a frame.
std::string frame_file(const std::string& dir, std::optional<int> frame, const std::string& suffix) {
  return frame ? dir + "/" + render_stem(*frame) + suffix : "";
}

// The render beside the input frame (renders/compare/) at the picture frame, copied next to
// the page.
std::string render_figure(const RunRecord& r, const std::string& out_dir, const std::string& name,
                          std::optional<int> frame, const std::string& why) {
  const std::string cmp = frame_file(r.dir + "/renders/compare", frame, ".png");
  std::error_code ec;
  if (cmp.empty() || !fs::is_regular_file(cmp, ec))
    return missing("rendered and input images: no " + (cmp.empty() ? "PNG" : fs::path(cmp).filename().string()) +
                   " in " + r.dir + "/renders/compare");
  const std::string rel = "figures/" + name + "_render.png";
  fs::copy_file(cmp, out_dir + "/" + rel, fs::copy_options::overwrite_existing, ec);
  if (ec) return missing("rendered and input images: cannot copy " + cmp + ": " + ec.message());
  return figure(img(rel, "rendered and input"),
                "Rendered colour (left) beside the input frame (right), " + fs::path(cmp).stem().string() + " (" +
                    why + ").");
}

// "; N % of the pixels are 0 ..." when the map has pixels outside the log scale.
std::string zeros_note(const LogColouredMap& c) {
  if (c.not_positive == 0) return "";
  const size_t n = static_cast<size_t>(c.image.width) * static_cast<size_t>(c.image.height);
  char b[160];
  std::snprintf(b, sizeof(b), "; %zu of %zu pixels (%.1f %%) are 0 or not finite, drawn in the lowest colour",
                c.not_positive, n,
                100.0 * static_cast<double>(c.not_positive) / static_cast<double>(std::max<size_t>(n, 1)));
  return b;
}

// An uncertainty map (renders/exr/frameNNNNNN<suffix>) on a log colour scale with its colour
// bar; `note` ends the caption.
std::string map_figure(const RunRecord& r, const std::string& out_dir, const std::string& name, std::optional<int> frame,
                       const std::string& suffix, const std::string& what, const std::string& unit, double unit_scale,
                       const std::string& note = "") {
  const std::string exr = frame_file(r.dir + "/renders/exr", frame, suffix);
  std::error_code ec;
  if (exr.empty() || !fs::is_regular_file(exr, ec))
    return missing(what + ": no " + (exr.empty() ? "*" + suffix : fs::path(exr).filename().string()) + " in " + r.dir +
                   "/renders/exr");
  auto m = read_exr(exr);
  if (!m) return missing(what + ": " + m.status().message());
  ImageF scaled = *m;
  for (float& x : scaled.data) x = static_cast<float>(x * unit_scale);
  auto c = colorize_log(scaled);
  if (!c) return missing(what + ": " + exr + ": " + c.status().message());
  const std::string stem = suffix.substr(1, suffix.find('.') - 1);
  const std::string rel = "figures/" + name + "_" + stem + ".png";
  const Status s = write_rgb8(out_dir + "/" + rel, c->image);
  if (!s) return missing(what + ": " + s.message());
  // Shown kMapHeightPx tall (CSS), the colour bar as tall.
  const std::string bar = svg::colour_bar(svg::ColourScale{c->lo, c->hi, true}, unit, kMapHeightPx + 26);
  return figure("<div class=\"map\">" + img(rel, what) + bar + "</div>\n",
                what + " at " + fs::path(exr).stem().string() + ", log scale over the map's 1st-99th percentile (" +
                    svg::tick_label(c->lo) + " to " + svg::tick_label(c->hi) + (unit.empty() ? "" : " " + unit) +
                    ")" + zeros_note(*c) + note + ".");
}

std::string run_section(size_t index, const RunRecord& r, const std::string& out_dir) {
  const std::string name = slug(index, r);
  std::string h = "<section class=\"run\" id=\"" + escape(name) + "\">\n<h2>" + escape(r.scene) + " <small>(" +
                  escape(r.label) + ", " + escape(r.dir) + ")</small></h2>\n";
  auto traj = aligned_trajectory(r.dir);
  auto stats = read_run_stats(r.dir + "/stats.json");
  // A sensor-variant synthetic sequence says per frame what its depth camera sees without depth
  // (reports/mask_report.h); other data says nothing, and an unreadable synth.json is named.
  std::optional<FrameSurfaces> surfaces;
  std::string surfaces_error;
  if (stats) {
    auto s = read_frame_surfaces(stats->dataset.root + "/synth.json");
    if (s) surfaces = *s;
    else surfaces_error = s.status().message();
  }
  const FrameSurfaces* surf = surfaces ? &*surfaces : nullptr;
  h += "<div class=\"plots\">\n";
  if (traj) {
    h += figure(trajectory_plot(*traj), "Top-down view on the two axes of most spread; ground truth dashed, the "
                                        "aligned estimate coloured by its per-frame ATE.");
    h += figure(ate_plot(*traj), "Per-frame ATE after the alignment of " +
                                     eval::metric_relative_path(eval::MetricKind::kTraj) + " (" + ate_summary(*traj) +
                                     ").");
  } else {
    h += missing("trajectory and ATE plots: " + traj.status().message());
  }
  if (stats) {
    const FrameSeries f = frame_series(*stats);
    const double x_lo = f.frame.empty() ? 0 : f.frame.front(), x_hi = f.frame.empty() ? 1 : f.frame.back();
    const bool any_u = std::any_of(f.uncertainty.begin(), f.uncertainty.end(), [](double u) { return u > 0; });
    std::string pair;
    if (any_u) pair += uncertainty_plot(f, x_lo, std::max(x_hi, x_lo + 1));
    else pair += missing("uncertainty over frames: no frame of stats.json records a positive uncertainty");
    if (traj) pair += speed_plot(*traj, x_lo, std::max(x_hi, x_lo + 1));
    else
      pair += missing("camera speed: needs the ground truth of " + eval::metric_relative_path(eval::MetricKind::kTraj));
    h += figure("<div class=\"stack\">" + pair + "</div>\n",
                "Image uncertainty per frame (the schedule's value) with local BA, LLCO and global BA marked, "
                "beside the ground-truth camera speed.");
    h += figure(timing_plot(f), "Tracking and mapping time per frame, stacked (stats.json frames; the first "
                                "frame's mapping is the map's initialisation).");
    h += figure(masked_fraction_plot(*stats, surf),
                "Tracking rays the pixel-uncertainty mask took out of the tracking loss, per tracked frame "
                "(stats.json tracking.masked_fraction): " +
                    masked_groups_sentence(masked_fraction_groups(*stats, surf)) + ". " +
                    (surf ? "Shaded: the frames whose depth camera sees the window, glossy or glass parts, or the "
                            "moving object (synth.json sensor.frame_surfaces)."
                          : "No frames marked: the data records no frame surfaces (only `unislam synth --variant "
                            "sensor` does)."));
    if (!surfaces_error.empty()) h += missing("frames seeing the window, glass or the moving object: " + surfaces_error);
    auto burst = read_burst_steps(stats->dataset.root + "/synth.json");
    if (!burst) h += missing("the fast-motion burst: " + burst.status().message());
    const std::optional<std::pair<int, int>> b = burst ? *burst : std::nullopt;
    h += figure(tracking_diagnosis_plot(*stats, b),
                "Tracking per frame (stats.json frames[].tracking, docs/slam.md \"Hard frames\"): how far the "
                "optimisation moved its start and how far ICP moved the constant-velocity prediction, the median "
                "depth residual, the share of tracking rays in unmapped space and the iterations. " +
                    tracking_diagnosis_sentence(*stats) + ". " +
                    (b ? "Shaded: the frames reached by the fast-motion burst (synth.json path.burst_begin, burst_end)."
                       : "No burst marked: the data records none."));
  } else {
    h += missing("per-frame plots: " + stats.status().message());
  }
  h += "</div>\n<div class=\"plots\">\n";
  // Every picture at one frame: on sensor data the one where the masks have the most to do.
  const std::optional<int> frame = picture_frame(rendered_frames(r.dir), surf);
  h += render_figure(r, out_dir, name, frame, frame ? picture_frame_reason(*frame, surf) : "");
  h += map_figure(r, out_dir, name, frame, "_uncertainty.exr", "Pixel uncertainty (1 - p)^2", "", 1.0,
                  stats && frame ? "; " + masked_fraction_caption(*stats, *frame) : "");
  h += map_figure(r, out_dir, name, frame, "_depth_std.exr", "Depth uncertainty", "cm", 100.0);
  h += "</div>\n</section>\n";
  return h;
}

std::string pareto_section(const std::vector<RunRecord>& runs) {
  std::vector<std::string> labels;
  for (const auto& r : runs)
    if (std::find(labels.begin(), labels.end(), r.label) == labels.end()) labels.push_back(r.label);
  if (labels.size() < 2) return "";
  std::string h = "<section id=\"pareto\">\n<h2>Pareto front: ATE against FPS</h2>\n";
  auto study = build_pareto_study(runs);
  if (!study) return h + missing("the runs do not form a Pareto study: " + study.status().message()) + "</section>\n";
  svg::Plot p(640, 420);
  p.set_title("ATE against FPS (conservative over scenes)");
  p.set_x_label("FPS");
  p.set_y_label("ATE [cm]");
  std::vector<std::pair<double, double>> front;
  std::vector<double> fx, fy, ox, oy;
  std::string names = "<ul class=\"labels\">";
  for (const ParetoRow& row : study->rows) {
    if (!row.aggregate.fps || !row.aggregate.ate_m) continue;
    const double x = *row.aggregate.fps, y = 100 * *row.aggregate.ate_m;
    const bool on = row.on_ate_front.value_or(false);
    (on ? fx : ox).push_back(x);
    (on ? fy : oy).push_back(y);
    if (on) front.push_back({x, y});
    names += "<li>" + escape(row.label) + ": " + svg::tick_label(x) + " FPS, " + svg::tick_label(y) + " cm" +
             (on ? " (on the front)" : "") + "</li>";
  }
  std::sort(front.begin(), front.end());
  std::vector<double> lx, ly;
  for (const auto& [x, y] : front) {
    lx.push_back(x);
    ly.push_back(y);
  }
  p.add_line(lx, ly, kRed, "front", 1.2, true);
  p.add_points(ox, oy, kGrey, "dominated");
  p.add_points(fx, fy, kRed, "non-dominated");
  return h + figure(p.svg(), "Each configuration (label): the slowest scene's FPS and the worst scene's ATE.") +
         names + "</ul>\n</section>\n";
}

const std::string kStyle =
    "body{font-family:sans-serif;margin:1.5em auto;max-width:1250px;color:#222}"
    "table{border-collapse:collapse;margin:0.8em 0 1.6em}caption{text-align:left;font-weight:bold;padding:0.3em 0}"
    "td,th{border:1px solid #ccc;padding:0.25em 0.6em}td{text-align:right}thead th{background:#f0f0f0}"
    "figure{display:inline-block;vertical-align:top;margin:0.4em}figcaption{font-size:0.85em;max-width:560px}"
    ".stack{display:flex;flex-direction:column}.map{display:flex;align-items:flex-start}"
    "img{height:" + std::to_string(kMapHeightPx) + "px;width:auto;image-rendering:pixelated}"
    ".map img{margin-top:18px}"
    ".caption{font-weight:bold;margin:1em 0 0.2em}table{margin-top:0}"
    ".missing{color:#a33;font-style:italic}small{color:#666;font-weight:normal}";

}  // namespace

Result<std::string> html_report(const std::vector<RunRecord>& runs, const std::vector<ResultTable>& tables,
                                const std::string& out_dir, const HtmlReportOptions& options) {
  const Status d = ensure_dir(out_dir + "/figures");
  if (!d) return d;
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
                  escape(options.title) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n<h1>" +
                  escape(options.title) + "</h1>\n";
  for (const auto& p : options.intro) h += "<p>" + escape(p) + "</p>\n";
  h += "<h2>Tables</h2>\n";
  if (tables.empty()) h += missing("tables: the runs record no metric");
  for (const auto& t : tables) h += t.to_html();
  for (size_t i = 0; i < runs.size(); ++i) h += run_section(i, runs[i], out_dir);
  h += pareto_section(runs);
  h += "</body>\n</html>\n";
  return h;
}

Status write_html_report(const std::vector<RunRecord>& runs, const std::vector<ResultTable>& tables,
                         const std::string& out_dir, const HtmlReportOptions& options) {
  auto h = html_report(runs, tables, out_dir, options);
  if (!h) return h.status();
  return write_file_atomic(out_dir + "/report.html", *h);
}

}  // namespace unislam
