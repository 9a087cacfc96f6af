// The SVG plotting module of report.html: well-formed output (tags balanced, attributes quoted,
// text escaped), the data -> pixel mapping on analytic cases (a unit diagonal spans the plot
// area's corners, a log axis puts 1e-2 midway between 1e-3 and 1e-1, equal aspect keeps metres
// square, stacked areas add up), ticks, and colours matching colorize().
#include <gtest/gtest.h>

#include <cmath>
#include <regex>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "reports/svg_plot.h"

namespace unislam {
namespace {

// Tags balance (every <name ...> closed by </name> or self-closed, in nesting order) and every
// attribute value is quoted; returns "" or what is wrong. Enough XML for our own output.
std::string xml_problem(const std::string& s) {
  std::vector<std::string> open;
  size_t i = 0;
  while ((i = s.find('<', i)) != std::string::npos) {
    const size_t end = s.find('>', i);
    if (end == std::string::npos) return "unterminated tag at " + std::to_string(i);
    const std::string tag = s.substr(i + 1, end - i - 1);
    i = end + 1;
    if (tag.empty()) return "empty tag";
    if (tag[0] == '/') {
      if (open.empty() || open.back() != tag.substr(1)) return "unbalanced </" + tag.substr(1) + ">";
      open.pop_back();
      continue;
    }
    const bool self_closed = tag.back() == '/';
    const std::string name = tag.substr(0, tag.find_first_of(" /"));
    // Attributes: name="value" pairs only.
    const std::string attrs = tag.substr(name.size(), tag.size() - name.size() - (self_closed ? 1 : 0));
    static const std::regex attr_list(R"((\s+[A-Za-z_:][-A-Za-z0-9_:.]*="[^"<>]*")*\s*)");
    if (!std::regex_match(attrs, attr_list)) return "bad attributes in <" + tag + ">";
    if (!self_closed) open.push_back(name);
  }
  if (!open.empty()) return "unclosed <" + open.back() + ">";
  return "";
}

std::string fmt2(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.2f", v);
  return b;
}

TEST(SvgPlot, UnitDiagonalMapsToThePlotAreaCorners) {
  svg::Plot p(400, 300);
  p.set_x_range(0, 1);
  p.set_y_range(0, 1);
  p.add_line({0, 1}, {0, 1}, {255, 0, 0}, "diagonal");
  const svg::Area a = p.area();
  // The area lies inside the picture, and y grows downwards.
  EXPECT_GT(a.left, 0);
  EXPECT_LT(a.right, 400);
  EXPECT_GT(a.top, 0);
  EXPECT_LT(a.bottom, 300);
  EXPECT_DOUBLE_EQ(p.px_x(0), a.left);
  EXPECT_DOUBLE_EQ(p.px_x(1), a.right);
  EXPECT_DOUBLE_EQ(p.px_y(0), a.bottom);
  EXPECT_DOUBLE_EQ(p.px_y(1), a.top);
  EXPECT_DOUBLE_EQ(p.px_x(0.25), a.left + 0.25 * (a.right - a.left));
  const std::string s = p.svg();
  EXPECT_EQ(xml_problem(s), "");
  // Data (0,0) at the bottom-left corner, (1,1) at the top-right one.
  const std::string points = fmt2(a.left) + "," + fmt2(a.bottom) + " " + fmt2(a.right) + "," + fmt2(a.top);
  EXPECT_NE(s.find("<polyline points=\"" + points + "\""), std::string::npos) << s;
  EXPECT_NE(s.find("stroke=\"#ff0000\""), std::string::npos);
  EXPECT_NE(s.find(">diagonal</text>"), std::string::npos);
  EXPECT_EQ(s.rfind("<svg ", 0), 0u);
  EXPECT_NE(s.find("width=\"400\" height=\"300\" viewBox=\"0 0 400 300\""), std::string::npos);
}

TEST(SvgPlot, ANonFiniteValueBreaksTheLine) {
  svg::Plot p(300, 200);
  p.add_line({0, 1, 2, 3, 4}, {1, 2, NAN, 2, 1}, {0, 0, 255}, "");
  const std::string s = p.svg();
  size_t n = 0;
  for (size_t i = 0; (i = s.find("<polyline", i)) != std::string::npos; ++i) ++n;
  EXPECT_EQ(n, 2u);
}

TEST(SvgPlot, LogAxisPutsTheMiddleDecadeMidway) {
  svg::Plot p(300, 200);
  p.set_y_log(true);
  p.set_y_range(1e-3, 1e-1);
  p.add_line({0, 1, 2}, {1e-3, -1, 1e-1}, {0, 0, 0}, "");  // -1 cannot be drawn on a log axis
  const svg::Area a = p.area();
  EXPECT_NEAR(p.px_y(1e-2), (a.top + a.bottom) / 2, 1e-9);
  EXPECT_NEAR(p.px_y(1e-3), a.bottom, 1e-9);
  const std::string s = p.svg();
  EXPECT_EQ(xml_problem(s), "");
  for (const char* label : {">0.001</text>", ">0.01</text>", ">0.1</text>"})
    EXPECT_NE(s.find(label), std::string::npos) << label;
}

TEST(SvgPlot, EqualAspectKeepsUnitsSquare) {
  svg::Plot p(500, 300);
  p.set_equal_aspect(true);
  p.add_line({0, 4}, {0, 1}, {0, 0, 0}, "");
  const double dx = p.px_x(1) - p.px_x(0), dy = p.px_y(0) - p.px_y(1);
  EXPECT_NEAR(dx, dy, 1e-9);
  // The data still fits in the area.
  const svg::Area a = p.area();
  EXPECT_GE(p.px_x(0), a.left - 1e-9);
  EXPECT_LE(p.px_x(4), a.right + 1e-9);
}

TEST(SvgPlot, StackedAreasAddUp) {
  svg::Plot p(300, 200);
  p.set_x_range(0, 1);
  p.set_y_range(0, 3);
  p.add_stacked({0, 1}, {{1, 1}, {2, 2}}, {{0, 0, 255}, {255, 128, 0}}, {"tracking", "mapping"});
  const svg::Area a = p.area();
  const std::string s = p.svg();
  EXPECT_EQ(xml_problem(s), "");
  // Lower band from y=0 to y=1, upper band from 1 to 3 (the area's top).
  const std::string y1 = fmt2(p.px_y(1));
  const std::string lower = fmt2(a.left) + "," + y1 + " " + fmt2(a.right) + "," + y1 + " " + fmt2(a.right) + "," +
                            fmt2(a.bottom) + " " + fmt2(a.left) + "," + fmt2(a.bottom) + " ";
  const std::string upper = fmt2(a.left) + "," + fmt2(a.top) + " " + fmt2(a.right) + "," + fmt2(a.top) + " " +
                            fmt2(a.right) + "," + y1 + " " + fmt2(a.left) + "," + y1 + " ";
  EXPECT_NE(s.find("<polygon points=\"" + lower + "\""), std::string::npos) << s;
  EXPECT_NE(s.find("<polygon points=\"" + upper + "\""), std::string::npos) << s;
  EXPECT_NE(s.find(">mapping</text>"), std::string::npos);
}

// A band spans its interval over the area's full height, drawn before (behind) the data line;
// a reversed or non-finite interval draws nothing, and the legend names the bands once.
TEST(SvgPlot, BandsSpanTheirIntervalBehindTheData) {
  svg::Plot p(300, 200);
  p.set_x_range(0, 10);
  p.set_y_range(0, 1);
  p.add_line({0, 10}, {0.5, 0.5}, {0, 0, 255}, "data");
  const double nan = std::nan("");
  p.add_bands({{2, 4}, {7, 6}, {nan, 3}, {8, 9}}, {255, 0, 0}, "window in view");
  const svg::Area a = p.area();
  const std::string s = p.svg();
  EXPECT_EQ(xml_problem(s), "");
  const auto band = [&](double lo, double hi) {
    return "<rect x=\"" + fmt2(p.px_x(lo)) + "\" y=\"" + fmt2(a.top) + "\" width=\"" + fmt2(p.px_x(hi) - p.px_x(lo)) +
           "\" height=\"" + fmt2(a.bottom - a.top) + "\" fill=\"#ff0000\" fill-opacity=\"0.22\"";
  };
  const size_t first = s.find(band(2, 4)), second = s.find(band(8, 9));
  ASSERT_NE(first, std::string::npos) << s;
  ASSERT_NE(second, std::string::npos) << s;
  EXPECT_LT(second, s.find("<polyline"));
  // Two bands and the legend's swatch: the skipped intervals drew nothing.
  size_t n = 0;
  for (size_t i = 0; (i = s.find("fill=\"#ff0000\" fill-opacity=\"0.22\"", i)) != std::string::npos; ++i) ++n;
  EXPECT_EQ(n, 3u);
  EXPECT_NE(s.find(">window in view</text>"), std::string::npos);
}

TEST(SvgPlot, ScatterColoursFollowTheScaleAndAddAColourBar) {
  svg::Plot p(400, 300);
  p.add_scatter({0, 1}, {0, 1}, {0.0, 10.0}, svg::ColourScale{0, 10, false}, "ATE [cm]");
  const std::string s = p.svg();
  EXPECT_EQ(xml_problem(s), "");
  EXPECT_NE(s.find("fill=\"" + svg::hex(svg::jet(0)) + "\""), std::string::npos);
  EXPECT_NE(s.find("fill=\"" + svg::hex(svg::jet(1)) + "\""), std::string::npos);
  EXPECT_NE(s.find("<linearGradient"), std::string::npos);
  EXPECT_NE(s.find(">ATE [cm]</text>"), std::string::npos);
  // The colour bar takes room from the plot area.
  EXPECT_LT(p.area().right, svg::Plot(400, 300).area().right);
}

TEST(SvgPlot, JetMatchesColorize) {
  ImageF m(3, 1, 1);
  m.at(0, 0) = 0.0f;
  m.at(1, 0) = 0.5f;
  m.at(2, 0) = 1.0f;
  const ImageU8 c = colorize(m, 0.0f, 1.0f);
  for (int i = 0; i < 3; ++i) {
    const svg::Rgb j = svg::jet(i / 2.0);
    EXPECT_EQ(j.r, c.at(i, 0, 0));
    EXPECT_EQ(j.g, c.at(i, 0, 1));
    EXPECT_EQ(j.b, c.at(i, 0, 2));
  }
  EXPECT_EQ(svg::hex({255, 16, 0}), "#ff1000");
}

TEST(SvgPlot, TicksAreRoundAndCoverTheRange) {
  const std::vector<double> t = svg::linear_ticks(0, 1, 5);
  ASSERT_EQ(t.size(), 6u);
  for (size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(t[i], 0.2 * static_cast<double>(i), 1e-12);
  EXPECT_EQ(svg::linear_ticks(-3, 27, 5), (std::vector<double>{0, 5, 10, 15, 20, 25}));
  EXPECT_EQ(svg::log_ticks(2e-5, 0.5), (std::vector<double>{1e-4, 1e-3, 1e-2, 1e-1}));
  // Fewer than two powers of ten inside: round linear values; many decades: every k-th.
  const std::vector<double> within = svg::log_ticks(7.9, 17.7);
  ASSERT_EQ(within.size(), 5u);
  for (size_t i = 0; i < within.size(); ++i) EXPECT_NEAR(within[i], 8.0 + 2.0 * static_cast<double>(i), 1e-12);
  EXPECT_EQ(svg::log_ticks(1e-14, 0.1), (std::vector<double>{1e-14, 1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2}));
  EXPECT_TRUE(svg::linear_ticks(1, 1).empty());
  EXPECT_EQ(svg::tick_label(0.0001), "0.0001");
  EXPECT_EQ(svg::tick_label(12345), "1.234e+04");
  EXPECT_EQ(svg::tick_label(5000), "5000");
}

TEST(SvgPlot, TextIsEscaped) {
  EXPECT_EQ(svg::escape("a<b & \"c\" 'd'>\x01"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;?");
  svg::Plot p(300, 200);
  p.set_title("<script>alert(1)</script>");
  p.set_y_label("x & y");
  p.add_line({0, 1}, {0, 1}, {0, 0, 0}, "a \"b\"");
  const std::string s = p.svg();
  EXPECT_EQ(s.find("<script"), std::string::npos);
  EXPECT_NE(s.find("&lt;script&gt;"), std::string::npos);
  EXPECT_NE(s.find(">x &amp; y</text>"), std::string::npos);
  EXPECT_EQ(xml_problem(s), "");
}

TEST(SvgPlot, StandaloneColourBarShowsTheLogDecades) {
  const std::string s = svg::colour_bar(svg::ColourScale{1e-6, 1e-2, true}, "cm", 200);
  EXPECT_EQ(xml_problem(s), "");
  for (const char* label : {">1e-06</text>", ">1e-05</text>", ">0.0001</text>", ">0.001</text>", ">0.01</text>"})
    EXPECT_NE(s.find(label), std::string::npos) << label;
  EXPECT_DOUBLE_EQ(svg::ColourScale({1e-6, 1e-2, true}).unit(1e-4), 0.5);
  EXPECT_DOUBLE_EQ(svg::ColourScale({0, 10, false}).unit(20), 1.0);
}

}  // namespace
}  // namespace unislam
