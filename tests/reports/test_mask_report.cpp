// reports/mask_report.h: synth.json's frame surfaces read (and each malformed form named), the
// rendered frames of a run folder, the picture frame (largest total share, ties to the later
// frame, the last without surfaces), frame intervals, the masked fraction's caption, groups and
// plot (one point per tracked frame, a band per run of frames seeing the window, glass or mover).
#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <string>
#include <vector>

#include "core/fileutil.h"
#include "reports/mask_report.h"
#include "reports/svg_plot.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t i = 0; (i = s.find(what, i)) != std::string::npos; i += what.size()) ++n;
  return n;
}

// synth.json with frame_surfaces over 4 frames (as `unislam synth --variant sensor` writes it).
const char* kSensorJson = R"({"variant": "sensor", "sensor": {"frame_surfaces": {
  "dark": [0.05, 0.04, 0.03, 0.0], "glossy": [0.0, 0.02, 0.0, 0.0],
  "backdrop": [0.0, 0.1, 0.0, 0.2], "mover": [0.0, 0.0, 0.2, 0.0]}}})";

TEST(MaskReport, ReadsTheFrameSurfaces) {
  test::TempDir dir;
  const std::string path = dir.file("synth.json");
  ASSERT_TRUE(write_file_atomic(path, kSensorJson).ok());
  auto s = read_frame_surfaces(path);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_TRUE(s->has_value());
  const FrameSurfaces& f = **s;
  EXPECT_EQ(f.frames(), 4u);
  EXPECT_EQ(f.backdrop, (std::vector<double>{0.0, 0.1, 0.0, 0.2}));
  EXPECT_EQ(f.glossy, (std::vector<double>{0.0, 0.02, 0.0, 0.0}));
  EXPECT_DOUBLE_EQ(f.total(1), 0.04 + 0.02 + 0.1);
  EXPECT_DOUBLE_EQ(f.total(2), 0.03 + 0.2);
  EXPECT_EQ(f.total(9), 0.0);
  // No file, or data of another variant: nothing to read, no error.
  auto none = read_frame_surfaces(dir.file("absent.json"));
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  ASSERT_TRUE(write_file_atomic(dir.file("clean.json"), R"({"variant": "clean", "frames": 4})").ok());
  auto clean = read_frame_surfaces(dir.file("clean.json"));
  ASSERT_TRUE(clean.ok());
  EXPECT_FALSE(clean->has_value());
}

TEST(MaskReport, MalformedFrameSurfacesAreNamed) {
  test::TempDir dir;
  const std::string path = dir.file("synth.json");
  const auto error = [&](const std::string& text) {
    EXPECT_TRUE(write_file_atomic(path, text).ok());
    auto s = read_frame_surfaces(path);
    EXPECT_FALSE(s.ok());
    return s.ok() ? std::string() : s.status().message();
  };
  EXPECT_EQ(error("{\"sensor\": ").rfind(path + ": not JSON: ", 0), 0u);
  EXPECT_EQ(error(R"({"sensor": {"frame_surfaces": [1]}})"),
            path + ": key 'sensor.frame_surfaces': expected an object of per-frame share arrays");
  EXPECT_EQ(error(R"({"sensor": {"frame_surfaces": {"dark": [0], "glossy": [0], "backdrop": [0]}}})"),
            path + ": key 'sensor.frame_surfaces.mover': expected an array of shares in [0, 1], one per frame");
  EXPECT_EQ(error(R"({"sensor": {"frame_surfaces": {"dark": [0, 1.5], "glossy": [0], "backdrop": [0], "mover": [0]}}})"),
            path + ": key 'sensor.frame_surfaces.dark[1]': expected a share in [0, 1], got 1.5");
  EXPECT_EQ(error(R"({"sensor": {"frame_surfaces": {"dark": [0], "glossy": ["x"], "backdrop": [0], "mover": [0]}}})"),
            path + ": key 'sensor.frame_surfaces.glossy[0]': expected a share in [0, 1], got \"x\"");
  EXPECT_EQ(error(R"({"sensor": {"frame_surfaces": {"dark": [0, 0], "glossy": [0], "backdrop": [0], "mover": [0]}}})"),
            path + ": key 'sensor.frame_surfaces': the arrays differ in length (dark 2, glossy 1, backdrop 1, mover 1), "
                   "expected one share per frame in each");
}

TEST(MaskReport, RenderedFramesAreTheUncertaintyMapsOfTheRun) {
  test::TempDir dir;
  const std::string exr = dir.path() + "/renders/exr";
  ASSERT_TRUE(ensure_dir(exr).ok());
  for (const char* n : {"frame000010_uncertainty.exr", "frame000000_uncertainty.exr", "frame000010_depth_std.exr",
                        "frame000020_rgb.exr", "frame00003x_uncertainty.exr", "other_uncertainty.exr",
                        "frame00004_uncertainty.exr", "frame1234567_uncertainty.exr"})
    ASSERT_TRUE(write_file_atomic(exr + "/" + n, "x").ok());
  EXPECT_EQ(rendered_frames(dir.path()), (std::vector<int>{0, 10, 1234567}));
  EXPECT_EQ(render_stem(7), "frame000007");
  EXPECT_EQ(render_stem(1234567), "frame1234567");
  EXPECT_TRUE(rendered_frames(dir.file("none")).empty());
}

TEST(MaskReport, PictureFrameHasTheLargestShareTiesToTheLater) {
  FrameSurfaces s;
  s.dark = {0.3, 0.0, 0.1, 0.0, 0.0};
  s.glossy = {0.0, 0.0, 0.0, 0.0, 0.0};
  s.backdrop = {0.0, 0.0, 0.2, 0.0, 0.3};
  s.mover = {0.0, 0.5, 0.0, 0.0, 0.0};
  EXPECT_EQ(picture_frame({0, 2, 4}, &s), 4);  // 0.3, 0.1 + 0.2, 0.3: a tie (up to rounding), the later frame
  EXPECT_EQ(picture_frame({0, 1, 2, 3}, &s), 1);
  EXPECT_EQ(picture_frame({0, 3}, &s), 0);
  EXPECT_EQ(picture_frame({3, 9}, &s), 9);  // past the surfaces: 0 each, the later
  EXPECT_EQ(picture_frame({0, 1, 2}, nullptr), 2);
  EXPECT_FALSE(picture_frame({}, &s).has_value());
}

TEST(MaskReport, FrameIntervalsCoverRunsOfFrames) {
  using I = std::vector<std::pair<double, double>>;
  EXPECT_EQ(frame_intervals({1, 2, 3, 7, 9, 10}), (I{{0.5, 3.5}, {6.5, 7.5}, {8.5, 10.5}}));
  EXPECT_EQ(frame_intervals({}), I{});
}

// stats.json frames 0..4: frame 0 untracked, then masked fractions 0.1, 0.02, 0.3, 0.04.
RunStats four_tracked_frames() {
  RunStats st;
  const double masked[] = {0, 0.1, 0.02, 0.3, 0.04};
  for (int i = 0; i < 5; ++i) {
    FrameStats f;
    f.frame = static_cast<uint64_t>(i);
    if (i > 0) {
      f.tracking = TrackingStats{};
      f.tracking->masked_fraction = masked[i];
    }
    st.frames.push_back(f);
  }
  return st;
}

TEST(MaskReport, CaptionGivesTheFramesMaskedFraction) {
  const RunStats st = four_tracked_frames();
  EXPECT_EQ(masked_fraction_at(st, 3), 0.3);
  EXPECT_FALSE(masked_fraction_at(st, 0).has_value());
  EXPECT_FALSE(masked_fraction_at(st, 7).has_value());
  EXPECT_EQ(masked_fraction_caption(st, 4),
            "the tracking of frame 4 masked 4 % of its tracking rays (stats.json tracking.masked_fraction)");
  EXPECT_EQ(masked_fraction_caption(st, 0),
            "frame 0 has no tracking record in stats.json (the first frame is not tracked), so no masked fraction");
  FrameSurfaces s;
  s.dark = {0, 0, 0, 0.1, 0};
  s.glossy = {0, 0, 0, 0.025, 0};
  s.backdrop = s.mover = {0, 0, 0, 0, 0};
  EXPECT_EQ(picture_frame_reason(3, &s),
            "frame 3, of the rendered frames the one with the largest share (12.5 %) of depth pixels on dark, glossy, "
            "backdrop and moving surfaces (synth.json sensor.frame_surfaces)");
  EXPECT_EQ(picture_frame_reason(3, nullptr), "frame 3, the last rendered frame");
}

TEST(MaskReport, GroupsTakeTheFramesThatSeeEachSurface) {
  const RunStats st = four_tracked_frames();
  FrameSurfaces s;
  s.dark = {0.1, 0.1, 0.1, 0.1, 0.1};  // dark parts alone mark no frame
  s.glossy = {0, 0, 0, 0, 0};
  s.backdrop = {0, 0.2, 0, 0.1, 0};
  s.mover = {0, 0, 0, 0.1, 0.2};
  const std::vector<MaskedGroup> g = masked_fraction_groups(st, &s);
  ASSERT_EQ(g.size(), 5u);
  EXPECT_EQ(g[0].frames_that, "are tracked");
  EXPECT_EQ(g[0].frames, 4u);
  EXPECT_DOUBLE_EQ(g[0].median, (0.04 + 0.1) / 2);
  EXPECT_DOUBLE_EQ(g[0].max, 0.3);
  EXPECT_EQ(g[1].frames_that, "see the window");
  EXPECT_EQ(g[1].frames, 2u);  // frames 1 and 3
  EXPECT_DOUBLE_EQ(g[1].median, 0.2);
  EXPECT_EQ(g[2].frames, 0u);  // glossy
  EXPECT_EQ(g[3].frames, 2u);  // mover: frames 3 and 4
  EXPECT_DOUBLE_EQ(g[3].median, (0.3 + 0.04) / 2);
  EXPECT_EQ(g[4].frames_that, "see none of these");
  EXPECT_EQ(g[4].frames, 1u);  // frame 2
  EXPECT_DOUBLE_EQ(g[4].max, 0.02);
  EXPECT_EQ(masked_groups_sentence({g[1], g[2]}),
            "median 20 % (largest 30 %) over the 2 frames that see the window; none of the tracked frames see "
            "glossy/glass parts");
  EXPECT_EQ(masked_fraction_groups(st, nullptr).size(), 1u);
}

// One point per tracked frame at its masked fraction; a band per run of frames that see the
// window (frames 1-2) and the mover (frame 4); no glossy band.
TEST(MaskReport, PlotHasOnePointPerTrackedFrameAndBandsWhereSurfacesAreSeen) {
  const RunStats st = four_tracked_frames();
  FrameSurfaces s;
  s.dark = s.glossy = {0, 0, 0, 0, 0};
  s.backdrop = {0, 0.2, 0.1, 0, 0};
  s.mover = {0, 0, 0, 0, 0.2};
  const std::string svg = masked_fraction_plot(st, &s);
  EXPECT_NE(svg.find(">Tracking rays masked by the pixel uncertainty</text>"), std::string::npos);
  const std::regex circle(R"re(<circle cx="([0-9.]+)" cy="([0-9.]+)" r="2.00")re");
  std::vector<double> cy;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), circle); it != std::sregex_iterator(); ++it)
    cy.push_back(std::stod((*it)[2]));
  ASSERT_EQ(cy.size(), 4u) << svg;
  // Frame 3's 30 % is the highest point (smallest y), frame 2's 2 % the lowest.
  EXPECT_LT(cy[2], cy[0]);
  EXPECT_GT(cy[1], cy[3]);
  EXPECT_EQ(count(svg, "fill-opacity=\"0.22\""), 2u + 2u);  // two bands and their legend swatches
  EXPECT_NE(svg.find(">sees the window</text>"), std::string::npos);
  EXPECT_NE(svg.find(">sees the moving object</text>"), std::string::npos);
  EXPECT_EQ(svg.find(">sees glossy/glass parts</text>"), std::string::npos);  // no frame: no legend entry
  // Without surfaces: the same points, no bands.
  const std::string plain = masked_fraction_plot(st, nullptr);
  EXPECT_EQ(count(plain, "r=\"2.00\""), 4u);
  EXPECT_EQ(count(plain, "fill-opacity=\"0.22\""), 0u);
}

}  // namespace
}  // namespace unislam
