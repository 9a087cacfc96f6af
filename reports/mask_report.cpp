// The frame surfaces of synth.json, the picture frame, and the masked-fraction plot and groups.
#include "reports/mask_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "reports/svg_plot.h"

namespace unislam {
namespace {
namespace fs = std::filesystem;

const svg::Rgb kLine{31, 119, 180}, kWindow{23, 190, 207}, kGlossy{148, 103, 189}, kMover{214, 39, 40};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

double FrameSurfaces::total(size_t k) const {
  if (k >= frames()) return 0;
  return dark[k] + glossy[k] + backdrop[k] + mover[k];
}

Result<std::optional<FrameSurfaces>> read_frame_surfaces(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::optional<FrameSurfaces>();
  auto text = read_file(path);
  if (!text) return text.status();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(*text);
  } catch (const std::exception& e) {
    return Status::Error(path + ": not JSON: " + std::string(e.what()));
  }
  if (!j.is_object() || !j.contains("sensor") || !j["sensor"].is_object() || !j["sensor"].contains("frame_surfaces"))
    return std::optional<FrameSurfaces>();
  const nlohmann::json& f = j["sensor"]["frame_surfaces"];
  if (!f.is_object())
    return Status::Error(path + ": key 'sensor.frame_surfaces': expected an object of per-frame share arrays");
  FrameSurfaces s;
  const std::pair<const char*, std::vector<double>*> keys[] = {
      {"dark", &s.dark}, {"glossy", &s.glossy}, {"backdrop", &s.backdrop}, {"mover", &s.mover}};
  for (const auto& [name, out] : keys) {
    const std::string key = std::string("sensor.frame_surfaces.") + name;
    if (!f.contains(name) || !f[name].is_array())
      return Status::Error(path + ": key '" + key + "': expected an array of shares in [0, 1], one per frame");
    for (size_t k = 0; k < f[name].size(); ++k) {
      const nlohmann::json& v = f[name][k];
      const double x = v.is_number() ? v.get<double>() : std::nan("");
      if (!(x >= 0 && x <= 1))
        return Status::Error(path + ": key '" + key + "[" + std::to_string(k) + "]': expected a share in [0, 1], got " +
                             v.dump());
      out->push_back(x);
    }
  }
  if (s.glossy.size() != s.dark.size() || s.backdrop.size() != s.dark.size() || s.mover.size() != s.dark.size())
    return Status::Error(path + ": key 'sensor.frame_surfaces': the arrays differ in length (dark " +
                         std::to_string(s.dark.size()) + ", glossy " + std::to_string(s.glossy.size()) +
                         ", backdrop " + std::to_string(s.backdrop.size()) + ", mover " +
                         std::to_string(s.mover.size()) + "), expected one share per frame in each");
  return std::optional<FrameSurfaces>(std::move(s));
}

std::string render_stem(int frame) {
  char b[32];
  std::snprintf(b, sizeof(b), "frame%06d", frame);
  return b;
}

std::vector<int> rendered_frames(const std::string& run_dir) {
  std::vector<int> frames;
  std::error_code ec;
  const std::string dir = run_dir + "/renders/exr";
  if (!fs::is_directory(dir, ec)) return frames;
  const std::string prefix = "frame", suffix = "_uncertainty.exr";
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    // frame, at least six digits (render_stem), the suffix.
    if (n.size() < prefix.size() + 6 + suffix.size() || n.size() > prefix.size() + 9 + suffix.size() ||
        n.compare(0, prefix.size(), prefix) != 0 || n.compare(n.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const std::string digits = n.substr(prefix.size(), n.size() - prefix.size() - suffix.size());
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) continue;
    frames.push_back(std::atoi(digits.c_str()));
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

std::optional<int> picture_frame(const std::vector<int>& rendered, const FrameSurfaces* surfaces) {
  if (rendered.empty()) return std::nullopt;
  if (!surfaces) return rendered.back();
  // Shares carry 4 decimals: totals that differ by rounding in their sums are a tie.
  int best = rendered.front();
  for (int k : rendered)
    if (surfaces->total(static_cast<size_t>(k)) >= surfaces->total(static_cast<size_t>(best)) - 1e-9) best = k;
  return best;
}

std::optional<double> masked_fraction_at(const RunStats& stats, int frame) {
  for (const FrameStats& f : stats.frames)
    if (static_cast<int64_t>(f.frame) == frame && f.tracking) return f.tracking->masked_fraction;
  return std::nullopt;
}

std::string masked_fraction_caption(const RunStats& stats, int frame) {
  const std::optional<double> m = masked_fraction_at(stats, frame);
  if (!m)
    return "frame " + std::to_string(frame) + " has no tracking record in stats.json (the first frame is not tracked), "
           "so no masked fraction";
  return "the tracking of frame " + std::to_string(frame) + " masked " + svg::tick_label(100 * *m) +
         " % of its tracking rays (stats.json tracking.masked_fraction)";
}

std::string picture_frame_reason(int frame, const FrameSurfaces* surfaces) {
  if (!surfaces) return "frame " + std::to_string(frame) + ", the last rendered frame";
  return "frame " + std::to_string(frame) + ", of the rendered frames the one with the largest share (" +
         svg::tick_label(100 * surfaces->total(static_cast<size_t>(frame))) +
         " %) of depth pixels on dark, glossy, backdrop and moving surfaces (synth.json sensor.frame_surfaces)";
}

std::vector<std::pair<double, double>> frame_intervals(const std::vector<int>& frames) {
  std::vector<std::pair<double, double>> out;
  for (size_t i = 0; i < frames.size();) {
    size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
    out.push_back({frames[i] - 0.5, frames[j] + 0.5});
    i = j + 1;
  }
  return out;
}

FramesInView frames_in_view(const FrameSurfaces& s) {
  FramesInView v;
  for (size_t k = 0; k < s.frames(); ++k) {
    if (s.backdrop[k] > 0) v.window.push_back(static_cast<int>(k));
    if (s.glossy[k] > 0) v.glossy.push_back(static_cast<int>(k));
    if (s.mover[k] > 0) v.mover.push_back(static_cast<int>(k));
  }
  return v;
}

std::string masked_fraction_plot(const RunStats& stats, const FrameSurfaces* surfaces) {
  std::vector<double> xs, ys;
  double top = 0;
  for (const FrameStats& f : stats.frames) {
    if (!f.tracking) continue;
    xs.push_back(static_cast<double>(f.frame));
    ys.push_back(100 * f.tracking->masked_fraction);
    top = std::max(top, ys.back());
  }
  svg::Plot p(560, 260);
  p.set_title("Tracking rays masked by the pixel uncertainty");
  p.set_x_label("frame");
  p.set_y_label("masked rays [%]");
  if (!stats.frames.empty()) {
    const double lo = static_cast<double>(stats.frames.front().frame), hi = static_cast<double>(stats.frames.back().frame);
    p.set_x_range(lo - 0.5, std::max(hi, lo + 1) + 0.5);
  }
  // From zero, and room above the line for the legend; an all-zero series still gets an axis.
  p.set_y_range(0, top > 0 ? 1.45 * top : 1.0);
  if (surfaces) {
    const FramesInView v = frames_in_view(*surfaces);
    p.add_bands(frame_intervals(v.window), kWindow, "sees the window");
    p.add_bands(frame_intervals(v.glossy), kGlossy, "sees glossy/glass parts");
    p.add_bands(frame_intervals(v.mover), kMover, "sees the moving object");
  }
  p.add_line(xs, ys, kLine, "masked fraction", 1.4);
  p.add_points(xs, ys, kLine, "", 2);
  return p.svg();
}

std::vector<MaskedGroup> masked_fraction_groups(const RunStats& stats, const FrameSurfaces* surfaces) {
  std::vector<double> all, window, glossy, mover, none;
  for (const FrameStats& f : stats.frames) {
    if (!f.tracking) continue;
    const double m = f.tracking->masked_fraction;
    all.push_back(m);
    if (!surfaces || f.frame >= surfaces->frames()) continue;
    const size_t k = f.frame;
    if (surfaces->backdrop[k] > 0) window.push_back(m);
    if (surfaces->glossy[k] > 0) glossy.push_back(m);
    if (surfaces->mover[k] > 0) mover.push_back(m);
    if (surfaces->backdrop[k] <= 0 && surfaces->glossy[k] <= 0 && surfaces->mover[k] <= 0) none.push_back(m);
  }
  auto group = [](const std::string& what, const std::vector<double>& v) {
    MaskedGroup g;
    g.frames_that = what;
    g.frames = v.size();
    g.median = median(v);
    g.max = v.empty() ? 0 : *std::max_element(v.begin(), v.end());
    return g;
  };
  std::vector<MaskedGroup> out = {group("are tracked", all)};
  if (surfaces) {
    out.push_back(group("see the window", window));
    out.push_back(group("see glossy/glass parts", glossy));
    out.push_back(group("see the moving object", mover));
    out.push_back(group("see none of these", none));
  }
  return out;
}

std::string masked_groups_sentence(const std::vector<MaskedGroup>& groups) {
  std::string s;
  for (const MaskedGroup& g : groups) {
    if (!s.empty()) s += "; ";
    if (g.frames == 0) {
      s += g.frames_that == "are tracked" ? "no tracked frame" : "none of the tracked frames " + g.frames_that;
      continue;
    }
    s += "median " + svg::tick_label(100 * g.median) + " % (largest " + svg::tick_label(100 * g.max) + " %) over the " +
         std::to_string(g.frames) + " frames that " + g.frames_that;
  }
  return s;
}

}  // namespace unislam
