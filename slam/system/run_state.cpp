// Stages, checkpoints and outputs of a SLAM run (see run_state.h).
#include "slam/system/run_state.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "core/build_info.h"
#include "core/fileutil.h"
#include "core/log.h"
#include "core/parallel.h"
#include "datasets/replica.h"
#include "slam/mapping/moving_mask.h"
#include "slam/system/checkpoint.h"
#include "slam/system/run_outputs.h"
#include "slam/system/slam_system.h"

namespace unislam::detail {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

namespace {

// Bounds from the first frame's valid depth with a margin (docs/slam.md: configs give bounds;
// this is the fallback, with a warning).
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

// The mapping stream's seed differs from the tracking stream's so that the threaded loop's two
// threads draw independent rays; the synchronous loop uses the one stream throughout.
constexpr uint64_t kMapperStreamSalt = 0x6D61707065727273ull;  // "mapperrs"

}  // namespace

RunState::RunState(const SlamOptions& opt, const FrameSource& source, std::string out_dir, RunFingerprint fingerprint)
    : opt_(opt),
      source_(source),
      cam_(source.camera()),
      out_dir_(std::move(out_dir)),
      ckpt_dir_(out_dir_ + "/checkpoint"),
      fingerprint_(std::move(fingerprint)),
      kfs_(opt.mapping.keyframe_pixel_fraction),
      rng_(opt.system.seed),
      mapper_rng_(opt.system.seed ^ kMapperStreamSalt),
      renderer_(opt.render),
      tracker_(opt.tracking, opt.mapping.uncertainty_threshold),
      retracker_(opt.tracking, opt.mapping.uncertainty_threshold),
      mapper_(opt.mapping, opt.mapping.optimize_keyframe_poses && opt.mapping.ba != BaStrategy::kNone),
      map_only_(opt.mapping, /*optimize_poses=*/false) {
  n_frames_ = opt_.system.max_frames > 0 ? std::min<size_t>(source.size(), opt_.system.max_frames) : source.size();
  oc_.grids.lr = opt_.mapping.lr_grid;
  oc_.decoders.lr = opt_.mapping.lr_decoder;
  oc_.beta.lr = opt_.mapping.lr_decoder;
  oc_.learn_beta = opt_.render.learn_beta;
  if (opt_.mapping.field_optimizer == FieldOptimizerMode::kPerCall) oc_.use_per_call_adam();
  oc_.dense_grids = opt_.mapping.dense_grid_adam;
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
  auto c = read_checkpoint(ckpt_dir_, uses_global_ba(opt_.mapping.ba));
  if (!c) return c.status();
  const std::string state = ckpt_dir_ + "/state.json";
  if (c->version < 5)
    log_warning(state + ": checkpoint version " + std::to_string(c->version) +
                " has no checksums for state.json and the keyframes file; resuming without checking them");
  if (c->fingerprint.empty()) {
    log_warning(state + ": checkpoint version " + std::to_string(c->version) +
                " has no fingerprint; resuming without checking that the options and data are the same");
  } else if (const auto diff = fingerprint_differences(c->fingerprint, fingerprint_); !diff.empty()) {
    std::string list;
    for (const std::string& d : diff) list += (list.empty() ? "" : "; ") + d;
    return error_at(state, "the checkpoint belongs to a run with other options or data, so --resume would mix two "
                           "runs: " + list + " (the checkpoint's options are in " + out_dir_ +
                           "/config.resolved.yaml; pass --overwrite to start again)");
  }
  if (c->next_frame > n_frames_)
    return error_at(state, "the checkpoint is at frame " + std::to_string(c->next_frame) + ", past the " +
                               std::to_string(n_frames_) + " frames of this run (--frames, system.max_frames)");
  start_ = c->next_frame;
  opt_.system.bounds = c->bounds;
  rng_.set_state(c->rng);
  if (c->rng_mapper) mapper_rng_.set_state(*c->rng_mapper);
  last_uncertainty_ = c->last_uncertainty;
  schedule_history_ = c->schedule;
  // Poses past this run's frames (a checkpoint of a longer run) are not needed.
  std::copy_n(c->poses.begin(), std::min(c->poses.size(), poses_.size()), poses_.begin());
  frame_stats_ = std::move(c->frames);
  totals_ = c->totals;
  const field::SceneFieldConfig fc = field_config(opt_.system.bounds);
  // What depends on the box (the tri-plane's size) is checked only now that the box is known.
  if (Status s = fc.Check(); !s) return Status::Error("the field of this scene box (system.bounds) cannot be built: " + s.message());
  field_ = std::make_unique<field::SceneField<float>>(fc, opt_.system.seed);
  optimizer_ = std::make_unique<field::FieldOptimizer<float>>(*field_, oc_);
  Status s = read_checkpoint_data(ckpt_dir_, *c, field_.get(), optimizer_.get(), &kfs_);
  if (!s) return s;
  log_info("resuming " + out_dir_ + " at frame " + std::to_string(start_));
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

Status RunState::initialise(size_t i, const RgbdFrame& frame, FrameStats* fst) {
  // First frame: ground-truth pose when the dataset has one (algorithm box), else identity.
  const GtPose gt = source_.gt_pose(i);
  const size_t valid = frame.valid_depth_count();
  fst->valid_depth_fraction = static_cast<double>(valid) / std::max<size_t>(1, frame.depth_m.pixel_count());
  if (valid == 0) totals_.no_depth_frames++;
  SE3d pose0 = gt.present && gt.valid ? gt.world_from_cam : SE3d::Identity();
  if (opt_.tracking.use_ground_truth && !source_.has_ground_truth())
    return Status::Error(source_.summary().root + ": tracking.use_ground_truth needs ground-truth poses, and this "
                         "dataset has none");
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
  const field::SceneFieldConfig fc = field_config(opt_.system.bounds);
  // What depends on the box (the tri-plane's size) is checked only now that the box is known.
  if (Status s = fc.Check(); !s) return Status::Error("the field of this scene box (system.bounds) cannot be built: " + s.message());
  field_ = std::make_unique<field::SceneField<float>>(fc, opt_.system.seed);
  optimizer_ = std::make_unique<field::FieldOptimizer<float>>(*field_, oc_);
  MapRequest request;
  request.current = &frame;
  request.world_from_current = pose0;
  request.fix_current_pose = true;  // the first pose fixes the map's frame
  request.iterations = opt_.mapping.first_frame_iterations;
  count(run_mapping(MappingEventType::kInit, request, rng_, i), fst);
  kfs_.add(frame, pose0, rng_);
  set_pose(i, pose0);
  if (opt_.tracking.init == "icp") remember_pyramid(i, make_depth_pyramid(frame.depth_m, cam_, opt_.tracking.icp));
  fst->keyframes = kfs_.size();
  fst->field_beta = field_->beta();
  return Status::Ok();
}

const DepthPyramid* RunState::previous_pyramid(size_t i) {
  if (i == 0) return nullptr;
  if (prev_pyramid_index_ != static_cast<int64_t>(i) - 1) {
    // Not the frame tracked just before (a resumed run, or a frame that could not be read):
    // read it again, so that a resumed run starts frame i from the same reference.
    auto fr = source_.frame(i - 1);
    if (!fr) return nullptr;
    prev_pyramid_ = make_depth_pyramid(fr->depth_m, cam_, opt_.tracking.icp);
    prev_pyramid_index_ = static_cast<int64_t>(i) - 1;
  }
  return &prev_pyramid_;
}

void RunState::remember_pyramid(size_t i, DepthPyramid pyramid) {
  prev_pyramid_ = std::move(pyramid);
  prev_pyramid_index_ = static_cast<int64_t>(i);
}

namespace {

// The start's ICP record and the hint it gives the tracker.
void record_icp(const DepthIcpResult& icp, const SE3d& predicted, TrackingStats* ts) {
  IcpStats& c = ts->icp.emplace();
  c.valid = icp.valid;
  c.iterations = icp.iterations;
  c.inlier_fraction = icp.inlier_fraction;
  c.rmse_m = icp.rmse_m;
  c.shift_m = translation_between(predicted, icp.world_from_cam);
  c.shift_deg = rotation_angle_between(predicted, icp.world_from_cam) * 180.0 / M_PI;
}

}  // namespace

RunState::StartChoice RunState::choose_start(size_t i, const RgbdFrame& frame, const field::SceneField<float>& field,
                                             render::Renderer<float>& renderer, Rng& rng, const SE3d& predicted,
                                             const SE3d& previous, DepthPyramid* pyramid, TrackingStats* ts_out) {
  const TrackingOptions& to = opt_.tracking;
  TrackingStats& ts = *ts_out;
  StartChoice sc;
  // Frame 1 has no constant-velocity prediction (predict()): more iterations cover the motion.
  sc.hints.without_velocity = i == 1 && to.constant_velocity;
  // The start (tracking.init): the prediction, or ICP of the depth against the previous frame's.
  sc.start = predicted;
  ts.start = i >= 2 && to.constant_velocity ? "velocity" : "previous";
  if (to.init != "icp") return sc;
  *pyramid = make_depth_pyramid(frame.depth_m, cam_, to.icp);
  const DepthPyramid* ref = previous_pyramid(i);
  if (!ref) return sc;
  const DepthIcpResult icp = align_depth_icp(*pyramid, *ref, previous, predicted, to.icp);
  record_icp(icp, predicted, &ts);
  const bool moved = (to.icp_min_shift_m <= 0 && to.icp_min_shift_deg <= 0) ||
                     (to.icp_min_shift_m > 0 && ts.icp->shift_m > to.icp_min_shift_m) ||
                     (to.icp_min_shift_deg > 0 && ts.icp->shift_deg > to.icp_min_shift_deg);
  if (!icp.valid || !moved) return sc;
  sc.icp = icp.world_from_cam;
  // The map decides between the two starts: the one with the lower tracking loss on the same rays
  // (frame-to-frame ICP drifts where the geometry constrains it weakly, and the prediction misses
  // fast motion).
  const std::vector<double> l = tracker_.start_losses(field, renderer, frame, cam_, {predicted, *sc.icp}, rng);
  ts.icp->loss = std::isfinite(l[1]) ? l[1] : -1.0;  // -1: no loss term there
  ts.icp->velocity_loss = std::isfinite(l[0]) ? l[0] : -1.0;
  if (l[1] < l[0]) {
    sc.start = *sc.icp;
    ts.start = "icp";
    sc.hints.large_motion = to.large_motion_m > 0 && ts.icp->shift_m > to.large_motion_m;
    totals_.icp_starts++;
  }
  return sc;
}

void RunState::recover(size_t i, const RgbdFrame& frame, const field::SceneField<float>& field,
                       render::Renderer<float>& renderer, Rng& rng, const StartChoice& sc, const SE3d& predicted,
                       const SE3d& previous, TrackResult* tr_io, SE3d* tr_start, TrackingStats* ts) {
  const TrackingOptions& to = opt_.tracking;
  TrackResult& tr = *tr_io;
  // Every start again, the first one included (now with the raised budget); the lowest loss wins.
  std::vector<std::pair<const char*, SE3d>> starts{{"previous", previous}};
  if (i >= 2 && to.constant_velocity) starts.emplace_back("velocity", predicted);
  if (sc.icp) starts.emplace_back("icp", *sc.icp);
  for (const auto& [name, s0] : starts) {
    TrackResult again = tracker_.track(field, renderer, frame, cam_, s0, rng, sc.hints, /*escalated=*/true);
    tr.rays_drawn += again.rays_drawn;  // the work of every attempt is counted
    tr.masked_rays += again.masked_rays;
    const int before = tr.iterations;
    if (again.tracked && again.best_loss < tr.best_loss) {
      again.iterations += before;
      again.rays_drawn = tr.rays_drawn;
      again.masked_rays = tr.masked_rays;
      tr = again;
      *tr_start = s0;
      ts->start = name;
    } else {
      tr.iterations += again.iterations;
    }
  }
  const bool recovered = tr.median_depth_residual_m <= to.recover_residual_m;
  ts->recovery = recovered ? "recovered" : "failed";
  (recovered ? totals_.recovered_frames : totals_.unrecovered_frames)++;
}

TrackOutcome RunState::track(size_t i, const RgbdFrame& frame, const field::SceneField<float>& field,
                             render::Renderer<float>& renderer, Rng& rng, FrameStats* fst, const SE3d* predicted_in,
                             const SE3d* previous_in) {
  TrackOutcome out;
  const SE3d predicted = predicted_in ? *predicted_in : predict(i);
  const SE3d previous = previous_in ? *previous_in : (i > 0 ? pose(i - 1) : SE3d::Identity());
  out.pose = predicted;
  out.uncertainty = last_uncertainty_;
  out.valid_depth = frame.valid_depth_count();
  fst->valid_depth_fraction = static_cast<double>(out.valid_depth) / std::max<size_t>(1, frame.depth_m.pixel_count());
  if (out.valid_depth == 0) totals_.no_depth_frames++;
  const TrackingOptions& to = opt_.tracking;
  DepthPyramid pyramid;  // this frame's, the next frame's ICP reference
  if (to.use_ground_truth) {
    // Perfect poses (an upper bound, beyond the paper): the frame is not tracked. The dataset has
    // ground truth (checked on frame 0); a frame without a valid pose keeps the prediction.
    const GtPose gt = source_.gt_pose(i);
    TrackingStats ts;
    if (gt.present && gt.valid) {
      out.pose = gt.world_from_cam;
      ts.handling = "ground-truth pose (tracking.use_ground_truth)";
    } else {
      ts.handling = "no valid ground-truth pose: constant-velocity pose";
    }
    fst->tracking = ts;
  } else if (to.enabled && out.valid_depth > 0) {
    const double t0 = now_s();
    TrackingStats ts;
    const StartChoice sc = choose_start(i, frame, field, renderer, rng, predicted, previous, &pyramid, &ts);
    TrackResult tr = tracker_.track(field, renderer, frame, cam_, sc.start, rng, sc.hints);
    SE3d tr_start = sc.start;
    if (to.recover_residual_m > 0 && tr.tracked && tr.median_depth_residual_m > to.recover_residual_m)
      recover(i, frame, field, renderer, rng, sc, predicted, previous, &tr, &tr_start, &ts);
    const double dt = now_s() - t0;
    totals_.tracking_s += dt;
    totals_.tracking_iterations += tr.iterations;
    totals_.tracking_extra_iterations += tr.extra_iterations;
    totals_.skipped_nonfinite_tracking_steps += tr.skipped_nonfinite_steps;
    totals_.escalated_frames += !tr.escalation.empty();
    out.pose = tr.world_from_cam;
    out.tracked = tr.tracked;
    out.uncertainty = tr.image_uncertainty;
    out.unmapped_fraction = tr.unmapped_fraction;
    out.unrecovered = ts.recovery == "failed";
    ts.iterations = tr.iterations;
    ts.extra_iterations = tr.extra_iterations;
    ts.first_loss = tr.first_loss;
    ts.best_loss = tr.best_loss;
    ts.last_loss = tr.last_loss;
    ts.converged = tr.converged;
    ts.escalation = tr.escalation;
    ts.rays = tr.rays_used;
    ts.masked_fraction = tr.rays_drawn > 0 ? static_cast<double>(tr.masked_rays) / static_cast<double>(tr.rays_drawn) : 0.0;
    ts.pose_change_m = translation_between(tr_start, tr.world_from_cam);
    ts.pose_change_deg = rotation_angle_between(tr_start, tr.world_from_cam) * 180.0 / M_PI;
    ts.unmapped_fraction = tr.unmapped_fraction;
    ts.median_depth_residual_m = tr.median_depth_residual_m;
    ts.ms = dt * 1e3;
    fst->tracking = ts;
  } else {
    TrackingStats ts;
    ts.handling = out.valid_depth == 0 ? "no valid depth: constant-velocity pose" : "tracking disabled";
    fst->tracking = ts;
  }
  if (to.init == "icp")
    remember_pyramid(i, pyramid.levels.empty() ? make_depth_pyramid(frame.depth_m, cam_, to.icp) : std::move(pyramid));
  fst->uncertainty = out.uncertainty;
  last_uncertainty_ = out.uncertainty;
  set_pose(i, out.pose);
  return out;
}

void RunState::record_failed_frame(size_t i, const std::string& why, FrameStats* fst) {
  log_warning("frame " + std::to_string(i) + ": " + why + " (skipped, constant-velocity pose)");
  fst->error = why;
  fst->handling = "skipped with the constant-velocity pose";
  set_pose(i, predict(i));
  totals_.failed_frames++;
}

RunState::RetrackStep RunState::retrack(const MappingInput& in) {
  RetrackStep step;
  step.tracked = in.tracked;
  step.uncertainty_at_tracking = in.tracked.uncertainty;
  const double t0 = now_s();
  step.result = retracker_.track(*field_, renderer_, in.frame, cam_, in.tracked.pose, in.rng);
  step.elapsed_s = now_s() - t0;
  if (step.result.tracked) {
    step.tracked.pose = step.result.world_from_cam;
    step.tracked.uncertainty = step.result.image_uncertainty;
    set_pose(in.frame_index, step.tracked.pose);
  }
  return step;
}

RunState::MappingPlan RunState::plan_mapping(const MappingInput& in, const TrackOutcome& tracked) {
  const MappingOptions& mo = opt_.mapping;
  const size_t i = in.frame_index;
  MappingPlan plan;
  // Co-visibility with every keyframe, after tracking (supp. A.3).
  plan.covisibility.assign(kfs_.size(), 0.0);
  if (tracked.valid_depth > 0) {
    const auto pts = covisibility_points(in.frame, cam_, tracked.pose, mo.covisibility, in.rng);
    plan.covisibility = covisibility_scores(pts, cam_, kfs_, mo.covisibility);
  }
  for (double v : plan.covisibility) plan.covisibility_best = std::max(plan.covisibility_best, v);
  const bool uncertain = tracked.tracked && tracked.uncertainty > mo.uncertainty_threshold;
  if (uses_llco(mo.ba))
    plan.loop = detect_loop(plan.covisibility, kfs_, static_cast<int>(i), mo.loop_threshold, mo.loop_min_gap_frames);
  FrameSchedule& sched = plan.schedule;
  sched = schedule_frame(mo, static_cast<int64_t>(i), uncertain, plan.loop.found, &schedule_history_);
  // A frame that looks into space the map has not filled is mapped now, not at the next
  // periodic frame (mapping.unmapped_fraction; beyond the paper).
  if (!sched.periodic && sched.extra == ExtraMapping::kNone && mo.unmapped_fraction > 0 && tracked.tracked &&
      tracked.unmapped_fraction > mo.unmapped_fraction) {
    sched.periodic = true;
    plan.for_unmapped_space = true;
  }
  // A frame whose tracking failed and was not recovered (tracking.recover_residual_m) is neither
  // mapped nor made a keyframe: its pose would write the map at the wrong place.
  if (tracked.unrecovered) {
    sched.extra = ExtraMapping::kNone;
    sched.periodic = false;
  }
  return plan;
}

RunState::MappingStep RunState::run_mapping(MappingEventType type, const MapRequest& request, Rng& rng,
                                            size_t current) {
  std::vector<SE3d> window_before;  // the window's keyframe poses before this mapping
  for (int k : request.window) window_before.push_back(kfs_[k].world_from_cam);
  Mapper& mapper = type == MappingEventType::kInit || type == MappingEventType::kMapping ? map_only_ : mapper_;
  MappingStep step;
  step.result = mapper.run({*field_, *optimizer_, renderer_, kfs_, cam_, rng}, request);
  const MapResult& mr = step.result;
  MappingEvent& e = step.event;
  e.type = type;
  for (int k : request.window) e.keyframes.push_back(kfs_[k].frame_index);
  e.iterations = mr.iterations;
  e.ms = mr.elapsed_s * 1e3;
  e.first_loss = mr.first_loss;
  e.last_loss = mr.last_loss;
  e.poses_optimized = mr.poses_optimized;
  // BA refined keyframe poses: write them back to the trajectory, and carry the frames that
  // are not keyframes with them.
  for (size_t j = 0; j < request.window.size(); ++j) {
    const int k = request.window[j];
    set_pose(kfs_[k].frame_index, kfs_[k].world_from_cam);
    if (opt_.mapping.non_keyframes_follow) follow_keyframe(k, window_before[j], current);
  }
  return step;
}

void RunState::count(const RetrackStep& step, FrameStats* fst) {
  const TrackResult& tr = step.result;
  totals_.retracking_s += step.elapsed_s;
  totals_.retracking_iterations += tr.iterations;
  totals_.skipped_nonfinite_retracking_steps += tr.skipped_nonfinite_steps;
  RetrackingStats rs;
  rs.iterations = tr.iterations;
  rs.extra_iterations = tr.extra_iterations;
  rs.first_loss = tr.first_loss;
  rs.best_loss = tr.best_loss;
  rs.ms = step.elapsed_s * 1e3;
  fst->retracking = rs;
  fst->uncertainty_at_tracking = step.uncertainty_at_tracking;
  fst->uncertainty = step.tracked.uncertainty;
}

void RunState::count(const MappingPlan& plan, FrameStats* fst) {
  const FrameSchedule& sched = plan.schedule;
  fst->covisibility_best = plan.covisibility_best;
  if (plan.for_unmapped_space) {
    totals_.unmapped_mappings++;
    fst->mapped_for_unmapped_space = true;
  }
  totals_.local_ba_triggers += sched.local_ba_triggered;
  totals_.llco_triggers += sched.llco_triggered;
  totals_.cooled_down += sched.cooled_down;
  totals_.periodic_replaced += sched.periodic_replaced;
  if (sched.cooled_down) fst->cooled_down = sched.local_ba_triggered ? "local_ba" : "llco";
  if (sched.periodic_replaced) fst->periodic_replaced = true;
}

void RunState::count(const MappingStep& step, FrameStats* fst) {
  const MappingEventType type = step.event.type;
  totals_.mapping_s += step.result.elapsed_s;
  totals_.mapping_iterations += step.result.iterations;
  totals_.skipped_nonfinite_mapping_steps += step.result.skipped_nonfinite_steps;
  totals_.local_ba += type == MappingEventType::kLocalBa;
  totals_.llco += type == MappingEventType::kLlco;
  totals_.periodic_mappings += is_periodic_mapping(type);
  totals_.global_ba += type == MappingEventType::kGlobalBa;  // strategies "none" and "local" run no global BA
  std::vector<MappingEvent>& events = fst->events ? *fst->events : fst->events.emplace();
  events.push_back(step.event);
  // The most iterations of one frame's mappings (the first frame's initialisation is not one).
  if (type == MappingEventType::kInit) return;
  int64_t frame_iters = 0;
  for (const auto& e : events) frame_iters += e.iterations;
  totals_.max_mapping_iterations_per_frame = std::max(totals_.max_mapping_iterations_per_frame, frame_iters);
}

std::vector<MappingEvent> RunState::map(const MappingInput& in, FrameStats* fst) {
  const MappingOptions& mo = opt_.mapping;
  const size_t i = in.frame_index;
  fst->events.emplace();  // this frame's mappings (present, and empty when none runs)
  TrackOutcome tracked = in.tracked;
  if (in.retrack && tracked.tracked) {
    const RetrackStep step = retrack(in);
    count(step, fst);
    tracked = step.tracked;
  }
  const MappingPlan plan = plan_mapping(in, tracked);
  count(plan, fst);
  MapRequest request;
  request.current = &in.frame;
  request.world_from_current = tracked.pose;
  // mapping.moving_margin_m: a moving object's pixels, found at the tracked pose before any of this
  // frame's mapping, take no part in it nor in its keyframe.
  MovingMask moving;
  const bool maps = plan.schedule.extra != ExtraMapping::kNone || plan.schedule.periodic;
  if (mo.moving_margin_m > 0 && maps && tracked.tracked) {
    moving = moving_object_mask(*field_, renderer_, cam_, in.frame, tracked.pose, mo.moving_margin_m,
                                0.5 * opt_.render.truncation_m);
    request.current_pixels = &moving.kept;
    fst->moving_pixel_fraction = moving.valid_fraction;
  }
  auto run = [&](MappingEventType type, std::vector<int> window, int iterations) {
    request.window = std::move(window);
    request.iterations = iterations;
    const MappingStep step = run_mapping(type, request, in.rng, i);
    request.world_from_current = step.result.world_from_current;  // the next mapping starts there
    count(step, fst);
  };
  const int local_iters = mo.iterations * mo.local_iteration_factor;
  if (plan.schedule.extra == ExtraMapping::kLocalBa)
    run(MappingEventType::kLocalBa, select_local_window(plan.covisibility, mo.local_window, mo.local_window_overlap_only),
        local_iters);
  else if (plan.schedule.extra == ExtraMapping::kLlco)
    run(MappingEventType::kLlco, loop_window(plan.loop, kfs_), local_iters);
  if (plan.schedule.periodic) {
    const BaStrategy ba = mo.ba;
    std::vector<int> window;
    if (uses_global_ba(ba) || ba == BaStrategy::kNone) {
      for (size_t k = 0; k < kfs_.size(); ++k) window.push_back(static_cast<int>(k));
    } else {
      window = select_local_window(plan.covisibility, mo.local_window, mo.local_window_overlap_only);
    }
    run(ba == BaStrategy::kNone  ? MappingEventType::kMapping
        : uses_global_ba(ba)     ? MappingEventType::kGlobalBa
                                 : MappingEventType::kLocalMapping,
        std::move(window), mo.iterations);
  }
  // The current frame's pose as mapping refined it (unchanged when nothing was mapped); a mapped
  // frame becomes a keyframe.
  if (!fst->events->empty()) {
    set_pose(i, request.world_from_current);
    kfs_.add(in.frame, request.world_from_current, in.rng, request.current_pixels ? &moving.excluded : nullptr);
  }
  fst->keyframes = kfs_.size();
  fst->field_beta = field_->beta();
  return *fst->events;
}

void RunState::follow_keyframe(int k, const SE3d& before, size_t current) {
  const SE3d& after = kfs_[k].world_from_cam;
  if (after.matrix() == before.matrix()) return;  // not moved (or a pose held fixed)
  // Each frame that is not a keyframe keeps its pose relative to the nearest earlier keyframe
  // (Co-SLAM's scheme; docs/method.md, "One mapping call"): T_j <- (T_k,new T_k,old^-1) T_j for
  // the frames after keyframe k up to the next keyframe, or, for the newest keyframe, up to the
  // current frame (which the mapping itself moves). Keyframes are stored in frame order.
  const SE3d correction = after * inverse(before);
  const size_t begin = static_cast<size_t>(kfs_[k].frame_index) + 1;
  const bool newest = static_cast<size_t>(k) + 1 == kfs_.size();
  const size_t end = newest ? current : static_cast<size_t>(kfs_[k + 1].frame_index);
  std::lock_guard<std::mutex> lock(poses_mu_);
  for (size_t j = begin; j < end && j < poses_.size(); ++j) poses_[j] = correction * poses_[j];
}

void RunState::maybe_render(size_t i, const RgbdFrame& frame) {
  if (opt_.system.render_final) return;  // rendered by finish(), from the final map
  if (opt_.system.render_every <= 0 || i % static_cast<size_t>(opt_.system.render_every) != 0) return;
  const render::RenderedImage img = renderer_.render_image(*field_, cam_, pose(i), render_guide(frame));
  const Status s = write_renders(out_dir_ + "/renders", static_cast<int>(i), frame, img);
  if (!s) log_warning("renders: " + s.message());
}

const DepthImage* RunState::render_guide(const RgbdFrame& frame) const {
  return opt_.system.render_depth_guide ? &frame.depth_m : nullptr;
}

Status RunState::render_final_views() {
  const size_t every = static_cast<size_t>(opt_.system.render_every);
  if (!opt_.system.render_final || every == 0) return Status::Ok();
  const double t0 = now_s();
  const std::vector<SE3d> poses = poses_before(n_frames_);
  size_t written = 0;
  for (size_t i = 0; i < n_frames_; i += every) {
    auto frame = source_.frame(i);  // the input beside the render in compare/ and depth/
    if (!frame) return frame.status();
    const render::RenderedImage img = renderer_.render_image(*field_, cam_, poses[i], render_guide(*frame));
    if (Status s = write_renders(out_dir_ + "/renders", static_cast<int>(i), *frame, img); !s) return s;
    ++written;
  }
  log_info("renders: " + std::to_string(written) + " views from the final map at the final trajectory, " +
           std::to_string(now_s() - t0) + " s");
  return Status::Ok();
}

Status RunState::checkpoint(size_t next_frame) {
  const double t0 = now_s();
  // The previous write first (at most one in flight): its failure stops the run here.
  if (Status s = wait_for_checkpoint_write(); !s) return s;
  Checkpoint c;
  c.next_frame = next_frame;
  c.bounds = opt_.system.bounds;
  c.rng = rng_.state();
  c.rng_mapper = mapper_rng_.state();
  c.last_uncertainty = last_uncertainty_;
  c.schedule = schedule_history_;
  c.poses = poses_before(next_frame);
  c.frames = frame_stats_;
  c.totals = totals_;
  c.totals.elapsed_s = elapsed_s();
  c.fingerprint = fingerprint_;
  auto snap = std::make_shared<const CheckpointSnapshot>(snapshot_checkpoint(c, *field_, optimizer_.get(), kfs_));
  Status s = checkpoint_writer_.submit([dir = ckpt_dir_, snap] { return write_checkpoint_snapshot(dir, *snap); });
  totals_.checkpoint_s += now_s() - t0;  // part of the frame loop's time, of no frame's
  return s;
}

Status RunState::wait_for_checkpoint_write() {
  if (!checkpoint_error_) return checkpoint_error_;
  const double busy = checkpoint_writer_.busy_s();
  checkpoint_error_ = checkpoint_writer_.wait();
  totals_.checkpoint_write_s += checkpoint_writer_.busy_s() - busy;  // off the loop's time
  return checkpoint_error_;
}

ObservedSpace RunState::observed_space() const {
  ObservedSpace space(cam_, opt_.render.truncation_m);
  std::vector<PixelDepth> pixels;
  for (const Keyframe& kf : kfs_.all()) {
    pixels.clear();
    for (const KeyframePixel& p : kf.pixels) pixels.push_back({static_cast<float>(p.x), static_cast<float>(p.y), p.depth_m});
    space.add_view(kf.world_from_cam, pixels);
  }
  return space;
}

Status RunState::finish() {
  Status s;
  const double loop_elapsed = elapsed_s();  // tracking and mapping of every frame (the paper's FPS)
  if (!(s = wait_for_checkpoint_write())) return s;  // before the final checkpoint replaces it
  if (!(s = write_trajectories(out_dir_, source_, poses_before(n_frames_)))) return s;
  if (!(s = render_final_views())) return s;
  double mesh_s = 0;
  if (opt_.mesh.write) {
    const double t0 = now_s();
    const auto& b = opt_.mesh.bounds.empty() ? opt_.system.bounds : opt_.mesh.bounds;
    std::optional<ObservedSpace> observed;
    if (opt_.mesh.observed_only) observed = observed_space();
    MarchingCubesStats ms;
    if (!(s = write_mesh(out_dir_ + "/mesh.ply", *field_, b, opt_.mesh.voxel_m, observed ? &*observed : nullptr, &ms)))
      return s;
    mesh_s = now_s() - t0;
    const int64_t points = ms.coarse_queries + ms.dense_queries;
    log_info("mesh: " + std::to_string(ms.active_blocks) + " of " + std::to_string(ms.total_blocks) +
             " blocks near the surface, " + std::to_string(points - ms.outside_queries) + " field queries" +
             (observed ? " (" + std::to_string(ms.outside_queries) + " grid points outside what the " +
                             std::to_string(observed->views()) + " keyframes observed skipped)"
                       : "") +
             ", " + std::to_string(mesh_s) + " s");
  }
  RunStats stats;
  stats.version = UNISLAM_VERSION;
  const BuildInfo& build = build_info();
  stats.provenance = RunProvenance{build.git_commit, build.compiler, build.build_type, build.cxx_flags,
                                   build.native,     build.avx2,     build.avx512,     cpu_model()};
  stats.dataset = {source_.type_name(), source_.summary().root, n_frames_, cam_.width, cam_.height};
  stats.label = opt_.system.label.empty() ? std::string(to_string(opt_.preset)) : opt_.system.label;
  stats.preset = to_string(opt_.preset);
  stats.family = to_string(opt_.family);
  stats.mode = to_string(opt_.system.mode);
  stats.seed = opt_.system.seed;
  stats.threads = num_threads();
  stats.frames = frame_stats_;
  stats.totals = totals_;
  stats.totals.elapsed_s = elapsed_s();  // + mesh, trajectories
  stats.summary = summarize(stats.totals, n_frames_, loop_elapsed);
  stats.summary.parameter_count = field_->num_params();
  stats.summary.keyframes = kfs_.size();
  stats.summary.keyframe_bytes = kfs_.memory_bytes();
  stats.summary.peak_memory_bytes = peak_rss_bytes();
  stats.summary.mesh_s = mesh_s;
  if (!(s = write_run_stats(out_dir_ + "/stats.json", stats))) return s;
  // Final checkpoint so that a finished run can be extended or inspected; written here, as the
  // run's last step.
  if (!(s = checkpoint(n_frames_))) return s;
  return wait_for_checkpoint_write();
}

}  // namespace unislam::detail
