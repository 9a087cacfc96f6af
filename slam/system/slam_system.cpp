// Run loop, outputs and checkpoints of the SLAM system.
#include "slam/system/slam_system.h"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/log.h"
#include "core/parallel.h"
#include "core/trajectory.h"
#include "slam/field/scene_field.h"
#include "slam/mapping/covisibility.h"
#include "slam/mapping/keyframe_database.h"
#include "slam/mapping/mapper.h"
#include "slam/mesh/marching_cubes.h"
#include "slam/render/renderer.h"
#include "slam/tracking/tracker.h"

namespace unislam {
namespace fs = std::filesystem;
using json = nlohmann::json;

Result<std::vector<double>> read_bounds_json(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.status();
  try {
    json j = json::parse(*text);
    const json& b = j.is_object() ? j.at("bounds") : j;
    if (!b.is_array() || b.size() != 3) return error_at(path, "expected \"bounds\": [[xmin, xmax], [ymin, ymax], [zmin, zmax]]");
    std::vector<double> out;
    for (const auto& axis : b) {
      if (!axis.is_array() || axis.size() != 2) return error_at(path, "each bounds axis must be [min, max]");
      out.push_back(axis[0].get<double>());
      out.push_back(axis[1].get<double>());
    }
    for (int a = 0; a < 3; ++a)
      if (!(out[2 * a] < out[2 * a + 1]) || !std::isfinite(out[2 * a]) || !std::isfinite(out[2 * a + 1]))
        return error_at(path, "bounds must be finite with min < max");
    return out;
  } catch (const std::exception& e) {
    return error_at(path, std::string("invalid JSON: ") + e.what());
  }
}

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

render::LossConfig loss_config(const LossWeights& w, const Reweighting& r, double cf_threshold, bool tracking,
                               double outlier_factor) {
  render::LossConfig c = tracking ? render::LossConfig::tracking() : render::LossConfig::mapping();
  c.w_rgb = w.rgb;
  c.w_depth = w.depth;
  c.w_center = w.center;
  c.w_tail = w.tail;
  c.w_fs = w.free_space;
  c.cf_sdf = r.sdf;
  c.cf_depth = r.depth;
  c.cf_rgb = r.rgb;
  c.cf_threshold = cf_threshold;
  if (tracking) {
    c.drop_depth_outliers = true;
    c.outlier_factor = outlier_factor;
  }
  return c;
}

// Bounds from the first frame's valid depth with a margin (method.md: configs give bounds; this
// is the fallback, with a warning).
std::vector<double> estimate_bounds(const RgbdFrame& f, const PinholeCamera& cam, const SE3d& pose, double margin) {
  Vec3d lo = Vec3d::Constant(1e30), hi = Vec3d::Constant(-1e30);
  bool any = false;
  for (int y = 0; y < f.depth_m.height; y += 2)
    for (int x = 0; x < f.depth_m.width; x += 2) {
      const float d = f.depth_m.at(x, y);
      if (!(std::isfinite(d) && d > 0)) continue;
      const Vec3d p = pose * cam.unproject(x, y, d);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
      any = true;
    }
  if (!any) {
    lo = pose.translation() - Vec3d::Constant(3);
    hi = pose.translation() + Vec3d::Constant(3);
  }
  lo = lo.cwiseMin(pose.translation()) - Vec3d::Constant(margin);
  hi = hi.cwiseMax(pose.translation()) + Vec3d::Constant(margin);
  return {lo.x(), hi.x(), lo.y(), hi.y(), lo.z(), hi.z()};
}

// --- keyframe database serialisation (checkpoints) ---------------------------------------------
std::string serialize_keyframes(const KeyframeDatabase& kfs) {
  std::string out = "UKF1";
  auto put = [&](const void* p, size_t n) { out.append(static_cast<const char*>(p), n); };
  const uint64_t n = kfs.size();
  put(&n, 8);
  for (const auto& kf : kfs.all()) {
    const int32_t idx = kf.frame_index;
    put(&idx, 4);
    const Mat4d m = kf.world_from_cam.matrix();
    put(m.data(), sizeof(double) * 16);
    const uint64_t np = kf.pixels.size();
    put(&np, 8);
    put(kf.pixels.data(), np * sizeof(KeyframePixel));
  }
  return out;
}

Status deserialize_keyframes(const std::string& data, const std::string& path, KeyframeDatabase* kfs) {
  size_t pos = 0;
  auto get = [&](void* p, size_t n) {
    if (pos + n > data.size()) return false;
    std::memcpy(p, data.data() + pos, n);
    pos += n;
    return true;
  };
  char magic[4];
  if (!get(magic, 4) || std::memcmp(magic, "UKF1", 4) != 0) return error_at(path, "not a keyframe checkpoint");
  uint64_t n = 0;
  if (!get(&n, 8)) return error_at(path, "truncated");
  kfs->all().clear();
  for (uint64_t k = 0; k < n; ++k) {
    Keyframe kf;
    int32_t idx;
    Mat4d m;
    uint64_t np;
    if (!get(&idx, 4) || !get(m.data(), sizeof(double) * 16) || !get(&np, 8) || np > data.size())
      return error_at(path, "truncated");
    kf.frame_index = idx;
    kf.world_from_cam = SE3d(m);
    kf.pixels.resize(np);
    if (!get(kf.pixels.data(), np * sizeof(KeyframePixel))) return error_at(path, "truncated");
    kfs->all().push_back(std::move(kf));
  }
  return Status::Ok();
}

json pose_json(const SE3d& p) {
  json a = json::array();
  const Mat4d m = p.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(m(r, c));
  return a;
}

SE3d pose_from_json(const json& a) {
  Mat4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = a.at(r * 4 + c).get<double>();
  return SE3d(m);
}

int64_t peak_rss_bytes() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<int64_t>(ru.ru_maxrss) * 1024;
}

struct Totals {
  double tracking_s = 0, mapping_s = 0;
  int64_t tracking_iters = 0, mapping_iters = 0;
  int local_ba = 0, llco = 0, global_ba = 0, failed_frames = 0, no_depth_frames = 0;
  double elapsed_s = 0;  // accumulated over resumed segments
  json to_json() const {
    return {{"tracking_s", tracking_s}, {"mapping_s", mapping_s}, {"tracking_iterations", tracking_iters},
            {"mapping_iterations", mapping_iters}, {"local_ba", local_ba}, {"llco", llco}, {"global_ba", global_ba},
            {"failed_frames", failed_frames}, {"no_depth_frames", no_depth_frames}, {"elapsed_s", elapsed_s}};
  }
  void from_json(const json& j) {
    tracking_s = j.at("tracking_s");
    mapping_s = j.at("mapping_s");
    tracking_iters = j.at("tracking_iterations");
    mapping_iters = j.at("mapping_iterations");
    local_ba = j.at("local_ba");
    llco = j.at("llco");
    global_ba = j.at("global_ba");
    failed_frames = j.at("failed_frames");
    no_depth_frames = j.at("no_depth_frames");
    elapsed_s = j.at("elapsed_s");
  }
};

Status write_json(const std::string& path, const json& j) { return write_file_atomic(path, j.dump(1) + "\n"); }

// renders/color/frameNNNNNN.png is the rendered colour alone (what `unislam eval render` pairs
// with the dataset's frames by number); compare/ puts it beside the input for people;
// uncertainty/ is the pixel uncertainty (1 - p)^2 in [0, 1]; exr/ holds the float maps.
Status write_renders(const std::string& dir, int frame, const RgbdFrame& input, const render::RenderedImage& img) {
  char name[32];
  std::snprintf(name, sizeof(name), "frame%06d", frame);
  Status s = write_rgb8(dir + "/color/" + name + ".png", to_u8_rgb(img.rgb));
  if (!s) return s;
  ImageF side(img.rgb.width * 2, img.rgb.height, 3);
  for (int y = 0; y < img.rgb.height; ++y)
    for (int x = 0; x < img.rgb.width; ++x)
      for (int c = 0; c < 3; ++c) {
        side.at(x, y, c) = img.rgb.at(x, y, c);
        side.at(x + img.rgb.width, y, c) = input.color.at(x, y, c);
      }
  if (!(s = write_rgb8(dir + "/compare/" + name + ".png", to_u8_rgb(side)))) return s;
  ImageF unc(img.uncertainty.width, img.uncertainty.height, 3);
  for (size_t i = 0; i < img.uncertainty.data.size(); ++i)
    for (int c = 0; c < 3; ++c) unc.data[3 * i + c] = std::clamp(img.uncertainty.data[i], 0.0f, 1.0f);
  if (!(s = write_rgb8(dir + "/uncertainty/" + name + ".png", to_u8_rgb(unc)))) return s;
  const std::string exr = dir + "/exr/" + name;
  if (!(s = write_exr(exr + "_rgb.exr", img.rgb))) return s;
  if (!(s = write_exr(exr + "_depth.exr", img.depth))) return s;
  if (!(s = write_exr(exr + "_uncertainty.exr", img.uncertainty))) return s;
  return write_exr(exr + "_depth_std.exr", img.depth_std);
}

}  // namespace

Status run_slam(const SlamOptions& opt_in, const FrameSource& source, const std::string& out_dir,
                const RunControl& control) {
  SlamOptions opt = opt_in;
  const std::string problem = opt.validate();
  if (!problem.empty()) return Status::Error(problem);
  if (opt.system.mode != "sync")
    return Status::Error("system.mode=" + opt.system.mode +
                         " is not available in this version; use sync (deterministic)");
  if (source.size() == 0) return Status::Error(source.summary().root + ": the dataset has no frames");
  if (opt.system.threads > 0) set_num_threads(opt.system.threads);
  set_deterministic_fp_mode();
  const PinholeCamera cam = source.camera();
  const size_t n_frames =
      opt.system.max_frames > 0 ? std::min<size_t>(source.size(), opt.system.max_frames) : source.size();
  Status s = ensure_dir(out_dir);
  if (!s) return s;
  const std::string ckpt_dir = out_dir + "/checkpoint";

  // Resume state, or a fresh start.
  KeyframeDatabase kfs(opt.mapping.keyframe_pixel_fraction);
  std::vector<SE3d> poses;
  std::vector<uint8_t> pose_set;
  Rng rng(opt.system.seed);
  json frame_stats = json::array();
  Totals totals;
  size_t start = 0;
  std::unique_ptr<field::SceneField<float>> field;
  std::unique_ptr<field::FieldOptimizer<float>> optimizer;

  auto make_field = [&](const std::vector<double>& b) {
    field::SceneFieldConfig fc;
    fc.bounds_min_m = {b[0], b[2], b[4]};
    fc.bounds_max_m = {b[1], b[3], b[5]};
    fc.voxel_m = opt.field.voxel_m;
    fc.levels = opt.field.levels;
    fc.features = opt.field.features_per_level;
    fc.base_resolution = opt.field.base_resolution;
    fc.log2_table_geometry = opt.field.log2_table_geometry;
    fc.log2_table_appearance = opt.field.log2_table_appearance;
    fc.hidden_dim = opt.field.hidden_width;
    fc.hidden_layers = opt.field.hidden_layers;
    fc.init_scale = opt.field.init_range;
    fc.tau_m = opt.render.truncation_m;
    fc.beta_init = opt.render.beta_init;
    return fc;
  };
  field::FieldOptimizerConfig oc;
  oc.grids.lr = opt.mapping.lr_grid;
  oc.decoders.lr = opt.mapping.lr_decoder;
  oc.beta.lr = opt.mapping.lr_decoder;
  oc.learn_beta = opt.render.learn_beta;

  if (control.resume && fs::exists(ckpt_dir + "/state.json")) {
    auto text = read_file(ckpt_dir + "/state.json");
    if (!text) return text.status();
    try {
      const json st = json::parse(*text);
      start = st.at("next_frame").get<size_t>();
      opt.system.bounds = st.at("bounds").get<std::vector<double>>();
      Rng::State rs;
      for (int k = 0; k < 4; ++k) rs.s[k] = std::stoull(st.at("rng").at(k).get<std::string>());
      rs.has_spare = st.at("rng_has_spare").get<bool>();
      rs.spare = st.at("rng_spare").get<double>();
      rng.set_state(rs);
      for (const auto& p : st.at("poses")) poses.push_back(pose_from_json(p));
      pose_set.assign(poses.size(), 1);
      frame_stats = st.at("frames");
      totals.from_json(st.at("totals"));
      field = std::make_unique<field::SceneField<float>>(make_field(opt.system.bounds), opt.system.seed);
      optimizer = std::make_unique<field::FieldOptimizer<float>>(*field, oc);
      s = field::load_field_state(ckpt_dir + "/" + st.at("field_file").get<std::string>(), field.get(), optimizer.get());
      if (!s) return s;
      const std::string kpath = ckpt_dir + "/" + st.at("keyframes_file").get<std::string>();
      auto kdata = read_file(kpath);
      if (!kdata) return kdata.status();
      s = deserialize_keyframes(*kdata, kpath, &kfs);
      if (!s) return s;
      log_info("resuming " + out_dir + " at frame " + std::to_string(start));
    } catch (const std::exception& e) {
      return error_at(ckpt_dir + "/state.json", std::string("unreadable checkpoint: ") + e.what());
    }
  }
  Status cfg_write = write_file_atomic(out_dir + "/config.resolved.yaml", options_to_yaml(opt));
  if (!cfg_write) return cfg_write;

  // Components.
  render::SamplingConfig sc;
  sc.n_strat = opt.render.n_stratified;
  sc.n_imp = opt.render.n_surface;
  sc.near_m = opt.render.near_m;
  sc.far_factor = opt.render.far_factor;
  sc.imp_halfwidth_tau = opt.render.surface_band;
  sc.tau_m = opt.render.truncation_m;
  render::Renderer<float> renderer(sc);
  TrackerConfig tc;
  tc.iterations = opt.tracking.iterations;
  tc.rays = opt.tracking.rays;
  tc.edge_margin_px = opt.tracking.edge_margin_px;
  tc.lr_translation = opt.tracking.lr_translation;
  tc.lr_rotation = opt.tracking.lr_rotation;
  tc.loss = loss_config(opt.tracking.weights, opt.tracking.reweight, opt.render.pixel_uncertainty_threshold, true,
                        opt.tracking.outlier_factor);
  Tracker tracker(tc);
  MapperConfig mc;
  mc.rays = opt.mapping.rays;
  mc.lr_pose = opt.mapping.lr_pose;
  mc.loss = loss_config(opt.mapping.weights, opt.mapping.reweight, opt.render.pixel_uncertainty_threshold, false, 0);
  mc.optimize_poses = opt.mapping.optimize_keyframe_poses && opt.mapping.ba != "none";
  Mapper mapper(mc);
  MapperConfig mc_fixed = mc;
  mc_fixed.optimize_poses = false;
  Mapper map_only(mc_fixed);
  const std::string& ba = opt.mapping.ba;
  const bool use_global = ba == "global" || ba == "global+local" || ba == "global+local+llco";
  const bool use_local = ba == "local" || ba == "global+local" || ba == "global+local+llco";
  const bool use_llco = ba == "global+local+llco";
  CovisibilityOptions co;
  co.pixels = opt.mapping.covisibility_pixels;
  co.points_per_ray = opt.mapping.covisibility_points;

  poses.resize(n_frames, SE3d::Identity());
  pose_set.resize(n_frames, 0);
  const double segment_start = now_s();
  const int64_t tracking_iters_before = totals.tracking_iters;
  (void)tracking_iters_before;

  auto checkpoint = [&](size_t next_frame) -> Status {
    Status st = ensure_dir(ckpt_dir);
    if (!st) return st;
    char tag[32];
    std::snprintf(tag, sizeof(tag), "%06zu", next_frame);
    const std::string field_file = std::string("field_") + tag + ".bin";
    const std::string kf_file = std::string("keyframes_") + tag + ".bin";
    const std::string tmp = temp_path_for(ckpt_dir + "/" + field_file);
    st = field::save_field_state(tmp, *field, optimizer.get());
    if (!st) return st;
    if (!(st = commit_temp(tmp, ckpt_dir + "/" + field_file))) return st;
    if (!(st = write_file_atomic(ckpt_dir + "/" + kf_file, serialize_keyframes(kfs)))) return st;
    json j;
    j["version"] = 1;
    j["next_frame"] = next_frame;
    j["bounds"] = opt.system.bounds;
    const Rng::State rs = rng.state();
    j["rng"] = json::array();
    for (int k = 0; k < 4; ++k) j["rng"].push_back(std::to_string(rs.s[k]));
    j["rng_has_spare"] = rs.has_spare;
    j["rng_spare"] = rs.spare;
    j["poses"] = json::array();
    for (size_t i = 0; i < next_frame; ++i) j["poses"].push_back(pose_json(poses[i]));
    j["frames"] = frame_stats;
    Totals t = totals;
    t.elapsed_s += now_s() - segment_start;
    j["totals"] = t.to_json();
    j["field_file"] = field_file;
    j["keyframes_file"] = kf_file;
    // The manifest is the commit point: written last, atomically; older files removed after.
    if (!(st = write_json(ckpt_dir + "/state.json", j))) return st;
    for (const auto& e : fs::directory_iterator(ckpt_dir)) {
      const std::string name = e.path().filename().string();
      if ((name.rfind("field_", 0) == 0 || name.rfind("keyframes_", 0) == 0) && name != field_file && name != kf_file)
        fs::remove(e.path());
    }
    return Status::Ok();
  };

  double last_uncertainty = 0;
  for (size_t i = start; i < n_frames; ++i) {
    const double t_frame = now_s();
    json fst;
    fst["frame"] = i;
    fst["timestamp"] = source.timestamp(i);
    auto fr = source.frame(i);
    const SE3d predicted = i == 0 ? SE3d::Identity()
                           : (i >= 2 && opt.tracking.constant_velocity) ? constant_velocity(poses[i - 2], poses[i - 1])
                                                                         : poses[i - 1];
    if (!fr) {
      // A frame that cannot be read does not end the run: constant-velocity pose, reported.
      log_warning("frame " + std::to_string(i) + ": " + fr.status().message() + " (skipped, constant-velocity pose)");
      fst["error"] = fr.status().message();
      fst["handling"] = "skipped with the constant-velocity pose";
      poses[i] = predicted;
      pose_set[i] = 1;
      totals.failed_frames++;
      frame_stats.push_back(fst);
      continue;
    }
    const RgbdFrame& frame = *fr;
    const size_t valid = frame.valid_depth_count();
    fst["valid_depth_fraction"] = static_cast<double>(valid) / std::max<size_t>(1, frame.depth_m.pixel_count());
    if (valid == 0) totals.no_depth_frames++;
    json events = json::array();

    if (!field) {
      // First frame: ground-truth pose when the dataset has one (algorithm box), else identity.
      const GtPose gt = source.gt_pose(i);
      poses[i] = gt.present && gt.valid ? gt.world_from_cam : SE3d::Identity();
      if (opt.system.bounds.empty()) {
        if (!source.summary().bounds_path.empty()) {
          auto b = read_bounds_json(source.summary().bounds_path);
          if (!b) return b.status();
          opt.system.bounds = *b;
        } else {
          opt.system.bounds = estimate_bounds(frame, cam, poses[i], opt.system.bounds_margin_m);
          log_warning("no scene bounds in the config (system.bounds): estimated from the first frame with a " +
                      std::to_string(opt.system.bounds_margin_m) + " m margin");
        }
        s = write_file_atomic(out_dir + "/config.resolved.yaml", options_to_yaml(opt));
        if (!s) return s;
      }
      field = std::make_unique<field::SceneField<float>>(make_field(opt.system.bounds), opt.system.seed);
      optimizer = std::make_unique<field::FieldOptimizer<float>>(*field, oc);
      const double t0 = now_s();
      SE3d pose0 = poses[i];
      const MapResult mr = map_only.run(field.get(), optimizer.get(), renderer, &kfs, {}, &frame, &pose0, true, cam,
                                        opt.mapping.first_frame_iterations, rng);
      const double dt = now_s() - t0;
      totals.mapping_s += dt;
      totals.mapping_iters += mr.iterations;
      events.push_back({{"type", "init"}, {"iterations", mr.iterations}, {"ms", dt * 1e3},
                        {"first_loss", mr.first_loss}, {"last_loss", mr.last_loss}});
      kfs.add(frame, poses[i], rng);
      pose_set[i] = 1;
    } else {
      SE3d pose = predicted;
      double uncertainty = last_uncertainty;
      bool tracked = false;
      if (opt.tracking.enabled && valid > 0) {
        const double t0 = now_s();
        const TrackResult tr = tracker.track(*field, renderer, frame, cam, predicted, rng);
        const double dt = now_s() - t0;
        totals.tracking_s += dt;
        totals.tracking_iters += tr.iterations;
        pose = tr.world_from_cam;
        tracked = tr.tracked;
        uncertainty = tr.image_uncertainty;
        fst["tracking"] = {{"iterations", tr.iterations}, {"first_loss", tr.first_loss}, {"best_loss", tr.best_loss},
                           {"rays", tr.rays_used}, {"ms", dt * 1e3}};
      } else {
        fst["tracking"] = {{"iterations", 0},
                           {"handling", valid == 0 ? "no valid depth: constant-velocity pose" : "tracking disabled"}};
      }
      fst["uncertainty"] = uncertainty;
      last_uncertainty = uncertainty;
      // Co-visibility with every keyframe, after tracking (supp. A.3).
      std::vector<double> scores(kfs.size(), 0.0);
      if (valid > 0) {
        const auto pts = covisibility_points(frame, cam, pose, co, rng);
        scores = covisibility_scores(pts, cam, kfs, co);
      }
      double best_score = 0;
      for (double v : scores) best_score = std::max(best_score, v);
      fst["covisibility_best"] = best_score;

      bool mapped = false;
      auto run_map = [&](const char* type, Mapper& m, const std::vector<int>& window, int iterations) {
        const double t0 = now_s();
        const MapResult mr = m.run(field.get(), optimizer.get(), renderer, &kfs, window, &frame, &pose, false, cam,
                                   iterations, rng);
        const double dt = now_s() - t0;
        totals.mapping_s += dt;
        totals.mapping_iters += mr.iterations;
        json kf_frames = json::array();
        for (int k : window) kf_frames.push_back(kfs[k].frame_index);
        events.push_back({{"type", type}, {"keyframes", kf_frames}, {"iterations", mr.iterations}, {"ms", dt * 1e3},
                          {"first_loss", mr.first_loss}, {"last_loss", mr.last_loss},
                          {"poses_optimized", mr.poses_optimized}});
        // BA refined keyframe poses: write them back to the trajectory.
        for (int k : window) poses[kfs[k].frame_index] = kfs[k].world_from_cam;
        mapped = true;
      };
      const int local_iters = opt.mapping.iterations * opt.mapping.local_iteration_factor;
      if (use_local && tracked && uncertainty > opt.mapping.uncertainty_threshold) {
        run_map("local_ba", mapper, select_local_window(scores, opt.mapping.local_window), local_iters);
        totals.local_ba++;
      } else if (use_llco) {
        const LoopCandidate loop =
            detect_loop(scores, kfs, static_cast<int>(i), opt.mapping.loop_threshold, opt.mapping.loop_min_gap_frames);
        if (loop.found) {
          run_map("llco", mapper, loop_window(loop, kfs), local_iters);
          totals.llco++;
        }
      }
      if (i % static_cast<size_t>(opt.mapping.every) == 0) {
        std::vector<int> window;
        if (use_global || ba == "none") {
          for (size_t k = 0; k < kfs.size(); ++k) window.push_back(static_cast<int>(k));
        } else {
          window = select_local_window(scores, opt.mapping.local_window);
        }
        run_map(ba == "none" ? "mapping" : use_global ? "global_ba" : "local_mapping", ba == "none" ? map_only : mapper,
                window, opt.mapping.iterations);
        totals.global_ba++;
      }
      poses[i] = pose;
      pose_set[i] = 1;
      if (mapped) kfs.add(frame, pose, rng);
    }
    fst["events"] = events;
    fst["keyframes"] = kfs.size();
    fst["ms"] = (now_s() - t_frame) * 1e3;
    frame_stats.push_back(fst);

    if (opt.system.render_every > 0 && i % static_cast<size_t>(opt.system.render_every) == 0) {
      const render::RenderedImage img = renderer.render_image(*field, cam, poses[i]);
      s = write_renders(out_dir + "/renders", static_cast<int>(i), frame, img);
      if (!s) log_warning("renders: " + s.message());
    }
    const bool ckpt_now = opt.system.checkpoint_every > 0 && (i + 1) % opt.system.checkpoint_every == 0 &&
                          i + 1 < n_frames;
    if (ckpt_now) {
      s = checkpoint(i + 1);
      if (!s) return s;
    }
    if (control.on_frame) {
      FrameReport rep;
      rep.frame = static_cast<int>(i);
      rep.frames_total = static_cast<int>(n_frames);
      const double el = totals.elapsed_s + (now_s() - segment_start);
      rep.fps = el > 0 ? (i + 1) / el : 0;
      rep.uncertainty = last_uncertainty;
      for (const auto& e : events) rep.events += (rep.events.empty() ? "" : ",") + e["type"].get<std::string>();
      control.on_frame(rep);
    }
    if (control.stop_after_frames > 0 && static_cast<int>(i + 1) >= control.stop_after_frames) {
      return Status::Error("stopped after frame " + std::to_string(i) + " on request (stop_after_frames)");
    }
  }

  // Outputs: trajectories (Replica and TUM formats), mesh, stats.
  Trajectory traj;
  for (size_t i = 0; i < n_frames; ++i) traj.push_back(source.timestamp(i), poses[i]);
  if (!(s = write_trajectory(out_dir + "/traj.txt", traj, TrajectoryFormat::kReplica))) return s;
  traj.has_timestamps = true;
  if (!(s = write_trajectory(out_dir + "/traj_tum.txt", traj, TrajectoryFormat::kTum))) return s;
  double mesh_s = 0;
  if (opt.mesh.write) {
    const double t0 = now_s();
    MarchingCubesOptions mo;
    mo.voxel_m = opt.mesh.voxel_m;
    const field::SceneField<float>& f = *field;
    std::vector<float> sx, sy, sz;
    SdfBatchFn sdf = [&](const float* xyz, size_t n, float* out) {
      sx.resize(n);
      sy.resize(n);
      sz.resize(n);
      for (size_t k = 0; k < n; ++k) {
        sx[k] = xyz[3 * k];
        sy[k] = xyz[3 * k + 1];
        sz[k] = xyz[3 * k + 2];
      }
      f.query_sdf(sx.data(), sy.data(), sz.data(), static_cast<int64_t>(n), out);
    };
    std::vector<float> rgb_planar;
    ColorBatchFn color = [&](const float* xyz, size_t n, float* rgb) {
      sx.resize(n);
      sy.resize(n);
      sz.resize(n);
      rgb_planar.resize(3 * n);
      for (size_t k = 0; k < n; ++k) {
        sx[k] = xyz[3 * k];
        sy[k] = xyz[3 * k + 1];
        sz[k] = xyz[3 * k + 2];
      }
      f.query_color(sx.data(), sy.data(), sz.data(), static_cast<int64_t>(n), rgb_planar.data());
      for (size_t k = 0; k < n; ++k)
        for (int c = 0; c < 3; ++c) rgb[3 * k + c] = rgb_planar[c * n + k];
    };
    const auto& b = opt.system.bounds;
    MarchingCubesStats ms;
    const TriangleMesh mesh = marching_cubes(Vec3d(b[0], b[2], b[4]), Vec3d(b[1], b[3], b[5]), sdf, &color, mo, &ms);
    if (mesh.faces.empty()) log_warning("the reconstructed mesh is empty");
    else if (!(s = write_ply(out_dir + "/mesh.ply", mesh))) return s;
    mesh_s = now_s() - t0;
  }
  totals.elapsed_s += now_s() - segment_start;
  json stats;
  stats["version"] = UNISLAM_VERSION;
  stats["dataset"] = {{"type", source.type_name()}, {"root", source.summary().root}, {"frames", n_frames},
                      {"width", cam.width}, {"height", cam.height}};
  stats["label"] = opt.system.label.empty() ? opt.preset : opt.system.label;
  stats["preset"] = opt.preset;
  stats["family"] = opt.family;
  stats["seed"] = opt.system.seed;
  stats["threads"] = num_threads();
  stats["frames"] = frame_stats;
  json tot = totals.to_json();
  tot["frames"] = n_frames;
  tot["fps"] = totals.elapsed_s > 0 ? n_frames / totals.elapsed_s : 0.0;
  tot["total_minutes"] = totals.elapsed_s / 60.0;
  tot["tracking_ms_per_iteration"] = totals.tracking_iters ? 1e3 * totals.tracking_s / totals.tracking_iters : 0.0;
  tot["mapping_ms_per_iteration"] = totals.mapping_iters ? 1e3 * totals.mapping_s / totals.mapping_iters : 0.0;
  tot["tracking_iterations_per_frame"] = n_frames > 1 ? static_cast<double>(totals.tracking_iters) / (n_frames - 1) : 0.0;
  tot["mapping_iterations_per_frame"] = static_cast<double>(totals.mapping_iters) / n_frames;
  tot["parameter_count"] = field->num_params();
  tot["keyframes"] = kfs.size();
  tot["keyframe_bytes"] = kfs.memory_bytes();
  tot["peak_memory_bytes"] = peak_rss_bytes();
  tot["mesh_s"] = mesh_s;
  stats["totals"] = tot;
  if (!(s = write_json(out_dir + "/stats.json", stats))) return s;
  // Final checkpoint so that a finished run can be extended or inspected.
  return checkpoint(n_frames);
}

}  // namespace unislam
