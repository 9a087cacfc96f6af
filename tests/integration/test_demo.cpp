// `unislam demo` end to end on tiny data: its cached data is keyed by the options that shape it
// (another --frames makes another dataset; the same options reuse it), each demo reruns the SLAM
// into its run folders, and a step that fails (here the mesh evaluation, with mesh.write=false)
// still leaves the report and makes the demo exit 1, listing the failed steps. The third
// sequence, the sensor variant, has its pictures at the rendered frame with the largest share of
// dark, glossy, backdrop and mover pixels (recomputed here from its synth.json), the caption
// gives that frame's masked fraction as its stats.json records it, and the masked-fraction plot
// has one point per tracked frame and a band per run of frames that see the window, glass or the
// moving object. `demo --json` prints the result whose fields are the files written, and the
// sensor sequence's masked fraction is above 0.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>

#include "tests/support/run_tool.h"

#ifndef UNISLAM_BIN
#error "UNISLAM_BIN must name the unislam executable"
#endif

namespace unislam {
namespace {
namespace fs = std::filesystem;
using test::Contains;
using test::read_text_file;
using test::run_unislam;
using test::TempDir;
using test::ToolRun;

const std::string kDemoSizes =
    " --size 64x48 --depth-views 4 --set mesh.voxel_m=0.05 --set system.threads=2 "
    "--set field.log2_table_geometry=12 --set field.log2_table_appearance=12 ";
const std::string kDemo = kDemoSizes + "--render-every 4 ";

size_t lines(const std::string& path) {
  const std::string t = read_text_file(path);
  return static_cast<size_t>(std::count(t.begin(), t.end(), '\n'));
}

TEST(Demo, DataIsKeyedByItsOptionsAndAFailedStepExitsOne) {
  TempDir dir;
  const std::string out = dir.file("demo");
  const ToolRun first = run_unislam("demo --json --out " + out + " --frames 8" + kDemo);
  ASSERT_EQ(first.rc, 0) << first.err;
  // --json: one object on stdout (the log on stderr), whose fields are the files the demo wrote.
  const auto result = nlohmann::json::parse(first.out);
  EXPECT_EQ(result.at("report_md"), out + "/report.md");
  EXPECT_TRUE(fs::exists(result.at("report_html").get<std::string>()));
  EXPECT_TRUE(result.at("failed").empty());
  ASSERT_EQ(result.at("runs").size(), 3u);
  for (const auto& run : result.at("runs")) {
    const std::string dir = run.at("run_dir");
    EXPECT_EQ(dir, out + "/runs/" + run.at("name").get<std::string>());
    const auto traj = nlohmann::json::parse(read_text_file(run.at("metrics").at("traj").get<std::string>()));
    EXPECT_EQ(run.at("ate_rmse_m"), traj.at("result").at("ate_m").at("rmse")) << dir;
    const auto mesh = nlohmann::json::parse(read_text_file(run.at("metrics").at("mesh").get<std::string>()));
    EXPECT_EQ(run.at("accuracy_m"), mesh.at("result").at("sample_to_sample").at("accuracy_m")) << dir;
    EXPECT_TRUE(fs::exists(run.at("metrics").at("render").get<std::string>())) << dir;
    // The mean masked fraction is stats.json's over the tracked frames.
    const auto stats = nlohmann::json::parse(read_text_file(dir + "/stats.json"));
    double sum = 0;
    int tracked = 0;
    for (const auto& f : stats.at("frames"))
      if (f.contains("tracking")) {
        sum += f.at("tracking").at("masked_fraction").get<double>();
        ++tracked;
      }
    EXPECT_EQ(run.at("tracked_frames"), tracked) << dir;
    EXPECT_DOUBLE_EQ(run.at("mean_masked_fraction").get<double>(), sum / tracked) << dir;
  }
  // The sensor sequence's dark, glossy and far parts and its mover make the mask take rays out.
  EXPECT_EQ(result.at("runs").at(2).at("name"), "room-sensor");
  EXPECT_GT(result.at("runs").at(2).at("mean_masked_fraction").get<double>(), 0.0);
  const std::string clean8 = out + "/data/room-clean-64x48-8f-seed0";
  EXPECT_EQ(lines(clean8 + "/traj.txt"), 8u);
  EXPECT_TRUE(fs::exists(out + "/data/room-degraded-64x48-8f-seed0/synth.json"));
  EXPECT_EQ(nlohmann::json::parse(read_text_file(out + "/data/room-sensor-64x48-8f-seed0/synth.json")).at("variant"),
            "sensor");
  EXPECT_EQ(read_text_file(out + "/eval.log"), "");
  EXPECT_TRUE(fs::exists(out + "/runs/room-clean/metrics/mesh.json"));
  // Depth L1's views avoided the points no frame saw (the sequence's unseen.ply), and say so.
  EXPECT_TRUE(fs::exists(clean8 + "/unseen.ply"));
  const auto depth = nlohmann::json::parse(read_text_file(out + "/runs/room-clean/metrics/depth_l1.json"));
  EXPECT_TRUE(depth.at("unseen_points").at("used").get<bool>());
  EXPECT_EQ(depth.at("unseen_points").at("path"), clean8 + "/unseen.ply");
  EXPECT_TRUE(Contains(read_text_file(out + "/report.md"), "views redrawn while they see an unseen point"));

  // Another frame count: another dataset beside the first, and runs over its 9 frames.
  const ToolRun second = run_unislam("demo --json --out " + out + " --frames 9" + kDemo + "--set mesh.write=false");
  EXPECT_EQ(second.rc, 1);
  EXPECT_EQ(nlohmann::json::parse(second.out).at("failed").size(), 3u);  // the result, with what failed
  const std::string clean9 = out + "/data/room-clean-64x48-9f-seed0";
  EXPECT_TRUE(Contains(second.err, "demo: synthesising room-clean (64x48, 9 frames)"));
  EXPECT_EQ(nlohmann::json::parse(read_text_file(clean9 + "/synth.json")).at("frames"), 9);
  EXPECT_EQ(lines(clean9 + "/traj.txt"), 9u);
  EXPECT_EQ(lines(clean8 + "/traj.txt"), 8u);
  EXPECT_EQ(lines(out + "/runs/room-clean/traj.txt"), 9u);
  // The mesh steps failed: listed, logged, the report written all the same; no stale mesh or
  // mesh metrics of the first demo are left in the rerun folders.
  EXPECT_TRUE(Contains(second.err, "unislam: error: 3 step(s) of the demo failed (details in " + out +
                                       "/eval.log):\n  eval mesh of " + out +
                                       "/runs/room-clean: no mesh.ply (the reconstructed mesh is empty)\n  eval mesh of " +
                                       out + "/runs/room-degraded: no mesh.ply (the reconstructed mesh is empty)\n  eval mesh of " +
                                       out + "/runs/room-sensor: no mesh.ply (the reconstructed mesh is empty)\n"));
  EXPECT_TRUE(Contains(read_text_file(out + "/eval.log"), "unislam: error: eval mesh of " + out + "/runs/room-clean"));
  EXPECT_TRUE(fs::exists(out + "/report.md"));
  EXPECT_FALSE(fs::exists(out + "/runs/room-clean/mesh.ply"));
  EXPECT_FALSE(fs::exists(out + "/runs/room-clean/metrics/mesh.json"));

  // The first options again: the cached data is reused, not made again.
  const ToolRun third = run_unislam("demo --out " + out + " --frames 8" + kDemo + "--set mesh.write=false");
  EXPECT_EQ(third.rc, 1);
  EXPECT_TRUE(Contains(third.err, "demo: reusing " + clean8));
  EXPECT_FALSE(Contains(third.err, "demo: synthesising"));
  EXPECT_EQ(lines(out + "/runs/room-clean/traj.txt"), 8u);
}

// The text of `md` from the line "### name" up to the next heading of that level or above.
std::string md_section(const std::string& md, const std::string& name) {
  const size_t b = md.find("### " + name + "\n");
  if (b == std::string::npos) return "";
  const size_t e = md.find("\n## ", b);
  const size_t f = md.find("\n### ", b + 1);
  return md.substr(b, std::min(e, f) - b);
}

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t i = 0; (i = s.find(what, i)) != std::string::npos; i += what.size()) ++n;
  return n;
}

TEST(Demo, SensorSequencePicturesAreAtTheFrameTheMasksAreFor) {
  TempDir dir;
  const std::string out = dir.file("demo");
  // Frames 0, 3 and 6 rendered: in room's first 8 frames the moving object is seen in frames
  // 2-4, so the choice is neither the first nor the last rendered frame.
  const int frames = 8, every = 3;
  const ToolRun r = run_unislam("demo --out " + out + " --frames " + std::to_string(frames) + " --render-every " +
                                std::to_string(every) + kDemoSizes);
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string md = read_text_file(out + "/report.md");
  // The third sequence is in the tables and has its pictures.
  EXPECT_TRUE(Contains(md, "| | room-clean ↓ | room-degraded ↓ | room-sensor ↓ | Avg. ↓ |"));
  const std::string section = md_section(md, "room-sensor");
  ASSERT_FALSE(section.empty()) << md;

  // The picture frame, recomputed from synth.json: the largest total share among the rendered
  // frames, ties to the later one.
  const nlohmann::json synth =
      nlohmann::json::parse(read_text_file(out + "/data/room-sensor-64x48-8f-seed0/synth.json"));
  const nlohmann::json& surfaces = synth.at("sensor").at("frame_surfaces");
  auto share = [&](int k) {
    double t = 0;
    for (const char* n : {"dark", "glossy", "backdrop", "mover"}) t += surfaces.at(n).at(k).get<double>();
    return t;
  };
  int expected = 0;
  for (int k = 0; k < frames; k += every)
    if (share(k) >= share(expected) - 1e-9) expected = k;
  ASSERT_GT(share(expected), share(0) + 0.01) << "the test's data should have a frame that sees the mover";
  ASSERT_NE(expected, 6);
  char stem[32];
  std::snprintf(stem, sizeof(stem), "frame%06d", expected);
  const std::string frame = std::to_string(expected);
  EXPECT_TRUE(Contains(section, std::string(stem) + " (frame " + frame +
                                    ", of the rendered frames the one with the largest share ("))
      << section;
  // The picture is that frame's render beside its input, byte for byte.
  EXPECT_EQ(read_text_file(out + "/figures/room-sensor_render.png"),
            read_text_file(out + "/runs/room-sensor/renders/compare/" + stem + ".png"));

  // The caption's masked fraction (md and html) is stats.json's for that frame.
  const nlohmann::json stats = nlohmann::json::parse(read_text_file(out + "/runs/room-sensor/stats.json"));
  double recorded = -1;
  size_t tracked = 0;
  for (const auto& f : stats.at("frames")) {
    if (!f.contains("tracking")) continue;
    ++tracked;
    if (f.at("frame") == expected) recorded = f.at("tracking").at("masked_fraction").get<double>();
  }
  ASSERT_GE(recorded, 0) << "frame " << expected << " has no tracking record";
  // The mask took rays out of the sensor sequence's tracking: a masked fraction written as 0
  // would leave the caption and plot checks below agreeing with it.
  double masked = 0;
  for (const auto& f : stats.at("frames"))
    if (f.contains("tracking")) masked += f.at("tracking").at("masked_fraction").get<double>();
  EXPECT_GT(masked, 0.0) << "the sensor sequence's masked fraction is 0 on every frame";
  EXPECT_EQ(tracked, static_cast<size_t>(frames - 1));  // every frame but the first
  const std::regex caption("the tracking of frame " + frame + " masked ([0-9.e+-]+) % of its tracking rays");
  const std::string html = read_text_file(out + "/report.html");
  for (const std::string* text : {&section, &html}) {
    std::smatch m;
    ASSERT_TRUE(std::regex_search(*text, m, caption)) << *text;
    EXPECT_NEAR(std::stod(m[1]), 100 * recorded, 5e-4 * 100 * recorded + 1e-12);
  }
  EXPECT_TRUE(Contains(html, "Pixel uncertainty (1 - p)^2 at " + std::string(stem) + "_uncertainty"));

  // The masked-fraction plot: one point per tracked frame, a band per run of frames that see
  // the window, glossy parts or the mover (with one legend swatch per kind seen), in the md's
  // SVG file and on the page (one plot per sequence there).
  int bands = 0;
  for (const char* n : {"backdrop", "glossy", "mover"}) {
    int runs = 0;
    for (int k = 0; k < frames; ++k)
      if (surfaces.at(n).at(k).get<double>() > 0 && (k == 0 || surfaces.at(n).at(k - 1).get<double>() == 0)) ++runs;
    bands += runs + (runs > 0 ? 1 : 0);
  }
  EXPECT_GT(bands, 0);
  const std::string svg = read_text_file(out + "/figures/room-sensor_masked_fraction.svg");
  EXPECT_TRUE(Contains(section, "![masked fraction](figures/room-sensor_masked_fraction.svg)"));
  EXPECT_TRUE(Contains(svg, ">Tracking rays masked by the pixel uncertainty</text>"));
  EXPECT_EQ(count(svg, "r=\"2.00\""), tracked);
  EXPECT_EQ(count(svg, "fill-opacity=\"0.22\""), static_cast<size_t>(bands));
  EXPECT_EQ(count(read_text_file(out + "/figures/room-clean_masked_fraction.svg"), "fill-opacity=\"0.22\""), 0u);
  EXPECT_EQ(count(html, ">Tracking rays masked by the pixel uncertainty</text>"), 3u);
  // The page's plot of the sensor run (the third) is the same: as many points and bands.
  size_t title = 0;
  for (int i = 0; i < 3 && title != std::string::npos; ++i)
    title = html.find(">Tracking rays masked by the pixel uncertainty</text>", i == 0 ? 0 : title + 1);
  ASSERT_NE(title, std::string::npos);
  const size_t begin = html.rfind("<svg ", title), end = html.find("</svg>", title);
  const std::string page_svg = html.substr(begin, end - begin);
  EXPECT_EQ(count(page_svg, "r=\"2.00\""), tracked);
  EXPECT_EQ(count(page_svg, "fill-opacity=\"0.22\""), static_cast<size_t>(bands));
}

}  // namespace
}  // namespace unislam
