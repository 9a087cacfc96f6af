// `unislam demo`: the main job on the embedded default. Synthesises small scenes (clean,
// degraded and sensor), runs the SLAM, scores each run under the co-slam protocol with the eval
// library's pipelines (the functions and JSON writer behind `unislam eval ... --json`, so the
// metrics files are exactly what a user gets), and writes DIR/report.md with the tables and pictures and
// DIR/report.html with the tables and the per-run plots (reports/html_report.h). Every argument
// is checked before any work; the synthesised data is cached in DIR/data/ under a name made of
// every option that shapes it (a folder holding anything but an earlier demo is refused, and
// --overwrite empties an earlier demo's first); a step that fails (an evaluation, an empty mesh) still
// leaves the report, and makes the demo exit 1.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/unislam/commands.h"
#include "apps/unislam/eval_cameras.h"
#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/log.h"
#include "core/output_dir.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/status.h"
#include "core/trajectory.h"
#include "datasets/dataset.h"
#include "datasets/synth/sequence.h"
#include "eval/depth_pipeline.h"
#include "eval/mesh_pipeline.h"
#include "eval/metric_files.h"
#include "eval/protocol.h"
#include "eval/render_pipeline.h"
#include "eval/result_json.h"
#include "eval/traj_pipeline.h"
#include "reports/figures.h"
#include "reports/html_report.h"
#include "reports/mask_report.h"
#include "reports/reference.h"
#include "reports/run_report.h"
#include "reports/svg_plot.h"
#include "slam/system/options.h"
#include "slam/system/run_stats.h"
#include "slam/system/slam_system.h"

namespace unislam::app {
namespace {
namespace fs = std::filesystem;

struct DemoArgs {
  std::string out = "demo-out";
  std::string preset = "fast";
  std::string scene = "room";
  int frames = 100;
  std::string size = "320x240";
  uint64_t seed = 0;
  int render_every = 10;
  int depth_views = 200;
  bool no_unseen = false;  // Depth L1 views without the sequences' unseen points
  bool overwrite = false;  // empty a folder holding an earlier demo first (its data cache too)
  bool json = false;       // the result as one JSON object on stdout
  std::vector<std::string> sets;
};

nlohmann::ordered_json optional_json(const std::optional<double>& v) {
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
}

// One evaluation's result file, or why there is none.
using EvalJson = std::function<Result<nlohmann::json>()>;

template <class R>
Result<nlohmann::json> as_json(const Result<R>& r) {
  if (!r.ok()) return r.status();
  return eval::to_json(*r);
}

// Runs `evaluate` and writes its JSON to `json_path` (eval::write_result_json: the bytes
// `unislam eval ... --json` prints). On failure the message goes to `log_path`, as the command
// line prints it, and false is returned, so the report can say which metric is missing and why
// while the other metrics are still computed.
bool eval_to_file(const std::string& what, const EvalJson& evaluate, const std::string& json_path,
                  const std::string& log_path) {
  std::ofstream log(log_path, std::ios::app);  // created even when every evaluation succeeds
  std::string error;
  try {
    auto j = evaluate();
    if (j.ok()) {
      const Status s = eval::write_result_json(json_path, *j);
      if (s.ok()) return true;
      error = "error: " + s.message();
    } else {
      error = "error: " + j.status().message();
    }
  } catch (const std::exception& e) {
    error = std::string("error: internal error: ") + e.what();
  }
  log << "unislam: " << error << "\n";
  log_warning("evaluation failed (see " + log_path + "): " + what);
  return false;
}

// The demo's sequences: `unislam synth --variant clean|degraded|sensor`.
enum class VariantKind { kClean, kDegraded, kSensor };
constexpr VariantKind kVariants[] = {VariantKind::kClean, VariantKind::kDegraded, VariantKind::kSensor};

// synth.json's "variant" of the data `so` makes.
std::string variant_name(const synth::SequenceOptions& so) {
  return so.sensor ? "sensor" : so.degraded ? "degraded" : "clean";
}

// The synthesis options of one variant (every option that shapes the data).
synth::SequenceOptions sequence_options(const DemoArgs& a, int w, int h, VariantKind kind) {
  synth::SequenceOptions so;
  so.scene = a.scene;
  so.frames = a.frames;
  so.width = w;
  so.height = h;
  so.seed = a.seed;
  so.degraded = kind != VariantKind::kClean;  // the sensor variant is the degraded one plus its effects
  so.sensor = kind == VariantKind::kSensor;
  return so;
}

// The cache folder of a variant's data: named by every option that shapes it, so a demo with
// another --scene, --size, --frames or --seed never reuses it.
std::string data_folder(const std::string& out, const synth::SequenceOptions& so) {
  return out + "/data/" + so.scene + "-" + variant_name(so) + "-" + std::to_string(so.width) +
         "x" + std::to_string(so.height) + "-" + std::to_string(so.frames) + "f-seed" + std::to_string(so.seed);
}

// Whether `dir` holds a complete sequence made with `so`: synth.json (written last) records the
// same options (a sequence without `pixel_samples` was made with one colour ray per pixel).
bool cached_sequence_matches(const std::string& dir, const synth::SequenceOptions& so) {
  auto text = read_file(dir + "/synth.json");
  if (!text) return false;
  try {
    const auto j = nlohmann::json::parse(*text);
    return j.at("scene") == so.scene && j.at("seed") == so.seed && j.at("frames") == so.frames &&
           j.at("width") == so.width && j.at("height") == so.height &&
           j.at("variant") == variant_name(so) && j.value("pixel_samples", 1) == so.pixel_samples;
  } catch (const std::exception&) {
    return false;
  }
}

// Every argument checked before any work, each error naming its option.
void check_demo_args(const DemoArgs& a, int* w, int* h) {
  int n = 0;
  if (std::sscanf(a.size.c_str(), "%dx%d%n", w, h, &n) != 2 || n != static_cast<int>(a.size.size()) || *w < 32 ||
      *h < 32)
    throw UsageError("--size: expected WxH with both >= 32, got '" + a.size + "'");
  if (a.frames < 2) throw UsageError("--frames must be >= 2, got " + std::to_string(a.frames));
  if (a.render_every < 1)
    throw UsageError("--render-every must be >= 1 (the demo scores the renders of every k-th frame), got " +
                     std::to_string(a.render_every));
  if (a.depth_views == 0)
    throw UsageError("--depth-views must be > 0 (or negative for the protocol's count), got 0");
  for (VariantKind kind : kVariants) {
    const Status s = sequence_options(a, *w, *h, kind).Check();
    if (!s) throw UsageError("--scene/--frames/--size: " + s.message());
  }
  // The SLAM options as the runs will build them (the synthetic family), so a bad --preset or
  // --set stops the demo before the data is made.
  SlamOptions opt = value_or_throw(preset_options(a.preset, "synthetic"));
  Config cfg;
  for (const auto& s : a.sets) ok_or_throw(cfg.set_from_string(s, "--set"));
  ok_or_throw(apply_config(cfg, &opt));
}

int demo_command(const DemoArgs& a) {
  const auto t_start = std::chrono::steady_clock::now();
  int w = 0, h = 0;
  check_demo_args(a, &w, &h);
  // The demo writes only into a new or empty folder or one an earlier demo wrote (whose data
  // cache it reuses, as documented); --overwrite empties the latter first.
  OutputDirRule rule;
  rule.holds = "an earlier demo";
  rule.holds_none = "no earlier demo";
  rule.markers = {"report.md", "report.html", "data", "runs", "eval.log"};
  rule.keep_own = true;
  std::string notice;
  ok_or_throw(prepare_output_dir(a.out, rule, a.overwrite, &notice));
  if (!notice.empty()) log_info("demo: " + notice);
  const std::string log_path = a.out + "/eval.log";
  struct Variant {
    std::string name;
    VariantKind kind;
  };
  std::vector<Variant> variants;
  for (VariantKind kind : kVariants)
    variants.push_back({a.scene + "-" + variant_name(sequence_options(a, w, h, kind)), kind});
  std::vector<RunRecord> records;
  nlohmann::ordered_json runs_json = nlohmann::ordered_json::array();  // --json's "runs"
  std::vector<std::string> failed;  // the steps that failed; any makes the demo exit 1
  std::string figures_md;
  for (const auto& v : variants) {
    const synth::SequenceOptions so = sequence_options(a, w, h, v.kind);
    const std::string data = data_folder(a.out, so);
    const std::string run = a.out + "/runs/" + v.name;
    // 1. Synthesise, unless the folder already holds this very sequence.
    if (cached_sequence_matches(data, so)) {
      log_info("demo: reusing " + data);
    } else {
      log_info("demo: synthesising " + v.name + " (" + a.size + ", " + std::to_string(a.frames) + " frames)");
      std::error_code ec;
      fs::remove_all(data, ec);  // a partial sequence: no stale frame may mix into the new one
      ProgressBar bar(a.frames, "synth " + v.name);
      value_or_throw(synth::write_sequence(so, data, [&] { bar.tick(); }));
      bar.finish();
    }
    // Its unseen points, as `unislam synth` writes them (also for a cache made before them).
    if (!a.no_unseen && !fs::exists(data + "/unseen.ply")) value_or_throw(write_dataset_unseen(data, "auto", eval::UnseenOptions{}));
    // 2. Run the SLAM.
    log_info("demo: running Uni-SLAM (" + a.preset + ") on " + v.name);
    auto src = value_or_throw(open_dataset(data, "auto"));
    SlamOptions opt = value_or_throw(preset_options(a.preset, src->type_name()));
    Config cfg;
    cfg.set("system.render_every", std::to_string(a.render_every), "demo");
    // The rendering table scores the run's result: the final map at the final trajectory
    // (rendered as each frame went, early frames would show the map of their moment).
    cfg.set("system.render_final", "true", "demo");
    cfg.set("system.seed", std::to_string(a.seed), "demo");
    cfg.set("system.label", a.preset, "demo");
    for (const auto& s : a.sets) ok_or_throw(cfg.set_from_string(s, "--set"));
    ok_or_throw(apply_config(cfg, &opt));
    ProgressBar bar(static_cast<int64_t>(src->size()), "slam " + v.name);
    RunControl control;
    control.overwrite = true;  // the demo's own run folder: each demo runs afresh
    control.on_frame = [&](const FrameReport& r) {
      char buf[128];
      std::snprintf(buf, sizeof(buf), "%.2f fps  unc %.1e  %s", r.fps, r.uncertainty, r.events.c_str());
      bar.tick(1, buf);  // without a terminal: progress lines at a bounded rate (core/progress.h)
    };
    ok_or_throw(run_slam(opt, *src, run, control));
    bar.finish();
    // 3. Evaluate with the pipelines behind `unislam eval`.
    log_info("demo: evaluating " + v.name + " (protocol co-slam)");
    ok_or_throw(ensure_dir(eval::metrics_dir(run)));
    const EvalJson traj_json = [&]() -> Result<nlohmann::json> {
      const eval::TrajEvalInputs in{data + "/traj.txt", run + "/traj.txt", "replica", "replica"};
      return as_json(eval::evaluate_trajectory_files(in, eval::TrajEvalProtocol{}));
    };
    auto step = [&](const std::string& what, const EvalJson& evaluate, const std::string& json_path) {
      const bool ok = eval_to_file(what, evaluate, json_path, log_path);
      if (!ok) failed.push_back(what);
      return ok;
    };
    step("eval traj of " + run + "/traj.txt", traj_json, eval::metric_file_path(run, eval::MetricKind::kTraj));
    if (!fs::exists(run + "/mesh.ply")) {
      const std::string what = "eval mesh of " + run + ": no mesh.ply (the reconstructed mesh is empty)";
      std::ofstream(log_path, std::ios::app) << "unislam: error: " << what << "\n";
      log_warning("evaluation failed (see " + log_path + "): " + what);
      failed.push_back(what);
    } else {
      // Depth L1 renders the culled meshes (as the reference scripts do): the raw marching-cubes
      // mesh also holds surfaces the cameras never saw.
      const std::string culled = eval::metrics_dir(run) + "/culled";
      const EvalJson mesh_json = [&]() -> Result<nlohmann::json> {
        auto p = eval::protocol_preset("co-slam");
        if (!p.ok()) return p.status();
        p->seed = a.seed;
        eval::MeshEvalInputs in;
        in.gt_path = data + "/mesh.ply";
        in.rec_path = run + "/mesh.ply";
        in.save_culled_dir = culled;
        auto cams = dataset_culling_cameras(data, "auto");
        if (!cams.ok()) return cams.status();
        in.cameras = std::move(cams).value();
        return as_json(eval::evaluate_mesh(in, *p));
      };
      const EvalJson depth_json = [&]() -> Result<nlohmann::json> {
        auto p = eval::protocol_preset("co-slam");
        if (!p.ok()) return p.status();
        p->seed = a.seed;
        // As `eval depth-l1 --views N` treats N (negative: the protocol's count; 0 was refused
        // before any work).
        if (a.depth_views > 0) p->depth_l1.views = a.depth_views;
        if (a.no_unseen) p->depth_l1.use_unseen = false;
        // The views avoid the points no frame saw (data/unseen.ply, written with the sequence).
        eval::DepthEvalInputs in{culled + "/gt_culled.ply", culled + "/rec_culled.ply"};
        in.dataset_dir = data;
        return as_json(eval::evaluate_depth_l1(in, *p));
      };
      if (step("eval mesh of " + run + "/mesh.ply", mesh_json, eval::metric_file_path(run, eval::MetricKind::kMesh)))
        step("eval depth-l1 of " + culled, depth_json, eval::metric_file_path(run, eval::MetricKind::kDepthL1));
    }
    const EvalJson render_json = [&]() -> Result<nlohmann::json> {
      return as_json(eval::evaluate_renders({data + "/results", run + "/renders/color"}));
    };
    step("eval render of " + run + "/renders/color", render_json, eval::metric_file_path(run, eval::MetricKind::kRender));
    records.push_back(value_or_throw(read_run_dir(run)));
    records.back().scene = v.name;
    {
      const RunRecord& rec = records.back();
      nlohmann::ordered_json rj;
      rj["name"] = v.name;
      rj["data"] = data;
      rj["run_dir"] = run;
      nlohmann::ordered_json metrics;
      for (eval::MetricKind k : {eval::MetricKind::kTraj, eval::MetricKind::kMesh, eval::MetricKind::kDepthL1,
                                 eval::MetricKind::kRender}) {
        const std::string f = eval::metric_file_path(run, k);
        metrics[fs::path(f).stem().string()] = fs::exists(f) ? nlohmann::ordered_json(f) : nullptr;
      }
      rj["metrics"] = metrics;
      rj["ate_rmse_m"] = optional_json(rec.ate_rmse_m);
      rj["accuracy_m"] = optional_json(rec.accuracy_m);
      rj["completion_m"] = optional_json(rec.completion_m);
      rj["depth_l1_m"] = optional_json(rec.depth_l1_m);
      rj["psnr_db"] = optional_json(rec.psnr_db);
      rj["fps"] = optional_json(rec.fps);
      runs_json.push_back(rj);
    }

    // 4. Pictures: rendered beside ground truth, uncertainty, top-down trajectory, all at one
    // frame: on the sensor sequence the rendered frame whose depth camera sees most of what the
    // masks are for (reports/mask_report.h picture_frame, as report.html picks it).
    const std::string fig = a.out + "/figures";
    ok_or_throw(ensure_dir(fig));
    figures_md += "### " + v.name + "\n\n";
    auto surfaces = read_frame_surfaces(data + "/synth.json");
    if (!surfaces) failed.push_back("frame surfaces of " + v.name + ": " + surfaces.status().message());
    const FrameSurfaces* surf = surfaces && surfaces->has_value() ? &**surfaces : nullptr;
    auto stats = read_run_stats(run + "/stats.json");
    if (!stats) failed.push_back("masked fractions of " + v.name + ": " + stats.status().message());
    const std::optional<int> frame = picture_frame(rendered_frames(run), surf);
    std::string cmp, unc_exr, std_exr;
    if (frame) {
      const std::string stem = render_stem(*frame);
      cmp = run + "/renders/compare/" + stem + ".png";
      unc_exr = run + "/renders/exr/" + stem + "_uncertainty.exr";
      std_exr = run + "/renders/exr/" + stem + "_depth_std.exr";
      std::error_code ec;
      fs::copy_file(cmp, fig + "/" + v.name + "_render.png", fs::copy_options::overwrite_existing, ec);
      if (ec) failed.push_back("render figure of " + v.name + ": cannot copy " + cmp + ": " + ec.message());
      else
        figures_md += "Rendered colour (left) beside the input frame (right), " + stem + " (" +
                      picture_frame_reason(*frame, surf) + "):\n\n![render](figures/" + v.name + "_render.png)\n\n";
    }
    // Both maps on a log scale over their own range (reports/figures.h colorize_log): a fixed
    // range shows a converged map as one colour.
    auto log_map = [&](const std::string& exr, const std::string& png, const std::string& what, double scale,
                       const std::string& unit, const std::string& caption) {
      if (exr.empty()) return;
      auto m = read_exr(exr);
      if (!m) {
        failed.push_back(what + " figure of " + v.name + ": " + m.status().message());
        return;
      }
      for (float& x : m->data) x = static_cast<float>(x * scale);
      auto c = colorize_log(*m);
      if (!c) {
        failed.push_back(what + " figure of " + v.name + ": " + exr + ": " + c.status().message());
        return;
      }
      ok_or_throw(write_rgb8(fig + "/" + v.name + png, c->image));
      char range[96];
      std::snprintf(range, sizeof(range), "%.1e%s (blue) to %.1e%s (red)", c->lo, unit.c_str(), c->hi, unit.c_str());
      char zeros[96] = "";
      if (c->not_positive > 0)
        std::snprintf(zeros, sizeof(zeros), "; %.1f %% of the pixels are 0, drawn blue",
                      100.0 * static_cast<double>(c->not_positive) / static_cast<double>(m->data.size()));
      figures_md += caption + ", log scale over the map's 1st-99th percentile, " + std::string(range) + zeros +
                    ":\n\n![" +
                    what + "](figures/" + v.name + png + ")\n\n";
    };
    log_map(unc_exr, "_uncertainty.png", "uncertainty", 1.0, "",
            "Pixel uncertainty (1 - p)^2 at the same frame (the confidence mask drops pixels above 1e-2" +
                (stats && frame ? "; " + masked_fraction_caption(*stats, *frame) : std::string()) + ")");
    log_map(std_exr, "_depth_uncertainty.png", "depth uncertainty", 100.0, " cm",
            "Depth uncertainty sqrt(sum w (d - t)^2) (supp. eq.) rendered from the model alone");
    auto gt = read_trajectory(data + "/traj.txt", TrajectoryFormat::kReplica);
    auto est = read_trajectory(run + "/traj.txt", TrajectoryFormat::kReplica);
    if (!gt || !est) {
      failed.push_back("trajectory figure of " + v.name + ": " + (gt ? est : gt).status().message());
    } else {
      std::vector<Vec3d> gp, ep;
      for (const auto& p : gt->world_from_cam) gp.push_back(p.translation());
      for (const auto& p : est->world_from_cam) ep.push_back(p.translation());
      ok_or_throw(write_rgb8(fig + "/" + v.name + "_trajectory.png", plot_trajectories_topdown(gp, ep, 480, 480)));
      figures_md += "Camera path seen from above (ground truth green, estimate red, before alignment):\n\n"
                    "![trajectory](figures/" + v.name + "_trajectory.png)\n\n";
    }
    // The masked fraction over frames: the plot of report.html as a file, and its groups.
    if (stats) {
      // The tracked frames' mean masked fraction (stats.json tracking.masked_fraction).
      double sum = 0;
      int tracked = 0;
      for (const auto& f : stats->frames)
        if (f.tracking) {
          sum += f.tracking->masked_fraction;
          ++tracked;
        }
      runs_json.back()["tracked_frames"] = tracked;
      runs_json.back()["mean_masked_fraction"] = tracked > 0 ? nlohmann::ordered_json(sum / tracked) : nullptr;
      const std::string svg_name = v.name + "_masked_fraction.svg";
      ok_or_throw(write_file_atomic(fig + "/" + svg_name, masked_fraction_plot(*stats, surf)));
      figures_md += "Tracking rays the pixel-uncertainty mask took out of the tracking loss, per tracked frame "
                    "(stats.json `tracking.masked_fraction`)" +
                    std::string(surf ? "; shaded where the depth camera sees the window, glossy or glass parts or "
                                       "the moving object (synth.json `sensor.frame_surfaces`)"
                                     : "") +
                    ":\n\n![masked fraction](figures/" + svg_name + ")\n\n"
                    "| frames that | frames | median masked [%] | largest [%] |\n|---|---:|---:|---:|\n";
      for (const MaskedGroup& g : masked_fraction_groups(*stats, surf))
        figures_md += "| " + g.frames_that + " | " + std::to_string(g.frames) + " | " +
                      (g.frames ? svg::tick_label(100 * g.median) : "-") + " | " +
                      (g.frames ? svg::tick_label(100 * g.max) : "-") + " |\n";
      figures_md += "\n";
    }
  }

  // 5. Tables and the report.
  std::vector<ResultTable> tables = build_report_tables(records);
  ok_or_throw(write_report_tables(tables, a.out, {"md", "tex", "csv", "json"}));
  const double minutes =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count() / 60.0;
  std::time_t now = std::time(nullptr);
  char when[64];
  std::strftime(when, sizeof(when), "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  std::string md = "# unislam demo report\n\n";
  md += "Generated " + std::string(when) + " by `unislam demo --preset " + a.preset + "` (unislam " + UNISLAM_VERSION +
        ", " + std::to_string(num_threads()) + " threads, " + std::to_string(minutes).substr(0, 4) + " minutes).\n\n";
  md += "Data: the synthetic scene `" + a.scene + "` rendered by `unislam synth` at " + a.size + ", " +
        std::to_string(a.frames) + " frames, seed " + std::to_string(a.seed) +
        "; `-degraded` adds a fast-motion burst, motion blur, depth noise 0.0012 z^2, holes, an invalid border "
        "and dropout; `-sensor` adds to those what real RGB-D sensors do (dark and glossy parts and a window onto a "
        "far backdrop with colour but no depth, range and incidence limits, flying pixels, a person-sized moving "
        "cylinder, exposure and white-balance drift, colour taken 10 ms after depth; docs/synth.md), and its "
        "pictures are taken at the rendered frame that sees most of them. Trajectories are scored after SE(3) "
        "alignment; meshes under the co-slam protocol with ground-truth poses for culling; rendering on every " +
        std::to_string(a.render_every) + "th frame from the final map at the final trajectory, from the model alone. Depth L1 renders the culled meshes from random virtual views, "
        "redrawn while they see a point of the ground truth that no frame saw (the sequence's unseen.ply; the "
        "table's caption says whether it was used): without them it mostly measures where the two meshes' "
        "unobserved holes differ, not the surface error (docs/evaluation.md). Raw metrics: `runs/*/metrics/*.json`; the same tables as LaTeX, CSV and "
        "JSON: `tables.tex`, `tables.csv`, `tables.json`; with per-run plots (trajectory coloured by ATE, ATE, "
        "uncertainty and events against camera speed, time per frame): `report.html`.\n\n";
  md += "## Tables\n\n";
  for (const auto& t : tables) md += t.to_markdown() + "\n";
  md += "## Pictures\n\n" + figures_md;
  auto ref = reference_tables("replica");
  if (ref) {
    md += "## For reference: the paper's Replica numbers\n\nReported by the Uni-SLAM paper on the real Replica "
          "scenes with an RTX 4090: different data, protocol and hardware, not comparable cell by cell with the "
          "synthetic runs above.\n\n";
    for (const auto& t : *ref)
      if (t.id() == "ref_replica_ate" || t.id() == "ref_replica_runtime") md += t.to_markdown() + "\n";
  }
  ok_or_throw(write_file_atomic(a.out + "/report.md", md));
  // The same tables and the per-run plots as one page (reports/html_report.h).
  HtmlReportOptions html;
  html.title = "unislam demo report";
  html.intro.push_back("Generated " + std::string(when) + " by `unislam demo --preset " + a.preset + "` (unislam " +
                       UNISLAM_VERSION + "): the synthetic scene `" + a.scene + "` at " + a.size + ", " +
                       std::to_string(a.frames) + " frames, seed " + std::to_string(a.seed) +
                       ", clean, degraded and sensor. report.md holds the same tables with notes on the protocol.");
  ok_or_throw(write_html_report(records, tables, a.out, html));
  if (a.json) {
    nlohmann::ordered_json j;
    j["out"] = a.out;
    j["report_md"] = a.out + "/report.md";
    j["report_html"] = a.out + "/report.html";
    j["preset"] = a.preset;
    j["frames"] = a.frames;
    j["size"] = a.size;
    j["seed"] = a.seed;
    j["runs"] = runs_json;
    j["failed"] = failed;
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("%s\n%s\n", (a.out + "/report.md").c_str(), (a.out + "/report.html").c_str());
  }
  if (!failed.empty()) {
    // The report is written with what there is; the exit status says it is incomplete.
    std::string list;
    for (const auto& f : failed) list += "\n  " + f;
    throw InputError(std::to_string(failed.size()) + " step(s) of the demo failed (details in " + log_path +
                     "):" + list);
  }
  return kExitOk;
}

CommandRegistrar reg({"demo",
                      [](CLI::App& app) -> std::function<int()> {
                        auto* sub = app.add_subcommand(
                            "demo",
                            "the main job: synthesise, run, evaluate (co-slam protocol) and write report.md and "
                            "report.html");
                        sub->footer(
                            "Three sequences of --scene, each --frames long: SCENE-clean, SCENE-degraded (fast-motion\n"
                            "burst, blur, depth noise, holes, dropout) and SCENE-sensor (`unislam synth --variant\n"
                            "sensor`: also dark and glossy parts and a window onto a far backdrop with colour but no\n"
                            "depth, flying pixels, a moving cylinder, exposure drift; docs/synth.md). Each is cached in\n"
                            "OUT/data/SCENE-VARIANT-WxH-Nf-seedS and run, scored and pictured: the render beside the\n"
                            "input and the uncertainty maps at one rendered frame (the last; for SCENE-sensor the one\n"
                            "whose depth camera sees the largest share of dark, glossy, backdrop and mover pixels,\n"
                            "from its synth.json, the caption giving that frame's masked fraction of tracking rays),\n"
                            "and the masked fraction per frame, the frames that see the window, glass or the moving\n"
                            "object shaded. On room's first 100 frames the moving object is seen in frames 20-54 and\n"
                            "the window in 55-82; the sensor sequence makes the demo about 1.4 times as long as with\n"
                            "two sequences.");
                        auto a = std::make_shared<DemoArgs>();
                        sub->add_option("--out", a->out,
                                        "output folder: new, empty, or an earlier demo's (its data cache is reused)")
                            ->capture_default_str();
                        sub->add_flag("--overwrite", a->overwrite,
                                      "empty --out first when it holds an earlier demo (never a folder that holds "
                                      "none of report.md, report.html, data/, runs/, eval.log)");
                        sub->add_option("--preset", a->preset, "fast|paper")->capture_default_str();
                        sub->add_option("--scene", a->scene, "synthetic scene (unislam synth --list)")->capture_default_str();
                        sub->add_option("--frames", a->frames, "frames per sequence (>= 2)")->capture_default_str();
                        sub->add_option("--size", a->size, "image size WxH (both >= 32)")->capture_default_str();
                        sub->add_option("--seed", a->seed, "seed for data, SLAM and evaluation")->capture_default_str();
                        sub->add_option("--render-every", a->render_every, "render every k-th frame for PSNR/SSIM (>= 1)")
                            ->capture_default_str();
                        sub->add_option("--depth-views", a->depth_views, "virtual views for Depth L1 (negative: the protocol's count)")->capture_default_str();
                        sub->add_flag("--no-unseen", a->no_unseen,
                                      "Depth L1 views may see what no frame saw (as eval depth-l1 --no-unseen); "
                                      "needed for very short sequences, where no view avoids the unseen points");
                        sub->add_flag("--json", a->json,
                                      "print one JSON object to stdout: the report files and per sequence its "
                                      "data, run folder, metrics files and headline numbers (also when a step "
                                      "failed, listed in \"failed\"; exit 1 then)");
                        sub->add_option("--set", a->sets, "override a SLAM config key (key=value)")->take_all();
                        return [a]() { return demo_command(*a); };
                      },
                      10});

}  // namespace
}  // namespace unislam::app
