// report.html on small fake run directories: every table and each plot's <svg> is on the page,
// the pictures are written beside it and referenced relatively, the per-frame ATE is the
// trajectory evaluation's, data a run lacks is named in place of its plot, text is escaped, and
// `unislam report --formats html` writes the page (and rejects an unknown format by name).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/trajectory.h"
#include "eval/result_json.h"
#include "eval/traj_pipeline.h"
#include "reports/figures.h"
#include "reports/html_report.h"
#include "reports/run_report.h"
#include "reports/svg_plot.h"
#include "slam/system/run_stats.h"
#include "tests/support/run_tool.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {
namespace fs = std::filesystem;

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t i = 0; (i = s.find(what, i)) != std::string::npos; i += what.size()) ++n;
  return n;
}

class HtmlReport : public ::testing::Test {
 protected:
  // A run of `frames` frames: stats.json with per-frame uncertainty, times and BA events; with
  // `full`, also ground truth, the estimate, metrics/traj.json from the trajectory evaluation
  // and the renders (compare PNG, uncertainty EXRs).
  std::string make_run(const std::string& name, const std::string& label, bool full) {
    const std::string dir = root_ + "/" + name;
    RunStats stats;
    stats.label = label;
    stats.dataset.root = "/data/" + name;
    stats.summary.fps = 2.0;
    for (int i = 0; i < kFrames; ++i) {
      FrameStats f;
      f.frame = static_cast<uint64_t>(i);
      f.uncertainty = std::pow(10.0, -1.0 - i);
      if (i > 0) {
        f.tracking = TrackingStats{};
        f.tracking->iterations = 10;
        f.tracking->first_loss = 1.0;
        f.tracking->best_loss = 0.5;
        f.tracking->ms = 20.0 + i;
        f.tracking->rays = 100;
        f.tracking->masked_fraction = 0.01 * i;
      }
      if (full) f.field_beta = 10.0 - 0.5 * i;
      std::vector<MappingEvent> ev;
      MappingEvent e;
      e.ms = 30;
      e.type = i == 0 ? MappingEventType::kInit : i == 2 ? MappingEventType::kLocalBa
                                              : i == 3   ? MappingEventType::kLlco
                                                         : MappingEventType::kGlobalBa;
      if (i != 1) ev.push_back(e);
      f.events = ev;
      stats.frames.push_back(f);
    }
    EXPECT_TRUE(write_run_stats(dir + "/stats.json", stats).ok());
    if (!full) return dir;
    // Ground truth on a line along x, 0.1 m a frame; the estimate the same, rotated and shifted
    // (the alignment undoes it), with frame 3 off by 5 cm in y (its ATE, before alignment spreads it).
    Trajectory gt, est;
    const SE3d offset = se3_from_quat_trans(Quatd(Eigen::AngleAxisd(0.3, Vec3d::UnitZ())), Vec3d(1, 2, 0.5));
    for (int i = 0; i < kFrames; ++i) {
      const SE3d g = se3_from_quat_trans(Quatd::Identity(), Vec3d(0.1 * i, 0.02 * i * i, 0.01 * i));
      gt.world_from_cam.push_back(g);
      gt.timestamps.push_back(i);
      SE3d e = offset * g;
      if (i == 3) e = offset * se3_from_quat_trans(Quatd::Identity(), g.translation() + Vec3d(0, 0.05, 0));
      est.world_from_cam.push_back(e);
      est.timestamps.push_back(i);
    }
    EXPECT_TRUE(write_trajectory(dir + "/gt.txt", gt, TrajectoryFormat::kReplica).ok());
    EXPECT_TRUE(write_trajectory(dir + "/traj.txt", est, TrajectoryFormat::kReplica).ok());
    auto r = eval::evaluate_trajectory_files({dir + "/gt.txt", dir + "/traj.txt", "replica", "replica"},
                                             eval::TrajEvalProtocol{});
    EXPECT_TRUE(r.ok()) << r.status().message();
    ate_errors_ = r->evaluation.ate_errors_m;
    EXPECT_TRUE(eval::write_result_json(dir + "/metrics/traj.json", eval::to_json(*r)).ok());
    write_renders(dir, 4, 100);
    return dir;
  }
  // The renders of `frame` under the names the run writes (frameNNNNNN), the compare picture
  // filled with `grey`.
  static void write_renders(const std::string& dir, int frame, uint8_t grey) {
    char stem[32];
    std::snprintf(stem, sizeof(stem), "frame%06d", frame);
    ImageU8 cmp(8, 4, 3, grey);
    EXPECT_TRUE(ensure_dir(dir + "/renders/compare").ok());
    EXPECT_TRUE(write_rgb8(dir + "/renders/compare/" + stem + ".png", cmp).ok());
    EXPECT_TRUE(ensure_dir(dir + "/renders/exr").ok());
    ImageF unc(4, 4, 1), dstd(4, 4, 1);
    for (int p = 0; p < 16; ++p) {
      unc.data[p] = static_cast<float>(std::pow(10.0, -8.0 + p * 0.4));
      dstd.data[p] = 0.001f * static_cast<float>(p + 1);
    }
    EXPECT_TRUE(write_exr(dir + "/renders/exr/" + stem + "_uncertainty.exr", unc).ok());
    EXPECT_TRUE(write_exr(dir + "/renders/exr/" + stem + "_depth_std.exr", dstd).ok());
  }
  static constexpr int kFrames = 6;
  const test::TempDir tmp_;
  const std::string root_ = tmp_.path();
  std::vector<double> ate_errors_;
};

TEST_F(HtmlReport, HoldsEveryTableAndEachPlot) {
  std::vector<RunRecord> runs = {read_run_dir(make_run("full", "paper", true)).value(),
                                 read_run_dir(make_run("bare", "fast <b>", false)).value()};
  const auto tables = build_report_tables(runs);
  ASSERT_GE(tables.size(), 2u);
  const std::string out = root_ + "/out";
  HtmlReportOptions opt;
  opt.title = "test & report";
  ASSERT_TRUE(write_html_report(runs, tables, out, opt).ok());
  const std::string h = test::read_text_file(out + "/report.html");
  EXPECT_EQ(h.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(h.find("<title>test &amp; report</title>"), std::string::npos);
  for (const auto& t : tables) EXPECT_NE(h.find("<table id=\"table-" + t.id() + "\">"), std::string::npos) << t.id();
  // Full run: trajectory, ATE, uncertainty, speed, timing, masked fraction, the three tracking
  // diagnosis plots and the field's sharpness (its frames record field_beta), two map colour
  // bars; bare run: uncertainty, timing, masked fraction and the tracking diagnosis (it has
  // stats.json only, without field_beta).
  EXPECT_EQ(count(h, "<svg "), 12u + 6u);
  const std::set<std::string> in_both = {"Time per frame", "Image uncertainty and mapping events",
                                         "Tracking rays masked by the pixel uncertainty",
                                         "Pose moved by tracking and by ICP; median depth residual",
                                         "Tracking rays in unmapped space (accumulated weight &lt; 0.5)",
                                         "Tracking iterations per frame"};
  for (const char* title : {"Trajectory, top-down", "ATE over frames", "Image uncertainty and mapping events",
                            "Camera speed (ground truth)", "Time per frame",
                            "Tracking rays masked by the pixel uncertainty",
                            "Pose moved by tracking and by ICP; median depth residual",
                            "Tracking rays in unmapped space (accumulated weight &lt; 0.5)",
                            "Tracking iterations per frame", "The field&#39;s sharpness beta after each frame&#39;s mapping"}) {
    const std::string t = title;
    EXPECT_EQ(count(h, ">" + t), in_both.count(t) ? 2u : 1u) << title;
  }
  // Neither run's data is a sensor-variant sequence: no frames marked, said so; the picture is
  // the last rendered frame's, its caption with that frame's masked fraction (0.01 x 4).
  EXPECT_EQ(count(h, "No frames marked: the data records no frame surfaces"), 2u);
  EXPECT_NE(h.find("frame000004 (frame 4, the last rendered frame)"), std::string::npos);
  EXPECT_NE(h.find("the tracking of frame 4 masked 4 % of its tracking rays"), std::string::npos);
  for (const char* legend : {">local BA</text>", ">LLCO</text>", ">global BA</text>", ">tracking</text>",
                             ">mapping</text>", ">ground truth</text>"})
    EXPECT_NE(h.find(legend), std::string::npos) << legend;
  // Pictures beside the page, referenced relatively.
  for (const char* f : {"run1-full-paper_render.png", "run1-full-paper_uncertainty.png",
                        "run1-full-paper_depth_std.png"}) {
    EXPECT_TRUE(fs::exists(out + "/figures/" + f)) << f;
    EXPECT_NE(h.find(std::string("<img src=\"figures/") + f + "\""), std::string::npos) << f;
  }
  // The maps' log scales span their data's 1st-99th percentile: 1e-8 .. 1e-2 for the
  // uncertainty (16 values, 10^(-8 + 0.4 p)), 0.1 .. 1.6 cm for the depth.
  EXPECT_NE(h.find("(1e-08 to 0.01)"), std::string::npos);
  EXPECT_NE(h.find("(0.1 to 1.6 cm)"), std::string::npos);
  // The bare run says what it lacks, in place of each plot.
  EXPECT_NE(h.find("Not shown: trajectory and ATE plots: no " + root_ + "/bare/metrics/traj.json"),
            std::string::npos);
  EXPECT_NE(h.find("Not shown: camera speed: needs the ground truth of metrics/traj.json"), std::string::npos);
  EXPECT_NE(h.find("Not shown: rendered and input images: no PNG in " + root_ + "/bare/renders/compare"),
            std::string::npos);
  EXPECT_NE(h.find("Not shown: Pixel uncertainty (1 - p)^2: no *_uncertainty.exr in " + root_ + "/bare/renders/exr"),
            std::string::npos);
  // Two labels, but the bare run has no ATE: no Pareto study, said so.
  EXPECT_NE(h.find("Not shown: the runs do not form a Pareto study: "), std::string::npos);
  // The label is escaped wherever it appears.
  EXPECT_EQ(h.find("fast <b>"), std::string::npos);
  EXPECT_NE(h.find("fast &lt;b&gt;"), std::string::npos);
}

// A run on sensor-variant data (its stats.json's dataset root holds synth.json with frame
// surfaces): the pictures are the rendered frame with the largest total share (frame 2 of the
// rendered 0, 2, 4; frame 3 has more but was not rendered), the caption gives its masked
// fraction, and the masked-fraction plot shades the frames that see the window and the mover.
// A malformed synth.json is named, and the pictures fall back to the last rendered frame.
TEST_F(HtmlReport, SensorDataPicksThePictureFrameAndMarksTheFrames) {
  const std::string dir = make_run("sensor", "fast", true);
  write_renders(dir, 0, 10);
  write_renders(dir, 2, 50);
  const std::string data = root_ + "/data-sensor";
  auto stats = read_run_stats(dir + "/stats.json");
  ASSERT_TRUE(stats.ok());
  stats->dataset.root = data;
  ASSERT_TRUE(write_run_stats(dir + "/stats.json", *stats).ok());
  ASSERT_TRUE(ensure_dir(data).ok());
  ASSERT_TRUE(write_file_atomic(data + "/synth.json", R"({"variant": "sensor", "sensor": {"frame_surfaces": {
      "dark": [0.1, 0, 0.05, 0, 0.1, 0], "glossy": [0, 0, 0, 0, 0, 0],
      "backdrop": [0, 0.2, 0.2, 0, 0, 0], "mover": [0, 0, 0, 0.3, 0.05, 0.3]}}})")
                  .ok());
  std::vector<RunRecord> runs = {read_run_dir(dir).value()};
  runs[0].scene = "sensor";
  const std::string out = root_ + "/out";
  auto h = html_report(runs, build_report_tables(runs), out, {});
  ASSERT_TRUE(h.ok()) << h.status().message();
  auto picture = read_rgb8(out + "/figures/run1-sensor-fast_render.png");
  ASSERT_TRUE(picture.ok());
  EXPECT_EQ(picture->at(0, 0, 0), 50);  // frame 2's compare picture
  EXPECT_NE(h->find("frame000002 (frame 2, of the rendered frames the one with the largest share (25 %) of depth "
                    "pixels on dark, glossy, backdrop and moving surfaces"),
            std::string::npos);
  EXPECT_NE(h->find("Pixel uncertainty (1 - p)^2 at frame000002_uncertainty"), std::string::npos);
  EXPECT_NE(h->find("the tracking of frame 2 masked 2 % of its tracking rays (stats.json tracking.masked_fraction)"),
            std::string::npos);
  EXPECT_NE(h->find("Depth uncertainty at frame000002_depth_std"), std::string::npos);
  // Bands for frames 1-2 (window) and 3-5 (mover), each with its legend swatch.
  EXPECT_EQ(count(*h, "fill-opacity=\"0.22\""), 4u);
  EXPECT_NE(h->find(">sees the window</text>"), std::string::npos);
  EXPECT_NE(h->find(">sees the moving object</text>"), std::string::npos);
  EXPECT_NE(h->find("median 1.5 % (largest 2 %) over the 2 frames that see the window"), std::string::npos);

  ASSERT_TRUE(write_file_atomic(data + "/synth.json", R"({"sensor": {"frame_surfaces": {"dark": 1}}})").ok());
  auto bad = html_report(runs, build_report_tables(runs), out, {});
  ASSERT_TRUE(bad.ok());
  EXPECT_NE(bad->find("Not shown: frames seeing the window, glass or the moving object: " + data +
                      "/synth.json: key &#39;sensor.frame_surfaces.dark&#39;: expected an array of shares in [0, 1], "
                      "one per frame"),
            std::string::npos);
  EXPECT_NE(bad->find("frame000004 (frame 4, the last rendered frame)"), std::string::npos);
}

TEST_F(HtmlReport, PerFrameAteIsTheTrajectoryEvaluations) {
  std::vector<RunRecord> runs = {read_run_dir(make_run("full", "paper", true)).value()};
  const std::string out = root_ + "/out";
  auto h = html_report(runs, build_report_tables(runs), out, {});
  ASSERT_TRUE(h.ok()) << h.status().message();
  ASSERT_EQ(ate_errors_.size(), static_cast<size_t>(kFrames));
  // The largest error is frame 3's (the perturbed pose); the page names it and the RMSE as the
  // evaluation computed them.
  const auto worst = std::max_element(ate_errors_.begin(), ate_errors_.end());
  EXPECT_EQ(worst - ate_errors_.begin(), 3);
  EXPECT_GT(*worst, 0.02);
  double sq = 0;
  for (double e : ate_errors_) sq += e * e;
  const std::string expected = "(RMSE " + svg::tick_label(100 * std::sqrt(sq / kFrames)) + " cm, largest " +
                               svg::tick_label(100 * *worst) + " cm at frame 3)";
  EXPECT_NE(h->find(expected), std::string::npos) << expected;
  EXPECT_NE(h->find(">ATE [cm]</text>"), std::string::npos);
}

// A trajectory evaluated with `eval traj --t-offset` (TUM files, the estimate's clock 0.5 s late):
// the page's re-run evaluation applies the recorded offset, so its RMSE is the metrics file's.
TEST_F(HtmlReport, PerFrameAteAppliesTheRecordedTimeOffset) {
  const std::string dir = make_run("offset", "paper", true);
  Trajectory gt, est;
  for (int i = 0; i < kFrames; ++i) {
    const SE3d g = se3_from_quat_trans(Quatd::Identity(), Vec3d(0.1 * i, 0.02 * i * i, 0.01 * i));
    gt.world_from_cam.push_back(g);
    gt.timestamps.push_back(100.0 + i);
    est.world_from_cam.push_back(i == 2 ? se3_from_quat_trans(Quatd::Identity(), g.translation() + Vec3d(0.04, 0, 0)) : g);
    est.timestamps.push_back(100.5 + i);
  }
  gt.has_timestamps = est.has_timestamps = true;
  ASSERT_TRUE(write_trajectory(dir + "/gt.txt", gt, TrajectoryFormat::kTum).ok());
  ASSERT_TRUE(write_trajectory(dir + "/traj.txt", est, TrajectoryFormat::kTum).ok());
  eval::TrajEvalProtocol protocol;
  protocol.options.association.est_time_offset_s = -0.5;
  auto r = eval::evaluate_trajectory_files({dir + "/gt.txt", dir + "/traj.txt", "tum", "tum"}, protocol);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->evaluation.association.pairs.size(), static_cast<size_t>(kFrames));
  ASSERT_TRUE(eval::write_result_json(dir + "/metrics/traj.json", eval::to_json(*r)).ok());
  std::vector<RunRecord> runs = {read_run_dir(dir).value()};
  auto h = html_report(runs, build_report_tables(runs), root_ + "/out-offset", {});
  ASSERT_TRUE(h.ok()) << h.status().message();
  const auto& errs = r->evaluation.ate_errors_m;
  const auto worst = std::max_element(errs.begin(), errs.end());
  EXPECT_EQ(worst - errs.begin(), 2);
  const std::string expected = "(RMSE " + svg::tick_label(100 * r->evaluation.ate_m.rmse) + " cm, largest " +
                               svg::tick_label(100 * *worst) + " cm at frame 2)";
  EXPECT_NE(h->find(expected), std::string::npos) << expected;
}

TEST_F(HtmlReport, AnUnusableTrajectoryFileIsNamedInPlaceOfThePlot) {
  const std::string dir = make_run("full", "paper", true);
  // metrics/traj.json as an older tool wrote it: the result only, no inputs or options.
  ASSERT_TRUE(write_file_atomic(dir + "/metrics/traj.json", R"({"result": {"ate_m": {"rmse": 0.01}}})").ok());
  std::vector<RunRecord> runs = {read_run_dir(dir).value()};
  auto h = html_report(runs, build_report_tables(runs), root_ + "/out", {});
  ASSERT_TRUE(h.ok());
  EXPECT_NE(h->find("Not shown: trajectory and ATE plots: " + dir +
                    "/metrics/traj.json: expected inputs (gt, est) and options of `unislam eval traj --json`"),
            std::string::npos);
  // The ground-truth file gone: the evaluation's own error, naming it.
  make_run("full", "paper", true);
  fs::remove(dir + "/gt.txt");
  auto h2 = html_report(runs, build_report_tables(runs), root_ + "/out", {});
  ASSERT_TRUE(h2.ok());
  EXPECT_NE(h2->find("Not shown: trajectory and ATE plots: "), std::string::npos);
  EXPECT_NE(h2->find(dir + "/gt.txt"), std::string::npos);
  // The other plots are still drawn.
  EXPECT_NE(h2->find(">Time per frame</text>"), std::string::npos);
}

TEST_F(HtmlReport, RunsOfSeveralLabelsGetTheParetoFront) {
  // Same data, two labels: equal points do not dominate each other, so both are on the front.
  std::vector<RunRecord> runs = {read_run_dir(make_run("a", "paper", true)).value(),
                                 read_run_dir(make_run("b", "fast", true)).value()};
  for (auto& r : runs) r.scene = "room";  // one scene, as the demo names its runs
  auto h = html_report(runs, build_report_tables(runs), root_ + "/out", {});
  ASSERT_TRUE(h.ok());
  const size_t pareto = h->find("<section id=\"pareto\">");
  ASSERT_NE(pareto, std::string::npos);
  const std::string section = h->substr(pareto);
  EXPECT_EQ(count(section, "<svg "), 1u);
  EXPECT_NE(section.find(">ATE against FPS (conservative over scenes)</text>"), std::string::npos);
  EXPECT_EQ(count(section, "(on the front)"), 2u);
  EXPECT_NE(section.find("<li>paper: 2 FPS, "), std::string::npos);
  // One section per run, each with its own pictures.
  EXPECT_TRUE(fs::exists(root_ + "/out/figures/run1-room-paper_render.png"));
  EXPECT_TRUE(fs::exists(root_ + "/out/figures/run2-room-fast_render.png"));
}

TEST(ColorizeLog, RangeIsTheDataPercentilesAndZerosAreCounted) {
  // 200 pixels: 100 zeros, then 10^-10 .. 10^-1 ten times each (sorted logs: 10 of each decade).
  ImageF m(20, 10, 1);
  for (int p = 100; p < 200; ++p) m.data[p] = static_cast<float>(std::pow(10.0, -10 + (p - 100) / 10));
  auto c = colorize_log(m);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->not_positive, 100u);
  // 1st percentile of the 100 positive values is element 1 (1e-10), the 99th element 98 (0.1).
  EXPECT_NEAR(std::log10(c->lo), -10, 1e-5);
  EXPECT_NEAR(std::log10(c->hi), -1, 1e-5);
  // Zeros take the low end, the largest value the high end of the jet map.
  const svg::Rgb low = svg::jet(0), high = svg::jet(1);
  EXPECT_EQ(c->image.at(0, 0, 0), low.r);
  EXPECT_EQ(c->image.at(0, 0, 2), low.b);
  EXPECT_EQ(c->image.at(19, 9, 0), high.r);
  EXPECT_EQ(c->image.at(19, 9, 2), high.b);
  ImageF zeros(4, 4, 1);
  auto none = colorize_log(zeros);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().message(), "no positive finite value in the map");
}

TEST_F(HtmlReport, ReportCommandWritesThePage) {
  const std::string run = make_run("full", "paper", true);
  const std::string out = root_ + "/out";
  const auto r = test::run_unislam("report " + run + " --out " + out + " --formats md,html");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(fs::exists(out + "/tables.md"));
  EXPECT_FALSE(fs::exists(out + "/tables.csv"));
  EXPECT_TRUE(fs::exists(out + "/report.html"));
  EXPECT_NE(r.out.find("(with report.html)"), std::string::npos);
  const auto bad = test::run_unislam("report " + run + " --out " + out + " --formats md,pdf");
  EXPECT_EQ(bad.rc, 2);  // a usage error: a bad option value
  EXPECT_NE(bad.err.find("--formats: unknown report format 'pdf' (expected md, tex, csv, json or html)"),
            std::string::npos)
      << bad.err;
  // The folder holds a report now: a second one is refused (its files untouched) unless
  // --overwrite, which leaves only the new report's files.
  const auto again = test::run_unislam("report " + run + " --out " + out + " --formats csv");
  EXPECT_EQ(again.rc, 1);
  EXPECT_EQ(again.err, "unislam: error: " + out + ": the folder already holds a report (tables.md, tables.tex, "
                       "tables.csv, tables.json, report.html, pareto.md, pareto.csv, pareto.png): pass --overwrite "
                       "to replace it, or choose another --out\n");
  EXPECT_TRUE(fs::exists(out + "/report.html"));
  EXPECT_FALSE(fs::exists(out + "/tables.csv"));
  const auto replaced = test::run_unislam("report " + run + " --out " + out + " --formats csv --overwrite");
  ASSERT_EQ(replaced.rc, 0) << replaced.err;
  EXPECT_TRUE(fs::exists(out + "/tables.csv"));
  EXPECT_FALSE(fs::exists(out + "/tables.md"));
  EXPECT_FALSE(fs::exists(out + "/report.html"));
  // A folder holding anything else is refused, --overwrite or not.
  const std::string other = root_ + "/other";
  fs::create_directories(other);
  std::ofstream(other + "/notes.txt") << "mine";
  for (const char* flag : {"", " --overwrite"}) {
    const auto foreign = test::run_unislam("report " + run + " --out " + other + flag);
    EXPECT_EQ(foreign.rc, 1) << flag;
    EXPECT_TRUE(test::Contains(foreign.err, "unislam: error: " + other + ": the folder is not empty and holds no "
                                            "report (no tables.md, "))
        << foreign.err;
    EXPECT_FALSE(fs::exists(other + "/tables.md")) << flag;
    EXPECT_TRUE(fs::exists(other + "/notes.txt")) << flag;
  }
}

}  // namespace
}  // namespace unislam
