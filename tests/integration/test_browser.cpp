// report.html in a real browser: Debian's chromium, headless, opens the page of a demo-sized run
// from file:// and the test checks that it loaded without console errors or failed loads, that
// every <img> decoded (naturalWidth > 0) and every <svg> drew something (non-empty bounding box
// of the element and of its content), and that a screenshot of the page is not blank. The
// checks run from a copy of the page with a script added (the page itself carries no script);
// the script writes its verdict into the DOM, which --dump-dom prints. A first test shows the
// checks catch a broken page (a missing picture, an empty SVG, a console error).
//
// Chromium comes from `ci/install-deps.sh --browser` (ci/test.sh passes it); UNISLAM_CHROMIUM
// names another binary. Without one the test fails, saying how to install it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "tests/support/run_tool.h"

#ifndef UNISLAM_BIN
#error "UNISLAM_BIN must name the unislam executable"
#endif

namespace unislam {
namespace {
namespace fs = std::filesystem;

// The demo's smallest useful settings (as tests/integration/test_demo.cpp runs it).
const std::string kDemo =
    " --frames 8 --size 64x48 --render-every 4 --depth-views 4 --set mesh.voxel_m=0.05 --set system.threads=2 "
    "--set field.log2_table_geometry=12 --set field.log2_table_appearance=12";

// Runs first of all (the top of <head>): records console errors and warnings, script errors and
// failed loads (error events of elements, caught in the capture phase); on load, checks every
// image and SVG and writes a JSON verdict into <pre id="unislam-verdict">.
const char* kCheckScript = R"(<script>
window.__unislamErrors = [];
window.addEventListener('error', function (e) {
  var t = e.target;
  window.__unislamErrors.push(t && t !== window && (t.src || t.href) ? 'load failed: ' + (t.src || t.href)
                                                                    : 'script error: ' + e.message);
}, true);
['error', 'warn'].forEach(function (k) {
  var original = console[k];
  console[k] = function () {
    window.__unislamErrors.push('console.' + k + ': ' + Array.prototype.join.call(arguments, ' '));
    original.apply(console, arguments);
  };
});
window.addEventListener('load', function () {
  var bad = [];
  var images = document.images;
  for (var i = 0; i < images.length; i++)
    if (!(images[i].complete && images[i].naturalWidth > 0)) bad.push('img ' + images[i].getAttribute('src'));
  var svgs = document.querySelectorAll('svg');
  for (var j = 0; j < svgs.length; j++) {
    var r = svgs[j].getBoundingClientRect(), b = svgs[j].getBBox();
    if (!(r.width > 0 && r.height > 0 && b.width > 0 && b.height > 0)) bad.push('svg ' + j);
  }
  var p = document.createElement('pre');
  p.id = 'unislam-verdict';
  p.textContent = JSON.stringify({images: images.length, svgs: svgs.length, bad: bad,
                                  errors: window.__unislamErrors});
  document.body.appendChild(p);
});
</script>
)";

// UNISLAM_CHROMIUM when set (checked to be an executable file), else chromium on the PATH, else "".
std::string chromium_binary() {
  if (const char* e = std::getenv("UNISLAM_CHROMIUM"); e && *e) {
    const test::ToolRun r = test::run_command("/bin/sh", std::string("-c 'test -f \"$0\" -a -x \"$0\"' '") + e + "'");
    return r.rc == 0 ? e : "";
  }
  const test::ToolRun r = test::run_command("/bin/sh", "-c 'command -v chromium'");
  std::string path = r.out;
  while (!path.empty() && (path.back() == '\n' || path.back() == ' ')) path.pop_back();
  return r.rc == 0 ? path : "";
}

// Headless chromium on `url` with `args`, in its own profile folder, killed after 120 s.
test::ToolRun chromium(const std::string& bin, const std::string& profile, const std::string& args,
                       const std::string& url) {
  return test::run_command("timeout", "120 '" + bin + "' --headless --no-sandbox --disable-gpu --no-first-run "
                                          "--hide-scrollbars --user-data-dir='" + profile + "' " + args + " '" + url +
                                          "'");
}

std::string unescape_text(std::string s) {
  for (auto [from, to] : {std::pair{"&lt;", "<"}, std::pair{"&gt;", ">"}, std::pair{"&amp;", "&"}}) {
    for (size_t i = 0; (i = s.find(from, i)) != std::string::npos; i += 1) s.replace(i, std::string(from).size(), to);
  }
  return s;
}

// `html` with the checking script at the top of <head>, written to `path`, opened in chromium;
// the verdict JSON and chromium's stderr. Fails the test (and returns an empty verdict) when the
// page has no <head> or no verdict came back.
struct Verdict {
  nlohmann::json json;
  std::string chromium_stderr;
};
Verdict check_page(const std::string& bin, const std::string& profile, std::string html, const std::string& path) {
  const size_t head = html.find("<head>");
  EXPECT_NE(head, std::string::npos) << path;
  if (head == std::string::npos) return {};
  html.insert(head + 6, kCheckScript);
  EXPECT_TRUE(write_file_atomic(path, html).ok());
  const test::ToolRun dom = chromium(bin, profile, "--enable-logging=stderr --v=0 --dump-dom --virtual-time-budget=10000",
                                     "file://" + fs::absolute(path).string());
  EXPECT_EQ(dom.rc, 0) << dom.err;
  const std::string open = "<pre id=\"unislam-verdict\">";
  const size_t v = dom.out.find(open);
  const size_t end = v == std::string::npos ? v : dom.out.find("</pre>", v);
  EXPECT_NE(end, std::string::npos) << "no verdict in the dumped DOM (the page did not finish loading):\n"
                                    << dom.out.substr(0, 2000) << "\n" << dom.err;
  if (end == std::string::npos) return {};
  return {nlohmann::json::parse(unescape_text(dom.out.substr(v + open.size(), end - v - open.size()))), dom.err};
}

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t i = 0; (i = s.find(what, i)) != std::string::npos; i += what.size()) ++n;
  return n;
}

// The checks can fail: a page with a missing picture, an empty SVG and a console error gets each
// named in the verdict, and chromium logs the console message.
TEST(Browser, TheCheckCatchesABrokenPage) {
  const std::string bin = chromium_binary();
  ASSERT_FALSE(bin.empty()) << "chromium not found (see Browser.DemoReportRendersInChromium)";
  test::TempDir dir;
  const std::string broken =
      "<!DOCTYPE html><html><head><title>t</title></head><body><img src=\"figures/none.png\" alt=\"x\">"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"50\" height=\"50\"></svg>"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"50\" height=\"50\"><rect width=\"50\" height=\"50\"/></svg>"
      "<script>console.error('boom')</script></body></html>";
  const Verdict v = check_page(bin, dir.file("profile"), broken, dir.file("broken.html"));
  ASSERT_TRUE(v.json.is_object());
  EXPECT_EQ(v.json.at("images"), 1);
  EXPECT_EQ(v.json.at("svgs"), 2);
  EXPECT_EQ(v.json.at("bad"), nlohmann::json::parse(R"(["img figures/none.png", "svg 0"])"));
  // Both errors, in whichever order the load failure and the script came.
  std::vector<std::string> errors = v.json.at("errors").get<std::vector<std::string>>();
  std::sort(errors.begin(), errors.end());
  ASSERT_EQ(errors.size(), 2u) << v.json.dump();
  EXPECT_EQ(errors[0], "console.error: boom");
  EXPECT_EQ(errors[1], "load failed: file://" + fs::absolute(dir.file("figures/none.png")).string());
  EXPECT_NE(v.chromium_stderr.find(":CONSOLE"), std::string::npos);
}

TEST(Browser, DemoReportRendersInChromium) {
  const std::string bin = chromium_binary();
  ASSERT_FALSE(bin.empty()) << "chromium not found (nor an executable UNISLAM_CHROMIUM): the browser test of "
                               "report.html needs Debian's chromium. "
                               "Install it with `apt-get install -y chromium` (or `ci/install-deps.sh --browser`, "
                               "as ci/test.sh does), or set UNISLAM_CHROMIUM to a chromium binary.";
  test::TempDir dir;
  const std::string out = dir.file("demo");
  const test::ToolRun demo = test::run_unislam("demo --out " + out + kDemo);
  ASSERT_EQ(demo.rc, 0) << demo.err;
  const std::string page = out + "/report.html";
  const std::string html = test::read_text_file(page);
  ASSERT_FALSE(html.empty()) << page;
  std::cout << "report.html: " << html.size() << " bytes, " << count(html, "<svg ") << " SVG plots, "
            << count(html, "<img ") << " images, " << count(html, "<table ") << " tables\n";
  // The product page carries no script, and fetches nothing from the web: the only URL it holds
  // is the SVG namespace.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(count(html, "http"), count(html, "xmlns=\"http://www.w3.org/2000/svg\""));

  // The checking copy, beside the page so that relative pictures resolve the same way.
  const Verdict checked = check_page(bin, dir.file("profile"), html, out + "/report.check.html");
  const nlohmann::json& verdict = checked.json;
  ASSERT_TRUE(verdict.is_object());
  std::cout << "verdict: " << verdict.dump() << "\n";
  EXPECT_EQ(verdict.at("images").get<size_t>(), count(html, "<img "));
  EXPECT_EQ(verdict.at("svgs").get<size_t>(), count(html, "<svg "));
  // Three runs (clean, degraded and sensor), each with a render and two maps, and its plots
  // (trajectory, ATE, uncertainty, speed, time, masked fraction, two colour bars).
  EXPECT_GE(verdict.at("images").get<int>(), 9);
  EXPECT_GE(verdict.at("svgs").get<int>(), 24);
  EXPECT_TRUE(verdict.at("bad").empty()) << verdict.at("bad").dump();
  EXPECT_TRUE(verdict.at("errors").empty()) << verdict.at("errors").dump();
  // Chromium logs every console message of the page to stderr ("CONSOLE"): there must be none.
  EXPECT_EQ(checked.chromium_stderr.find(":CONSOLE"), std::string::npos) << checked.chromium_stderr;

  // The screenshot of the page itself is not blank: its pixels vary, and a good part is not
  // the white background.
  const std::string shot = dir.file("report.png");
  const test::ToolRun s = chromium(bin, dir.file("profile"), "--screenshot='" + shot + "' --window-size=1280,2400",
                                   "file://" + fs::absolute(page).string());
  ASSERT_EQ(s.rc, 0) << s.err;
  auto img = read_rgb8(shot);
  ASSERT_TRUE(img.ok()) << img.status().message();
  double sum = 0, sq = 0;
  size_t non_white = 0;
  const size_t n = img->data.size() / 3;
  for (size_t p = 0; p < n; ++p) {
    const double g = (img->data[3 * p] + img->data[3 * p + 1] + img->data[3 * p + 2]) / 3.0;
    sum += g;
    sq += g * g;
    if (g < 235) ++non_white;
  }
  const double mean = sum / static_cast<double>(n), variance = sq / static_cast<double>(n) - mean * mean;
  std::cout << "screenshot: " << img->width << "x" << img->height << ", grey mean " << mean << ", variance "
            << variance << ", " << 100.0 * static_cast<double>(non_white) / static_cast<double>(n)
            << " % of pixels not white\n";
  EXPECT_EQ(img->width, 1280);
  EXPECT_GT(variance, 200.0);
  EXPECT_GT(static_cast<double>(non_white) / static_cast<double>(n), 0.03);
  // UNISLAM_BROWSER_KEEP=DIR keeps the page, its pictures and the screenshot for a person to see.
  if (const char* keep = std::getenv("UNISLAM_BROWSER_KEEP"); keep && *keep) {
    fs::create_directories(keep);
    fs::copy(out + "/figures", std::string(keep) + "/figures",
             fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    fs::copy_file(page, std::string(keep) + "/report.html", fs::copy_options::overwrite_existing);
    fs::copy_file(shot, std::string(keep) + "/report.png", fs::copy_options::overwrite_existing);
  }
}

}  // namespace
}  // namespace unislam
