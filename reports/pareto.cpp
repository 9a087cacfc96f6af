// Pareto study: medians per scene, conservative aggregate, fronts, and the table and figure
// writers (OpenCV drawing kept out of the header, as in figures.cpp).
#include "reports/pareto.h"

#include "reports/cv_canvas.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>
#include <opencv2/imgproc.hpp>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "eval/metric_files.h"
#include "reports/table.h"

namespace unislam {

namespace {

constexpr double kCrThresholdM = 0.05;  // the completion ratio the targets name (< 5 cm)

std::optional<double> cr5(const RunRecord& r) {
  const auto f = r.completion_ratio.find(kCrThresholdM);
  if (f == r.completion_ratio.end()) return std::nullopt;
  return f->second;
}

std::optional<double> median_of(const std::vector<const RunRecord*>& runs,
                                const std::function<std::optional<double>(const RunRecord&)>& get) {
  std::vector<double> v;
  for (const RunRecord* r : runs)
    if (auto x = get(*r)) v.push_back(*x);
  const auto s = aggregate_runs(std::move(v));
  if (!s) return std::nullopt;
  return s->median;
}

// Worst value over scenes (max for errors, min for FPS and CR); nullopt when any scene lacks it,
// because a bound that skips a scene is not a bound.
std::optional<double> worst_over(const std::vector<ParetoCell>& cells, std::optional<double> ParetoCell::*field,
                                 bool higher_is_worse) {
  std::optional<double> out;
  for (const auto& c : cells) {
    const auto& v = c.*field;
    if (!v) return std::nullopt;
    if (!out || (higher_is_worse ? *v > *out : *v < *out)) out = v;
  }
  return out;
}

void mark_front(std::vector<ParetoRow>& rows, std::optional<double> ParetoCell::*error,
                std::optional<bool> ParetoRow::*flag) {
  std::vector<ParetoPoint> pts;
  std::vector<size_t> idx;
  for (size_t i = 0; i < rows.size(); ++i) {
    const ParetoCell& a = rows[i].aggregate;
    if (a.fps && a.*error) {
      pts.push_back({*a.fps, *(a.*error)});
      idx.push_back(i);
    }
  }
  const std::vector<bool> front = pareto_front(pts);
  for (size_t k = 0; k < idx.size(); ++k) rows[idx[k]].*flag = static_cast<bool>(front[k]);
}

std::string fixed(const std::optional<double>& v, double scale, int decimals) {
  if (!v) return "–";
  char b[64];
  std::snprintf(b, sizeof(b), "%.*f", decimals, *v * scale);
  return b;
}

std::string csv_num(const std::optional<double>& v, double scale) {
  if (!v) return "";
  char b[64];
  std::snprintf(b, sizeof(b), "%.6g", *v * scale);
  return b;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string md_cell(const std::string& s) {  // a '|' in a label would split the cell
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string runs_text(const ParetoRow& row) {
  std::string t;
  for (size_t s = 0; s < row.per_scene.size(); ++s) t += (s ? "/" : "") + std::to_string(row.per_scene[s].runs);
  return t;
}

std::string front_text(const std::optional<bool>& f) { return !f ? "–" : *f ? "yes" : "no"; }

constexpr const char* kAggregateNote =
    "The aggregate over scenes (\"all\") is conservative, since a preset must meet its targets on every scene: "
    "FPS is the minimum over scenes; ATE, accuracy and completion the maximum; the completion ratio < 5 cm the "
    "minimum. It is left empty when a scene has no value for the configuration.";
constexpr const char* kFrontNote =
    "A configuration is on the ATE/FPS (accuracy/FPS) front when no other configuration has an aggregate "
    "FPS >= and ATE (accuracy) <= with one of them strictly better.";

// --- Figure -------------------------------------------------------------------------------

// A 1-2-5 step giving about `target` intervals over [lo, hi].
double nice_step(double lo, double hi, int target) {
  const double raw = (hi - lo) / std::max(1, target);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / p;
  return p * (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10);
}

// Axis range around the values with a margin, so the dots and labels are not on the frame.
std::pair<double, double> padded_range(const std::vector<double>& v) {
  if (v.empty()) return {0, 1};
  const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
  double lo = *mn, hi = *mx;
  const double span = hi - lo;
  const double pad = span > 0 ? 0.1 * span : std::max(0.1 * std::abs(lo), 0.05);
  lo -= pad;
  hi += pad;
  if (*mn >= 0 && lo < 0) lo = 0;  // FPS and errors are not negative
  return {lo, hi};
}

struct PanelPoint {
  double fps, error_cm;
  std::string label;
  bool front;
};

void draw_text(cv::Mat& m, const std::string& t, cv::Point at, double scale, const cv::Scalar& color, int thick = 1) {
  cv::putText(m, t, at, cv::FONT_HERSHEY_SIMPLEX, scale, color, thick, cv::LINE_AA);
}

void draw_panel(cv::Mat& canvas, const cv::Rect& area, const std::string& title, const std::string& y_name,
                const std::vector<PanelPoint>& pts) {
  const cv::Scalar black(0, 0, 0), grey(150, 150, 150), light(230, 230, 230), red(40, 40, 210), ink(60, 60, 60);
  const int left = 78, right = 24, top = 58, bottom = 58;
  const cv::Rect plot(area.x + left, area.y + top, std::max(10, area.width - left - right),
                      std::max(10, area.height - top - bottom));
  draw_text(canvas, title, cv::Point(area.x + left, area.y + 24), 0.62, black, 2);
  draw_text(canvas, y_name, cv::Point(area.x + 8, plot.y - 10), 0.45, black);

  std::vector<double> xs, ys;
  for (const auto& p : pts) {
    xs.push_back(p.fps);
    ys.push_back(p.error_cm);
  }
  const auto [x0, x1] = padded_range(xs);
  const auto [y0, y1] = padded_range(ys);
  auto px = [&, x0 = x0, x1 = x1](double x) {
    return plot.x + static_cast<int>(std::lround((x - x0) / (x1 - x0) * plot.width));
  };
  auto py = [&, y0 = y0, y1 = y1](double y) {
    return plot.y + plot.height - static_cast<int>(std::lround((y - y0) / (y1 - y0) * plot.height));
  };

  // Grid and ticks with numbers (decimals from the step, so 0.25 does not print as 0.2).
  auto ticks = [](double lo, double hi, int target) {
    const double step = nice_step(lo, hi, target);
    std::vector<double> t;
    for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) t.push_back(v);
    const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
    return std::make_pair(t, decimals);
  };
  char buf[64];
  const auto [xt, xd] = ticks(x0, x1, 6);
  for (double v : xt) {
    const int x = px(v);
    cv::line(canvas, cv::Point(x, plot.y), cv::Point(x, plot.y + plot.height), light, 1);
    cv::line(canvas, cv::Point(x, plot.y + plot.height), cv::Point(x, plot.y + plot.height + 6), black, 1);
    std::snprintf(buf, sizeof(buf), "%.*f", xd, std::abs(v) < 1e-12 ? 0.0 : v);
    int base = 0;
    const cv::Size ts = cv::getTextSize(buf, cv::FONT_HERSHEY_SIMPLEX, 0.42, 1, &base);
    draw_text(canvas, buf, cv::Point(x - ts.width / 2, plot.y + plot.height + 22), 0.42, black);
  }
  const auto [yt, yd] = ticks(y0, y1, 6);
  for (double v : yt) {
    const int y = py(v);
    cv::line(canvas, cv::Point(plot.x, y), cv::Point(plot.x + plot.width, y), light, 1);
    cv::line(canvas, cv::Point(plot.x - 6, y), cv::Point(plot.x, y), black, 1);
    std::snprintf(buf, sizeof(buf), "%.*f", yd, std::abs(v) < 1e-12 ? 0.0 : v);
    int base = 0;
    const cv::Size ts = cv::getTextSize(buf, cv::FONT_HERSHEY_SIMPLEX, 0.42, 1, &base);
    draw_text(canvas, buf, cv::Point(plot.x - 10 - ts.width, y + ts.height / 2), 0.42, black);
  }
  cv::rectangle(canvas, plot, black, 1);
  const std::string x_name = "FPS (minimum over scenes)";
  int base = 0;
  const cv::Size xs_size = cv::getTextSize(x_name, cv::FONT_HERSHEY_SIMPLEX, 0.48, 1, &base);
  draw_text(canvas, x_name, cv::Point(plot.x + (plot.width - xs_size.width) / 2, plot.y + plot.height + 46), 0.48,
            black);
  if (pts.empty()) {
    draw_text(canvas, "no configuration has this metric on every scene", cv::Point(plot.x + 12, plot.y + 30), 0.5, grey);
    return;
  }

  // The front, joined in FPS order, under the dots.
  std::vector<const PanelPoint*> front;
  for (const auto& p : pts)
    if (p.front) front.push_back(&p);
  std::sort(front.begin(), front.end(), [](const PanelPoint* a, const PanelPoint* b) {
    return a->fps != b->fps ? a->fps < b->fps : a->error_cm < b->error_cm;
  });
  for (size_t i = 1; i < front.size(); ++i)
    cv::line(canvas, cv::Point(px(front[i - 1]->fps), py(front[i - 1]->error_cm)),
             cv::Point(px(front[i]->fps), py(front[i]->error_cm)), red, 2, cv::LINE_AA);
  for (const auto& p : pts) {
    const cv::Point c(px(p.fps), py(p.error_cm));
    if (p.front) {
      cv::circle(canvas, c, 7, red, cv::FILLED, cv::LINE_AA);
      cv::circle(canvas, c, 7, black, 1, cv::LINE_AA);
    } else {
      cv::circle(canvas, c, 5, grey, cv::FILLED, cv::LINE_AA);
    }
  }
  // Names beside the dots, the front's first so that theirs stay in place; a name whose place is
  // taken moves up or down and gets a leader line back to its dot.
  std::vector<const PanelPoint*> order;
  for (const auto& p : pts) order.push_back(&p);
  std::stable_partition(order.begin(), order.end(), [](const PanelPoint* p) { return p->front; });
  std::vector<cv::Rect> taken;
  for (const PanelPoint* p : order) {
    const cv::Point c(px(p->fps), py(p->error_cm));
    const cv::Size ts = cv::getTextSize(p->label, cv::FONT_HERSHEY_SIMPLEX, 0.42, 1, &base);
    const bool to_left = c.x + 10 + ts.width > plot.x + plot.width;
    const int x = to_left ? c.x - 10 - ts.width : c.x + 10;
    const int y_home = c.y - ts.height / 2 - 2;
    cv::Rect box(x, y_home, ts.width, ts.height + 4);
    for (int k = 1; k < 12; ++k) {
      const bool free = std::none_of(taken.begin(), taken.end(), [&](const cv::Rect& r) { return (r & box).area() > 0; });
      if (free) break;
      box.y = y_home + (k % 2 ? 1 : -1) * ((k + 1) / 2) * (ts.height + 4);
    }
    taken.push_back(box);
    if (box.y != y_home)
      cv::line(canvas, c, cv::Point(to_left ? box.x + box.width : box.x, box.y + box.height / 2), grey, 1, cv::LINE_AA);
    draw_text(canvas, p->label, cv::Point(box.x, box.y + ts.height + 2), 0.42, p->front ? black : ink);
  }
  // Legend above the plot, right-aligned, where no dot can hide it.
  const int lx = plot.x + plot.width - 190, ly = area.y + 20;
  cv::circle(canvas, cv::Point(lx, ly), 6, red, cv::FILLED, cv::LINE_AA);
  cv::circle(canvas, cv::Point(lx, ly), 6, black, 1, cv::LINE_AA);
  draw_text(canvas, "front", cv::Point(lx + 12, ly + 5), 0.42, black);
  cv::circle(canvas, cv::Point(lx + 80, ly), 5, grey, cv::FILLED, cv::LINE_AA);
  draw_text(canvas, "dominated", cv::Point(lx + 92, ly + 5), 0.42, black);
}

}  // namespace

std::vector<bool> pareto_front(const std::vector<ParetoPoint>& points) {
  for (const auto& p : points)
    UNISLAM_CHECK(std::isfinite(p.fps) && std::isfinite(p.error), "pareto_front: points must be finite");
  // Sweep from the fastest: a point is dominated by a strictly faster one with error <=, or by an
  // equally fast one with a strictly smaller error. Equal points survive together.
  std::vector<size_t> order(points.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return points[a].fps > points[b].fps; });
  std::vector<bool> front(points.size(), false);
  double best_faster = std::numeric_limits<double>::infinity();  // min error over strictly faster points
  for (size_t g = 0; g < order.size();) {
    size_t e = g;
    double group_min = std::numeric_limits<double>::infinity();
    while (e < order.size() && points[order[e]].fps == points[order[g]].fps) group_min = std::min(group_min, points[order[e++]].error);
    for (size_t k = g; k < e; ++k) {
      const double err = points[order[k]].error;
      front[order[k]] = err < best_faster && err <= group_min;
    }
    best_faster = std::min(best_faster, group_min);
    g = e;
  }
  return front;
}

Result<ParetoStudy> build_pareto_study(const std::vector<RunRecord>& runs) {
  if (runs.empty()) return Status::Error("the Pareto study needs at least one run directory");
  ParetoStudy study;
  std::vector<std::string> labels;
  for (const auto& r : runs) {
    if (!r.fps) return error_at(r.dir, "no FPS (stats.json totals.fps); the Pareto study needs every run's speed");
    if (!r.ate_rmse_m)
      return error_at(r.dir, "no ATE (" + eval::metric_relative_path(eval::MetricKind::kTraj) +
                                 " result.ate_m.rmse, from `unislam eval traj --json`); "
                                 "the Pareto study needs every run's tracking error");
    if (std::find(study.scenes.begin(), study.scenes.end(), r.scene) == study.scenes.end()) study.scenes.push_back(r.scene);
    if (std::find(labels.begin(), labels.end(), r.label) == labels.end()) labels.push_back(r.label);
  }
  for (const auto& label : labels) {
    ParetoRow row;
    row.label = label;
    for (const auto& scene : study.scenes) {
      std::vector<const RunRecord*> mine;
      for (const auto& r : runs)
        if (r.label == label && r.scene == scene) mine.push_back(&r);
      ParetoCell c;
      c.runs = static_cast<int>(mine.size());
      c.fps = median_of(mine, [](const RunRecord& r) { return r.fps; });
      c.ate_m = median_of(mine, [](const RunRecord& r) { return r.ate_rmse_m; });
      c.accuracy_m = median_of(mine, [](const RunRecord& r) { return r.accuracy_m; });
      c.completion_m = median_of(mine, [](const RunRecord& r) { return r.completion_m; });
      c.completion_ratio_5cm = median_of(mine, cr5);
      row.per_scene.push_back(c);
    }
    ParetoCell& a = row.aggregate;
    for (const auto& c : row.per_scene) a.runs += c.runs;
    a.fps = worst_over(row.per_scene, &ParetoCell::fps, false);
    a.ate_m = worst_over(row.per_scene, &ParetoCell::ate_m, true);
    a.accuracy_m = worst_over(row.per_scene, &ParetoCell::accuracy_m, true);
    a.completion_m = worst_over(row.per_scene, &ParetoCell::completion_m, true);
    a.completion_ratio_5cm = worst_over(row.per_scene, &ParetoCell::completion_ratio_5cm, false);
    study.rows.push_back(std::move(row));
  }
  mark_front(study.rows, &ParetoCell::ate_m, &ParetoRow::on_ate_front);
  mark_front(study.rows, &ParetoCell::accuracy_m, &ParetoRow::on_accuracy_front);
  std::stable_sort(study.rows.begin(), study.rows.end(), [](const ParetoRow& a, const ParetoRow& b) {
    const auto &fa = a.aggregate.fps, &fb = b.aggregate.fps;
    if (fa.has_value() != fb.has_value()) return fa.has_value();
    if (fa && *fa != *fb) return *fa > *fb;
    return a.label < b.label;
  });
  return study;
}

std::string pareto_markdown(const ParetoStudy& study) {
  std::string scene_list;
  for (size_t i = 0; i < study.scenes.size(); ++i) scene_list += (i ? "/" : "") + study.scenes[i];
  std::string md = "# Pareto study\n\n";
  md += "One row per configuration (label). Per scene: the median over its runs (seeds) of FPS, ATE RMSE [cm], "
        "accuracy and completion [cm] (sample-to-sample) and completion ratio < 5 cm [%]; `runs` counts them per "
        "scene (" + scene_list + "). ";
  md += std::string(kAggregateNote) + " " + kFrontNote + " Rows by aggregate FPS, fastest first.\n\n";
  md += "| configuration | runs |";
  std::string rule = "|---|---:|";
  for (const auto& s : study.scenes) {
    const std::string n = md_cell(s);
    md += " " + n + " FPS | " + n + " ATE [cm] | " + n + " acc. [cm] | " + n + " comp. [cm] | " + n + " CR<5cm [%] |";
    rule += "---:|---:|---:|---:|---:|";
  }
  md += " all: FPS (min) | all: ATE [cm] (max) | all: acc. [cm] (max) | all: comp. [cm] (max) | all: CR<5cm [%] (min) |"
        " ATE/FPS front | acc./FPS front |\n";
  rule += "---:|---:|---:|---:|---:|:---:|:---:|\n";
  md += rule;
  auto cells = [](const ParetoCell& c) {
    return " " + fixed(c.fps, 1, 2) + " | " + fixed(c.ate_m, 100, 2) + " | " + fixed(c.accuracy_m, 100, 2) + " | " +
           fixed(c.completion_m, 100, 2) + " | " + fixed(c.completion_ratio_5cm, 100, 2) + " |";
  };
  for (const auto& row : study.rows) {
    md += "| " + md_cell(row.label) + " | " + runs_text(row) + " |";
    for (const auto& c : row.per_scene) md += cells(c);
    md += cells(row.aggregate);
    md += " " + front_text(row.on_ate_front) + " | " + front_text(row.on_accuracy_front) + " |\n";
  }
  md += "\n![ATE and accuracy against FPS; the fronts joined](pareto.png)\n";
  return md;
}

std::string pareto_csv(const ParetoStudy& study) {
  std::string csv = std::string("# Pareto study: per scene the median over runs (seeds). ") + kAggregateNote + "\n# " +
                    kFrontNote + " Front columns: 1 on the front, 0 not, empty without an aggregate.\n";
  std::vector<std::string> head = {"label"};
  for (const auto& s : study.scenes)
    for (const char* m : {"runs", "fps", "ate_cm", "accuracy_cm", "completion_cm", "cr_5cm_pct"})
      head.push_back(s + ":" + m);
  for (const char* m : {"all:runs", "all:fps_min", "all:ate_cm_max", "all:accuracy_cm_max", "all:completion_cm_max",
                        "all:cr_5cm_pct_min", "ate_fps_front", "accuracy_fps_front"})
    head.push_back(m);
  for (size_t i = 0; i < head.size(); ++i) csv += (i ? "," : "") + csv_field(head[i]);
  csv += "\n";
  auto cells = [](const ParetoCell& c) {
    return "," + std::to_string(c.runs) + "," + csv_num(c.fps, 1) + "," + csv_num(c.ate_m, 100) + "," +
           csv_num(c.accuracy_m, 100) + "," + csv_num(c.completion_m, 100) + "," + csv_num(c.completion_ratio_5cm, 100);
  };
  auto flag = [](const std::optional<bool>& f) { return !f ? std::string() : *f ? std::string("1") : std::string("0"); };
  for (const auto& row : study.rows) {
    csv += csv_field(row.label);
    for (const auto& c : row.per_scene) csv += cells(c);
    csv += cells(row.aggregate) + "," + flag(row.on_ate_front) + "," + flag(row.on_accuracy_front) + "\n";
  }
  return csv;
}

ImageU8 plot_pareto(const ParetoStudy& study, int width_px, int height_px) {
  UNISLAM_CHECK(width_px >= 200 && height_px >= 200, "plot_pareto: the figure needs at least 200 x 200 pixels");
  cv::Mat canvas(height_px, width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const int title_h = 44;
  char title[160];
  std::snprintf(title, sizeof(title), "Pareto study: %zu configurations, %zu scene%s (min FPS, max error over scenes)",
                study.rows.size(), study.scenes.size(), study.scenes.size() == 1 ? "" : "s");
  int base = 0;
  const cv::Size ts = cv::getTextSize(title, cv::FONT_HERSHEY_SIMPLEX, 0.7, 2, &base);
  draw_text(canvas, title, cv::Point(std::max(4, (width_px - ts.width) / 2), 30), 0.7, cv::Scalar(0, 0, 0), 2);
  auto points = [&](std::optional<double> ParetoCell::*error, std::optional<bool> ParetoRow::*flag) {
    std::vector<PanelPoint> pts;
    for (const auto& r : study.rows)
      if (r.aggregate.fps && r.aggregate.*error && r.*flag)
        pts.push_back({*r.aggregate.fps, 100 * *(r.aggregate.*error), r.label, *(r.*flag)});
    return pts;
  };
  const int half = width_px / 2;
  draw_panel(canvas, cv::Rect(0, title_h, half, height_px - title_h), "ATE RMSE [cm] against FPS",
             "ATE [cm] (max over scenes)", points(&ParetoCell::ate_m, &ParetoRow::on_ate_front));
  draw_panel(canvas, cv::Rect(half, title_h, width_px - half, height_px - title_h), "Accuracy [cm] against FPS",
             "accuracy [cm] (max over scenes)", points(&ParetoCell::accuracy_m, &ParetoRow::on_accuracy_front));
  return detail::image_from_bgr(canvas);
}

Status write_pareto(const ParetoStudy& study, const std::string& out_dir, int plot_width_px, int plot_height_px) {
  Status s = write_file_atomic(out_dir + "/pareto.md", pareto_markdown(study));
  if (s) s = write_file_atomic(out_dir + "/pareto.csv", pareto_csv(study));
  if (s) s = write_rgb8(out_dir + "/pareto.png", plot_pareto(study, plot_width_px, plot_height_px));
  return s;
}

}  // namespace unislam
