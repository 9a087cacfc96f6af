// Stages, checkpoints and outputs of a SLAM run (see run_state.h).
#include "slam/system/run_state.h"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/log.h"
#include "core/parallel.h"
#include "core/trajectory.h"
#include "slam/mesh/marching_cubes.h"
#include "slam/system/slam_system.h"

namespace unislam::detail {
namespace fs = std::filesystem;

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

json Totals::to_json() const {
  return {{"tracking_s", tracking_s}, {"mapping_s", mapping_s}, {"tracking_iterations", tracking_iters},
          {"retracking_s", retracking_s}, {"retracking_iterations", retracking_iters},
          {"mapping_iterations", mapping_iters}, {"local_ba", local_ba}, {"llco", llco}, {"global_ba", global_ba},
          {"local_ba_triggers", local_ba_triggers}, {"llco_triggers", llco_triggers}, {"cooled_down", cooled_down},
          {"periodic_replaced", periodic_replaced}, {"max_mapping_iterations_per_frame", max_mapping_iters_frame},
          {"failed_frames", failed_frames}, {"no_depth_frames", no_depth_frames}, {"elapsed_s", elapsed_s}};
}

void Totals::from_json(const json& j) {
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
  retracking_s = j.value("retracking_s", 0.0);
  retracking_iters = j.value("retracking_iterations", int64_t{0});
  local_ba_triggers = j.value("local_ba_triggers", 0);
  llco_triggers = j.value("llco_triggers", 0);
  cooled_down = j.value("cooled_down", 0);
  periodic_replaced = j.value("periodic_replaced", 0);
  max_mapping_iters_frame = j.value("max_mapping_iterations_per_frame", int64_t{0});
}

namespace {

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

json rng_json(const Rng& rng) {
  const Rng::State rs = rng.state();
  json j;
  j["s"] = json::array();
  for (int k = 0; k < 4; ++k) j["s"].push_back(std::to_string(rs.s[k]));  // 64-bit words as strings
  j["has_spare"] = rs.has_spare;
  j["spare"] = rs.spare;
  return j;
}

void rng_from_json(const json& j, Rng* rng) {
  Rng::State rs;
  for (int k = 0; k < 4; ++k) rs.s[k] = std::stoull(j.at("s").at(k).get<std::string>());
  rs.has_spare = j.at("has_spare").get<bool>();
  rs.spare = j.at("spare").get<double>();
  rng->set_state(rs);
}

int64_t peak_rss_bytes() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<int64_t>(ru.ru_maxrss) * 1024;
}

Status write_json(const std::string& path, const json& j) { return write_file_atomic(path, j.dump(1) + "\n"); }

// renders/color/frameNNNNNN.png is the rendered colour alone (what `unislam eval render` pairs
// with the dataset's frames by number); compare/ puts it beside the input for people, depth/
// the rendered depth beside the input depth (jet, 0 to the input's largest depth);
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
  // Rendered depth beside the input depth, one colour scale [0, the input's largest depth].
  float max_depth = 0;
  for (float d : input.depth_m.data)
    if (std::isfinite(d)) max_depth = std::max(max_depth, d);
  ImageF depths(img.depth.width * 2, img.depth.height, 1);
  for (int y = 0; y < img.depth.height; ++y)
    for (int x = 0; x < img.depth.width; ++x) {
      depths.at(x, y) = img.depth.at(x, y);
      depths.at(x + img.depth.width, y) = input.depth_m.at(x, y);
    }
  if (!(s = write_rgb8(dir + "/depth/" + name + ".png", colorize(depths, 0.0f, max_depth > 0 ? max_depth : 1.0f))))
    return s;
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

// The mapping stream's seed differs from the tracking stream's so that the threaded loop's two
// threads draw independent rays; the synchronous loop uses the one stream throughout.
constexpr uint64_t kMapperStreamSalt = 0x6D61707065727273ull;  // "mapperrs"

}  // namespace

RunState::RunState(const SlamOptions& opt, const FrameSource& source, std::string out_dir)
    : opt_(opt),
      source_(source),
      cam_(source.camera()),
      out_dir_(std::move(out_dir)),
      ckpt_dir_(out_dir_ + "/checkpoint"),
      kfs_(opt.mapping.keyframe_pixel_fraction),
      rng_(opt.system.seed),
      mapper_rng_(opt.system.seed ^ kMapperStreamSalt),
      renderer_(opt.render),
      tracker_(opt.tracking),
      retracker_(opt.tracking),
      mapper_(opt.mapping, opt.mapping.optimize_keyframe_poses && opt.mapping.ba != BaStrategy::kNone),
      map_only_(opt.mapping, /*optimize_poses=*/false) {
  n_frames_ = opt_.system.max_frames > 0 ? std::min<size_t>(source.size(), opt_.system.max_frames) : source.size();
  oc_.grids.lr = opt_.mapping.lr_grid;
  oc_.decoders.lr = opt_.mapping.lr_decoder;
  oc_.beta.lr = opt_.mapping.lr_decoder;
  oc_.learn_beta = opt_.render.learn_beta;
  poses_.assign(n_frames_, SE3d::Identity());
  segment_start_ = now_s();
}

field::SceneFieldConfig RunState::field_config(const std::vector<double>& b) const {
  field::SceneFieldConfig fc;
  static_cast<field::FieldOptions&>(fc) = opt_.field;
  fc.bounds_min_m = {b[0], b[2], b[4]};
  fc.bounds_max_m = {b[1], b[3], b[5]};
  fc.truncation_m = opt_.render.truncation_m;
  fc.beta_init = opt_.render.beta_init;
  return fc;
}

Status RunState::load_checkpoint() {
  if (!fs::exists(ckpt_dir_ + "/state.json")) return Status::Ok();
  auto text = read_file(ckpt_dir_ + "/state.json");
  if (!text) return text.status();
  try {
    const json st = json::parse(*text);
    start_ = st.at("next_frame").get<size_t>();
    opt_.system.bounds = st.at("bounds").get<std::vector<double>>();
    if (st.at("rng").is_array()) {  // version 1 checkpoints: the words, spare beside them
      json old;
      old["s"] = st.at("rng");
      old["has_spare"] = st.at("rng_has_spare");
      old["spare"] = st.at("rng_spare");
      rng_from_json(old, &rng_);
    } else {
      rng_from_json(st.at("rng"), &rng_);
    }
    if (st.contains("rng_mapper")) rng_from_json(st.at("rng_mapper"), &mapper_rng_);
    last_uncertainty_ = st.value("last_uncertainty", 0.0);
    schedule_history_.last_local_ba_frame = st.value("last_local_ba_frame", int64_t{-1});
    schedule_history_.last_llco_frame = st.value("last_llco_frame", int64_t{-1});
    size_t k = 0;
    for (const auto& p : st.at("poses")) {
      if (k >= poses_.size()) break;
      poses_[k++] = pose_from_json(p);
    }
    frame_stats_ = st.at("frames");
    totals_.from_json(st.at("totals"));
    field_ = std::make_unique<field::SceneField<float>>(field_config(opt_.system.bounds), opt_.system.seed);
    optimizer_ = std::make_unique<field::FieldOptimizer<float>>(*field_, oc_);
    Status s = field::load_field_state(ckpt_dir_ + "/" + st.at("field_file").get<std::string>(), field_.get(),
                                       optimizer_.get());
    if (!s) return s;
    const std::string kpath = ckpt_dir_ + "/" + st.at("keyframes_file").get<std::string>();
    auto kdata = read_file(kpath);
    if (!kdata) return kdata.status();
    if (!(s = deserialize_keyframes(*kdata, kpath, &kfs_))) return s;
    log_info("resuming " + out_dir_ + " at frame " + std::to_string(start_));
  } catch (const std::exception& e) {
    return error_at(ckpt_dir_ + "/state.json", std::string("unreadable checkpoint: ") + e.what());
  }
  return Status::Ok();
}

Status RunState::write_config() const { return write_file_atomic(out_dir_ + "/config.resolved.yaml", options_to_yaml(opt_)); }

void RunState::set_pose(size_t i, const SE3d& p) {
  std::lock_guard<std::mutex> lock(poses_mu_);
  poses_[i] = p;
}

SE3d RunState::pose(size_t i) const {
  std::lock_guard<std::mutex> lock(poses_mu_);
  return poses_[i];
}

std::vector<SE3d> RunState::poses_before(size_t n) const {
  std::lock_guard<std::mutex> lock(poses_mu_);
  return std::vector<SE3d>(poses_.begin(), poses_.begin() + std::min(n, poses_.size()));
}

SE3d RunState::predict(size_t i) const {
  std::lock_guard<std::mutex> lock(poses_mu_);
  if (i == 0) return SE3d::Identity();
  if (i >= 2 && opt_.tracking.constant_velocity) return constant_velocity(poses_[i - 2], poses_[i - 1]);
  return poses_[i - 1];
}

render::Renderer<float> RunState::make_renderer() const { return render::Renderer<float>(opt_.render); }

Status RunState::initialise(size_t i, const RgbdFrame& frame, json* fst) {
  // First frame: ground-truth pose when the dataset has one (algorithm box), else identity.
  const GtPose gt = source_.gt_pose(i);
  const size_t valid = frame.valid_depth_count();
  (*fst)["valid_depth_fraction"] = static_cast<double>(valid) / std::max<size_t>(1, frame.depth_m.pixel_count());
  if (valid == 0) totals_.no_depth_frames++;
  SE3d pose0 = gt.present && gt.valid ? gt.world_from_cam : SE3d::Identity();
  if (opt_.system.bounds.empty()) {
    if (!source_.summary().bounds_path.empty()) {
      auto b = read_bounds_json(source_.summary().bounds_path);
      if (!b) return b.status();
      opt_.system.bounds = *b;
    } else {
      opt_.system.bounds = estimate_bounds(frame, cam_, pose0, opt_.system.bounds_margin_m);
      char margin[32];
      std::snprintf(margin, sizeof(margin), "%.2f", opt_.system.bounds_margin_m);
      log_warning(std::string("no scene bounds in the config (system.bounds) or the dataset (bounds.json): "
                              "estimated from the first frame with a ") + margin + " m margin");
    }
    Status s = write_config();
    if (!s) return s;
  }
  field_ = std::make_unique<field::SceneField<float>>(field_config(opt_.system.bounds), opt_.system.seed);
  optimizer_ = std::make_unique<field::FieldOptimizer<float>>(*field_, oc_);
  const double t0 = now_s();
  const MapResult mr = map_only_.run(field_.get(), optimizer_.get(), renderer_, &kfs_, {}, &frame, &pose0, true, cam_,
                                     opt_.mapping.first_frame_iterations, rng_);
  const double dt = now_s() - t0;
  totals_.mapping_s += dt;
  totals_.mapping_iters += mr.iterations;
  json events = json::array();
  events.push_back({{"type", "init"}, {"iterations", mr.iterations}, {"ms", dt * 1e3},
                    {"first_loss", mr.first_loss}, {"last_loss", mr.last_loss}});
  kfs_.add(frame, pose0, rng_);
  set_pose(i, pose0);
  (*fst)["events"] = events;
  (*fst)["keyframes"] = kfs_.size();
  return Status::Ok();
}

TrackOutcome RunState::track(size_t i, const RgbdFrame& frame, const field::SceneField<float>& field,
                             render::Renderer<float>& renderer, Rng& rng, json* fst, const SE3d* predicted_in) {
  TrackOutcome out;
  const SE3d predicted = predicted_in ? *predicted_in : predict(i);
  out.pose = predicted;
  out.uncertainty = last_uncertainty_;
  out.valid_depth = frame.valid_depth_count();
  (*fst)["valid_depth_fraction"] =
      static_cast<double>(out.valid_depth) / std::max<size_t>(1, frame.depth_m.pixel_count());
  if (out.valid_depth == 0) totals_.no_depth_frames++;
  if (opt_.tracking.enabled && out.valid_depth > 0) {
    const double t0 = now_s();
    const TrackResult tr = tracker_.track(field, renderer, frame, cam_, predicted, rng);
    const double dt = now_s() - t0;
    totals_.tracking_s += dt;
    totals_.tracking_iters += tr.iterations;
    out.pose = tr.world_from_cam;
    out.tracked = tr.tracked;
    out.uncertainty = tr.image_uncertainty;
    (*fst)["tracking"] = {{"iterations", tr.iterations}, {"first_loss", tr.first_loss}, {"best_loss", tr.best_loss},
                          {"rays", tr.rays_used}, {"ms", dt * 1e3}};
  } else {
    (*fst)["tracking"] = {{"iterations", 0},
                          {"handling", out.valid_depth == 0 ? "no valid depth: constant-velocity pose"
                                                            : "tracking disabled"}};
  }
  (*fst)["uncertainty"] = out.uncertainty;
  last_uncertainty_ = out.uncertainty;
  set_pose(i, out.pose);
  return out;
}

void RunState::record_failed_frame(size_t i, const std::string& why, json* fst) {
  log_warning("frame " + std::to_string(i) + ": " + why + " (skipped, constant-velocity pose)");
  (*fst)["error"] = why;
  (*fst)["handling"] = "skipped with the constant-velocity pose";
  set_pose(i, predict(i));
  totals_.failed_frames++;
}

json RunState::map(size_t i, const RgbdFrame& frame, const TrackOutcome& tracked_in, Rng& rng, json* fst,
                   bool retrack) {
  json events = json::array();
  TrackOutcome tracked = tracked_in;
  if (retrack && tracked.tracked) {
    const double t0 = now_s();
    const TrackResult tr = retracker_.track(*field_, renderer_, frame, cam_, tracked.pose, rng);
    const double dt = now_s() - t0;
    totals_.retracking_s += dt;
    totals_.retracking_iters += tr.iterations;
    if (tr.tracked) {
      tracked.pose = tr.world_from_cam;
      tracked.uncertainty = tr.image_uncertainty;
      set_pose(i, tracked.pose);
    }
    (*fst)["retracking"] = {{"iterations", tr.iterations}, {"first_loss", tr.first_loss}, {"best_loss", tr.best_loss},
                            {"ms", dt * 1e3}};
    (*fst)["uncertainty_at_tracking"] = tracked_in.uncertainty;
    (*fst)["uncertainty"] = tracked.uncertainty;
  }
  SE3d pose = tracked.pose;
  // Co-visibility with every keyframe, after tracking (supp. A.3).
  std::vector<double> scores(kfs_.size(), 0.0);
  if (tracked.valid_depth > 0) {
    const auto pts = covisibility_points(frame, cam_, pose, opt_.mapping.covisibility, rng);
    scores = covisibility_scores(pts, cam_, kfs_, opt_.mapping.covisibility);
  }
  double best_score = 0;
  for (double v : scores) best_score = std::max(best_score, v);
  (*fst)["covisibility_best"] = best_score;

  bool mapped = false;
  auto run_map = [&](const char* type, Mapper& m, const std::vector<int>& window, int iterations) {
    const double t0 = now_s();
    const MapResult mr =
        m.run(field_.get(), optimizer_.get(), renderer_, &kfs_, window, &frame, &pose, false, cam_, iterations, rng);
    const double dt = now_s() - t0;
    totals_.mapping_s += dt;
    totals_.mapping_iters += mr.iterations;
    json kf_frames = json::array();
    for (int k : window) kf_frames.push_back(kfs_[k].frame_index);
    events.push_back({{"type", type}, {"keyframes", kf_frames}, {"iterations", mr.iterations}, {"ms", dt * 1e3},
                      {"first_loss", mr.first_loss}, {"last_loss", mr.last_loss},
                      {"poses_optimized", mr.poses_optimized}});
    // BA refined keyframe poses: write them back to the trajectory.
    for (int k : window) set_pose(kfs_[k].frame_index, kfs_[k].world_from_cam);
    mapped = true;
  };
  const int local_iters = opt_.mapping.iterations * opt_.mapping.local_iteration_factor;
  const bool uncertain = tracked.tracked && tracked.uncertainty > opt_.mapping.uncertainty_threshold;
  const LoopCandidate loop = uses_llco(opt_.mapping.ba) ? detect_loop(scores, kfs_, static_cast<int>(i), opt_.mapping.loop_threshold,
                                                     opt_.mapping.loop_min_gap_frames)
                                       : LoopCandidate{};
  const FrameSchedule plan =
      schedule_frame(opt_.mapping, static_cast<int64_t>(i), uncertain, loop.found, &schedule_history_);
  totals_.local_ba_triggers += plan.local_ba_triggered;
  totals_.llco_triggers += plan.llco_triggered;
  totals_.cooled_down += plan.cooled_down;
  totals_.periodic_replaced += plan.periodic_replaced;
  if (plan.cooled_down) (*fst)["cooled_down"] = plan.local_ba_triggered ? "local_ba" : "llco";
  if (plan.extra == ExtraMapping::kLocalBa) {
    run_map("local_ba", mapper_, select_local_window(scores, opt_.mapping.local_window), local_iters);
    totals_.local_ba++;
  } else if (plan.extra == ExtraMapping::kLlco) {
    run_map("llco", mapper_, loop_window(loop, kfs_), local_iters);
    totals_.llco++;
  }
  if (plan.periodic_replaced) (*fst)["periodic_replaced"] = true;

  if (plan.periodic) {
    const BaStrategy ba = opt_.mapping.ba;
    std::vector<int> window;
    if (uses_global_ba(ba) || ba == BaStrategy::kNone) {
      for (size_t k = 0; k < kfs_.size(); ++k) window.push_back(static_cast<int>(k));
    } else {
      window = select_local_window(scores, opt_.mapping.local_window);
    }
    run_map(ba == BaStrategy::kNone ? "mapping" : uses_global_ba(ba) ? "global_ba" : "local_mapping",
            ba == BaStrategy::kNone ? map_only_ : mapper_,
            window, opt_.mapping.iterations);
    totals_.global_ba++;
  }
  // The current frame's pose as mapping refined it (unchanged when nothing was mapped).
  if (mapped) {
    set_pose(i, pose);
    kfs_.add(frame, pose, rng);
  }
  int64_t frame_iters = 0;
  for (const auto& e : events) frame_iters += e.value("iterations", int64_t{0});
  totals_.max_mapping_iters_frame = std::max(totals_.max_mapping_iters_frame, frame_iters);
  (*fst)["events"] = events;
  (*fst)["keyframes"] = kfs_.size();
  return events;
}

void RunState::maybe_render(size_t i, const RgbdFrame& frame) {
  if (opt_.system.render_every <= 0 || i % static_cast<size_t>(opt_.system.render_every) != 0) return;
  const render::RenderedImage img = renderer_.render_image(*field_, cam_, pose(i));
  const Status s = write_renders(out_dir_ + "/renders", static_cast<int>(i), frame, img);
  if (!s) log_warning("renders: " + s.message());
}

Status RunState::checkpoint(size_t next_frame) {
  Status st = ensure_dir(ckpt_dir_);
  if (!st) return st;
  char tag[32];
  std::snprintf(tag, sizeof(tag), "%06zu", next_frame);
  const std::string field_file = std::string("field_") + tag + ".bin";
  const std::string kf_file = std::string("keyframes_") + tag + ".bin";
  const std::string tmp = temp_path_for(ckpt_dir_ + "/" + field_file);
  st = field::save_field_state(tmp, *field_, optimizer_.get());
  if (!st) return st;
  if (!(st = commit_temp(tmp, ckpt_dir_ + "/" + field_file))) return st;
  if (!(st = write_file_atomic(ckpt_dir_ + "/" + kf_file, serialize_keyframes(kfs_)))) return st;
  json j;
  j["version"] = 2;
  j["next_frame"] = next_frame;
  j["bounds"] = opt_.system.bounds;
  j["rng"] = rng_json(rng_);
  j["rng_mapper"] = rng_json(mapper_rng_);
  j["last_uncertainty"] = last_uncertainty_;
  j["last_local_ba_frame"] = schedule_history_.last_local_ba_frame;
  j["last_llco_frame"] = schedule_history_.last_llco_frame;
  j["poses"] = json::array();
  for (size_t i = 0; i < next_frame; ++i) j["poses"].push_back(pose_json(pose(i)));
  j["frames"] = frame_stats_;
  Totals t = totals_;
  t.elapsed_s = elapsed_s();
  j["totals"] = t.to_json();
  j["field_file"] = field_file;
  j["keyframes_file"] = kf_file;
  // The manifest is the commit point: written last, atomically; older files removed after.
  if (!(st = write_json(ckpt_dir_ + "/state.json", j))) return st;
  for (const auto& e : fs::directory_iterator(ckpt_dir_)) {
    const std::string name = e.path().filename().string();
    if ((name.rfind("field_", 0) == 0 || name.rfind("keyframes_", 0) == 0) && name != field_file && name != kf_file)
      fs::remove(e.path());
  }
  return Status::Ok();
}

Status RunState::finish() {
  Status s;
  const double loop_elapsed = elapsed_s();  // tracking and mapping of every frame (the paper's FPS)
  // Trajectories (Replica and TUM formats).
  Trajectory traj;
  for (size_t i = 0; i < n_frames_; ++i) traj.push_back(source_.timestamp(i), pose(i));
  if (!(s = write_trajectory(out_dir_ + "/traj.txt", traj, TrajectoryFormat::kReplica))) return s;
  traj.has_timestamps = true;
  if (!(s = write_trajectory(out_dir_ + "/traj_tum.txt", traj, TrajectoryFormat::kTum))) return s;
  double mesh_s = 0;
  if (opt_.mesh.write) {
    const double t0 = now_s();
    MarchingCubesOptions mo;
    mo.voxel_m = opt_.mesh.voxel_m;
    const field::SceneField<float>& f = *field_;
    std::vector<float> sx, sy, sz;
    auto split = [&](const float* xyz, size_t n) {
      sx.resize(n);
      sy.resize(n);
      sz.resize(n);
      for (size_t k = 0; k < n; ++k) {
        sx[k] = xyz[3 * k];
        sy[k] = xyz[3 * k + 1];
        sz[k] = xyz[3 * k + 2];
      }
    };
    SdfBatchFn sdf = [&](const float* xyz, size_t n, float* out) {
      split(xyz, n);
      f.query_sdf(sx.data(), sy.data(), sz.data(), static_cast<int64_t>(n), out);
    };
    std::vector<float> rgb_planar;
    ColorBatchFn color = [&](const float* xyz, size_t n, float* rgb) {
      split(xyz, n);
      rgb_planar.resize(3 * n);
      f.query_color(sx.data(), sy.data(), sz.data(), static_cast<int64_t>(n), rgb_planar.data());
      for (size_t k = 0; k < n; ++k)
        for (int c = 0; c < 3; ++c) rgb[3 * k + c] = rgb_planar[c * n + k];
    };
    const auto& b = opt_.mesh.bounds.empty() ? opt_.system.bounds : opt_.mesh.bounds;
    MarchingCubesStats ms;
    const TriangleMesh mesh = marching_cubes(Vec3d(b[0], b[2], b[4]), Vec3d(b[1], b[3], b[5]), sdf, &color, mo, &ms);
    if (mesh.faces.empty()) log_warning("the reconstructed mesh is empty");
    else if (!(s = write_ply(out_dir_ + "/mesh.ply", mesh))) return s;
    mesh_s = now_s() - t0;
  }
  const double elapsed = elapsed_s();
  json stats;
  stats["version"] = UNISLAM_VERSION;
  stats["dataset"] = {{"type", source_.type_name()}, {"root", source_.summary().root}, {"frames", n_frames_},
                      {"width", cam_.width}, {"height", cam_.height}};
  stats["label"] = opt_.system.label.empty() ? std::string(to_string(opt_.preset)) : opt_.system.label;
  stats["preset"] = to_string(opt_.preset);
  stats["family"] = to_string(opt_.family);
  stats["mode"] = to_string(opt_.system.mode);
  stats["seed"] = opt_.system.seed;
  stats["threads"] = num_threads();
  stats["frames"] = frame_stats_;
  json tot = totals_.to_json();
  tot["elapsed_s"] = elapsed;
  tot["loop_s"] = loop_elapsed;
  tot["frames"] = n_frames_;
  tot["fps"] = loop_elapsed > 0 ? n_frames_ / loop_elapsed : 0.0;
  tot["fps_with_outputs"] = elapsed > 0 ? n_frames_ / elapsed : 0.0;  // + mesh, trajectories
  tot["total_minutes"] = elapsed / 60.0;
  tot["tracking_ms_per_iteration"] = totals_.tracking_iters ? 1e3 * totals_.tracking_s / totals_.tracking_iters : 0.0;
  tot["mapping_ms_per_iteration"] = totals_.mapping_iters ? 1e3 * totals_.mapping_s / totals_.mapping_iters : 0.0;
  tot["tracking_iterations_per_frame"] =
      n_frames_ > 1 ? static_cast<double>(totals_.tracking_iters) / (n_frames_ - 1) : 0.0;
  tot["mapping_iterations_per_frame"] = static_cast<double>(totals_.mapping_iters) / n_frames_;
  tot["parameter_count"] = field_->num_params();
  tot["keyframes"] = kfs_.size();
  tot["keyframe_bytes"] = kfs_.memory_bytes();
  tot["peak_memory_bytes"] = peak_rss_bytes();
  tot["mesh_s"] = mesh_s;
  stats["totals"] = tot;
  if (!(s = write_json(out_dir_ + "/stats.json", stats))) return s;
  // Final checkpoint so that a finished run can be extended or inspected.
  return checkpoint(n_frames_);
}

}  // namespace unislam::detail
