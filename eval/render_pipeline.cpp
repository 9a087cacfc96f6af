// Rendering evaluation of two image folders.
#include "eval/render_pipeline.h"

#include <cctype>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>

#include "core/frame.h"
#include "core/image_io.h"
#include "eval/image_metrics.h"
#include "eval/lpips.h"
#include "eval/result_json.h"
#include "eval/text_table.h"

namespace unislam::eval {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string lower_case(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_image(const fs::path& p) {
  const std::string ext = lower_case(p.extension().string());
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

struct FrameFiles {
  std::string color, depth;
};

Result<std::map<long long, FrameFiles>> list_frames(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Status::Error(dir + ": not a folder");
  std::map<long long, FrameFiles> out;
  static const std::regex digits("([0-9]+)[^0-9]*$");
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file() || !is_image(e.path())) continue;
    const std::string stem = e.path().stem().string();
    std::smatch m;
    if (!std::regex_search(stem, m, digits)) continue;
    const long long frame = std::stoll(m[1].str());
    auto& f = out[frame];
    std::string& slot = lower_case(stem).find("depth") != std::string::npos ? f.depth : f.color;
    if (!slot.empty())
      return Status::Error(dir + ": two images for frame " + std::to_string(frame) + " (" + slot + ", " +
                           e.path().string() + ")");
    slot = e.path().string();
  }
  if (ec) return Status::Error(dir + ": cannot list the folder (" + ec.message() + ")");
  return out;
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// One frame's scores; the inputs it read are appended to `inputs` in the order gt, est, gt_depth.
// LPIPS when `lpips` is given.
Result<RenderFrameScores> score_frame(long long frame, const FrameFiles& g, const std::string& est_color,
                                      LpipsModel* lpips, std::vector<InputFile>* inputs) {
  auto a8 = read_rgb8(g.color);
  if (!a8.ok()) return a8.status();
  auto b8 = read_rgb8(est_color);
  if (!b8.ok()) return b8.status();
  const ImageF a = to_float_rgb(*a8), b = to_float_rgb(*b8);
  if (a.width != b.width || a.height != b.height)
    return Status::Error("frame " + std::to_string(frame) + ": " + g.color + " is " + size_text(a.width, a.height) +
                         " but " + est_color + " is " + size_text(b.width, b.height));
  for (const auto& [role, path] : {std::pair{"gt", g.color}, std::pair{"est", est_color}}) {
    auto f = describe_input(role, path);
    if (!f.ok()) return f.status();
    inputs->push_back(std::move(f).value());
  }
  RenderFrameScores s;
  s.frame = frame;
  auto ps = psnr(a, b);
  if (!ps.ok()) return ps.status();
  s.psnr_db = *ps;
  auto ss = ssim(a, b);
  if (!ss.ok()) return ss.status();
  s.ssim = *ss;
  if (auto ms = ms_ssim(a, b); ms.ok()) s.ms_ssim = *ms;
  if (lpips) {
    auto d = lpips->distance(a, b);
    if (!d.ok()) return Status::Error("frame " + std::to_string(frame) + ": LPIPS: " + d.status().message());
    s.lpips = *d;
  }
  if (!g.depth.empty()) {
    auto d = read_u16(g.depth);
    if (!d.ok()) return d.status();
    if (d->width != a.width || d->height != a.height)
      return Status::Error(g.depth + ": depth is " + size_text(d->width, d->height) + ", colour " +
                           size_text(a.width, a.height));
    std::vector<uint8_t> mask(d->pixel_count());
    for (size_t i = 0; i < mask.size(); ++i) mask[i] = d->data[i] > 0;
    if (auto pv = psnr(a, b, &mask); pv.ok()) s.psnr_valid_depth_db = *pv;
    auto f = describe_input("gt_depth", g.depth);
    if (!f.ok()) return f.status();
    inputs->push_back(std::move(f).value());
  }
  return s;
}

}  // namespace

Result<RenderEvalResult> evaluate_renders(const RenderEvalInputs& in) {
  if (in.every < 1) return Status::Error("render evaluation: every must be >= 1, got " + std::to_string(in.every));
  // The model first: a bad model file is reported before any image is read.
  std::optional<LpipsModel> lpips;
  InputFile lpips_file;
  if (!in.lpips_model.empty()) {
    auto m = LpipsModel::load(in.lpips_model);
    if (!m.ok()) return m.status();
    lpips.emplace(std::move(m).value());
    auto f = describe_input("lpips_model", in.lpips_model);
    if (!f.ok()) return f.status();
    lpips_file = std::move(f).value();
  }
  auto gt = list_frames(in.gt_dir);
  if (!gt.ok()) return gt.status();
  auto est = list_frames(in.est_dir);
  if (!est.ok()) return est.status();
  RenderEvalResult r;
  r.gt_dir = in.gt_dir;
  r.est_dir = in.est_dir;
  r.every = in.every;
  for (const auto& [frame, g] : *gt) {
    if (frame % in.every != 0 || g.color.empty()) continue;
    auto it = est->find(frame);
    if (it == est->end() || it->second.color.empty()) continue;
    auto s = score_frame(frame, g, it->second.color, lpips ? &*lpips : nullptr, &r.inputs);
    if (!s.ok()) return s.status();
    r.frames.push_back(*s);
  }
  if (r.frames.empty())
    return Status::Error("no image pairs: no frame number (every " + std::to_string(in.every) +
                         ") has a colour image in both " + in.gt_dir + " (" + std::to_string(gt->size()) +
                         " frames) and " + in.est_dir + " (" + std::to_string(est->size()) + " frames)");
  // Sums in frame order, then one division: the means the command line has always printed.
  double sp = 0, sv = 0, ss = 0, sm = 0, sl = 0;
  size_t nv = 0, nm = 0;
  for (const RenderFrameScores& f : r.frames) {
    sp += f.psnr_db;
    ss += f.ssim;
    if (f.psnr_valid_depth_db) {
      sv += *f.psnr_valid_depth_db;
      ++nv;
    }
    if (f.ms_ssim) {
      sm += *f.ms_ssim;
      ++nm;
    }
    if (f.lpips) sl += *f.lpips;
  }
  const double n = static_cast<double>(r.frames.size());
  r.psnr_db = sp / n;
  r.ssim = ss / n;
  if (nv) r.psnr_valid_depth_db = sv / nv;
  if (nm) r.ms_ssim = sm / nm;
  r.psnr_valid_depth_frames = nv;
  r.ms_ssim_frames = nm;
  if (lpips) {
    r.lpips = sl / n;
    r.lpips_model = lpips_file.path;
    r.lpips_model_sha256 = lpips_file.sha256;
    r.lpips_channels = lpips->channels();
    r.lpips_status = "from the model " + lpips_file.path + ", sha256 " + lpips_file.sha256;
    r.inputs.push_back(std::move(lpips_file));
  } else {
    r.lpips_status = "unavailable (needs pretrained network weights, not shipped)";
  }
  return r;
}

json to_json(const RenderEvalResult& r) {
  auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  json j = result_header("render", nullptr, r.inputs);
  j["options"] = {{"every", r.every}, {"psnr_mse_floor", kPsnrMseFloor}, {"ssim", "skimage gaussian 11, sigma 1.5"},
                  {"ms_ssim", "pytorch_msssim 5 scales"}};
  if (r.lpips)
    j["options"]["lpips"] = {{"model", r.lpips_model},
                             {"sha256", r.lpips_model_sha256},
                             {"layers", r.lpips_channels.size()},
                             {"channels", r.lpips_channels},
                             {"input", "RGB scaled to [-1, 1]"},
                             {"norm_eps", kLpipsNormEps}};
  json frames = json::array();
  for (const RenderFrameScores& f : r.frames) {
    frames.push_back({{"frame", f.frame},
                      {"psnr_db", f.psnr_db},
                      {"psnr_valid_depth_db", opt(f.psnr_valid_depth_db)},
                      {"ssim", f.ssim},
                      {"ms_ssim", opt(f.ms_ssim)}});
    if (r.lpips) frames.back()["lpips"] = opt(f.lpips);
  }
  j["result"] = {{"frames", r.frames.size()},
                 {"psnr_db", r.psnr_db},
                 {"psnr_valid_depth_db", opt(r.psnr_valid_depth_db)},
                 {"psnr_valid_depth_frames", r.psnr_valid_depth_frames},
                 {"ssim", r.ssim},
                 {"ms_ssim", opt(r.ms_ssim)},
                 {"ms_ssim_frames", r.ms_ssim_frames},
                 {"lpips", opt(r.lpips)},
                 {"lpips_status", r.lpips_status},
                 {"per_frame", frames}};
  return j;
}

std::string to_text(const RenderEvalResult& r) {
  const size_t n = r.frames.size();
  auto mean = [](const std::optional<double>& v, int decimals) { return v ? table_number(*v, decimals) : "n/a"; };
  std::string out;
  appendf(&out, "Rendering: %s vs ground truth %s, %zu frames (every %d)\n\n", r.est_dir.c_str(), r.gt_dir.c_str(), n,
          r.every);
  appendf(&out, "%s%12s%8s\n", pad_right("metric", 26).c_str(), "mean", "frames");
  appendf(&out, "%s%12s%8zu\n", pad_right("PSNR [dB]", 26).c_str(), table_number(r.psnr_db, 2).c_str(), n);
  appendf(&out, "%s%12s%8zu\n", pad_right("PSNR valid depth [dB]", 26).c_str(),
          mean(r.psnr_valid_depth_db, 2).c_str(), r.psnr_valid_depth_frames);
  appendf(&out, "%s%12s%8zu\n", pad_right("SSIM", 26).c_str(), table_number(r.ssim, 4).c_str(), n);
  appendf(&out, "%s%12s%8zu\n", pad_right("MS-SSIM", 26).c_str(), mean(r.ms_ssim, 4).c_str(), r.ms_ssim_frames);
  if (r.lpips)
    appendf(&out, "%s%12s%8zu\n", pad_right("LPIPS", 26).c_str(), table_number(*r.lpips, 4).c_str(), n);
  else
    appendf(&out, "%s%12s\n", pad_right("LPIPS", 26).c_str(), "n/a");
  appendf(&out, "(LPIPS %s; PSNR capped at 100 dB; MS-SSIM needs both sides > 160 px)\n", r.lpips_status.c_str());
  return out;
}

}  // namespace unislam::eval
