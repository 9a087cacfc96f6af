// Option binding: one visit() lists every key once; readers, writers and the key list use it.
#include "slam/system/options.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace unislam {
namespace {

template <class V>
void visit_weights(const std::string& p, render::LossWeights& w, V& v) {
  v(p + ".rgb", w.rgb, "colour loss weight");
  v(p + ".depth", w.depth, "depth loss weight");
  v(p + ".center", w.center, "SDF centre-region loss weight (|b| <= 0.4 tau)");
  v(p + ".tail", w.tail, "SDF tail-region loss weight (0.4 tau < |b| <= tau)");
  v(p + ".free_space", w.free_space, "free-space loss weight (b > tau)");
}

template <class V>
void visit_reweight(const std::string& p, render::Reweighting& r, V& v) {
  v(p + ".sdf", r.sdf, "apply the confidence mask to the SDF terms");
  v(p + ".depth", r.depth, "apply the confidence mask to the depth term");
  v(p + ".rgb", r.rgb, "apply the confidence mask to the colour term");
}

// One visit per section, in the order of the key list and the YAML.
template <class V>
void visit_field(field::FieldOptions& f, V& v) {
  v("field.geometry_encoding", f.geometry_encoding,
    "encoding of the SDF decoder: hash (multiresolution hash grid, the method) | triplane (ESLAM-style "
    "xy/xz/yz feature planes at two resolutions, the model-design ablation; docs/field.md)");
  v("field.appearance_encoding", f.appearance_encoding,
    "encoding of the colour decoder: hash | triplane (as field.geometry_encoding)");
  v("field.decoupled", f.decoupled,
    "separate geometry and appearance encodings (true: the method); false: the colour decoder reads the "
    "geometry encoding and there is no appearance encoding (needs equal *_encoding kinds)");
  v("field.levels", f.levels, "hash grid levels L");
  v("field.features_per_level", f.features_per_level, "features per level F");
  v("field.base_resolution", f.base_resolution, "coarsest grid resolution");
  v("field.voxel_m", f.voxel_m, "finest grid cell in metres (finest resolution = ceil(max side / voxel))");
  v("field.log2_table_geometry", f.log2_table_geometry, "log2 hash table size of the geometry grid");
  v("field.log2_table_appearance", f.log2_table_appearance, "log2 hash table size of the appearance grid");
  v("field.triplane_channels", f.triplane_channels,
    "tri-plane features per plane and resolution (the decoder input is 2 x this: 16 matches the hash grid's 32)");
  v("field.triplane_coarse_m", f.triplane_coarse_m, "tri-plane coarse plane cell in metres (ESLAM: 0.24)");
  v("field.triplane_fine_m", f.triplane_fine_m, "tri-plane fine plane cell in metres (ESLAM: 0.06)");
  v("field.hidden_width", f.hidden_width, "decoder hidden width");
  v("field.hidden_layers", f.hidden_layers, "decoder hidden layers");
  v("field.init_range", f.init_range, "table entries initialised uniformly in [-r, r]");
}

template <class V>
void visit_render(render::RenderOptions& r, V& v) {
  v("render.n_stratified", r.n_stratified, "stratified samples per ray");
  v("render.n_surface", r.n_surface, "near-surface samples per ray");
  v("render.near_m", r.near_m, "ray start in metres");
  v("render.far_factor", r.far_factor, "stratified samples end at far_factor x depth");
  v("render.truncation_m", r.truncation_m, "SDF truncation tau in metres");
  v("render.surface_band", r.surface_band, "surface samples within +- surface_band x tau of the depth");
  v("render.beta_init", r.beta_init, "initial SDF-to-density sharpness beta");
  v("render.learn_beta", r.learn_beta, "optimise beta in mapping");
  v("render.pixel_uncertainty_threshold", r.pixel_uncertainty_threshold,
    "confidence CF = 1 when (1 - p)^2 <= this");
  v("render.weight_threshold", r.weight_threshold,
    "samples with compositing weight <= this get no colour evaluation, and no backward when they "
    "also have no SDF loss and transmittance <= this behind them (0 = evaluate every sample; "
    "docs/field.md)");
}

template <class V>
void visit_tracking(TrackingOptions& t, V& v) {
  v("tracking.enabled", t.enabled, "optimise poses (false: constant-velocity prediction only)");
  v("tracking.use_ground_truth", t.use_ground_truth,
    "every frame takes the dataset's ground-truth pose instead of being tracked (an upper bound with perfect poses; "
    "needs mapping.optimize_keyframe_poses=false; beyond the paper)");
  v("tracking.iterations", t.iterations, "pose iterations per frame");
  v("tracking.iterations_without_velocity", t.iterations_without_velocity,
    "pose iterations of frame 1, which starts from frame 0's pose without a constant-velocity "
    "prediction (0 = tracking.iterations)");
  v("tracking.rays", t.rays, "rays per iteration (redrawn each iteration)");
  v("tracking.edge_margin_px", t.edge_margin_px, "rays are drawn from the image minus this border");
  v("tracking.lr_translation", t.lr_translation, "Adam learning rate of the translation");
  v("tracking.lr_rotation", t.lr_rotation, "Adam learning rate of the quaternion");
  visit_weights("tracking.weights", t.weights, v);
  visit_reweight("tracking.reweight", t.reweight, v);
  v("tracking.rays_without_depth", t.rays_without_depth,
    "draw tracking rays from every pixel (those without valid depth take only the colour loss) "
    "instead of the valid-depth pixels only");
  v("tracking.outlier_factor", t.outlier_factor, "drop rays whose depth residual exceeds this x median");
  v("tracking.constant_velocity", t.constant_velocity, "constant-velocity initialisation on SE(3)");
  v("tracking.adam_beta1", t.adam_beta1, "pose Adam first-moment decay, in [0, 1)");
  v("tracking.adam_beta2", t.adam_beta2, "pose Adam second-moment decay, in [0, 1)");
  v("tracking.uncertain_iteration_factor", t.uncertain_iteration_factor,
    "a frame whose image uncertainty exceeds mapping.uncertainty_threshold is tracked for this x "
    "iterations (1 = off, 2 = the release's doubling)");
  v("tracking.init", t.init,
    "start of the pose optimisation: velocity (the constant-velocity prediction, the paper) | icp "
    "(that prediction refined by point-to-plane ICP of the depth against the previous frame's; "
    "beyond the paper, docs/method.md)");
  v("tracking.icp_min_shift_m", t.icp_min_shift_m,
    "the ICP pose is offered as the start only when it moved the prediction more than this (m) or "
    "icp_min_shift_deg (0 and 0: always)");
  v("tracking.icp_min_shift_deg", t.icp_min_shift_deg, "see tracking.icp_min_shift_m (degrees)");
  v("tracking.icp.levels", t.icp.levels, "ICP pyramid levels (each halves the resolution)");
  v("tracking.icp.finest_width_px", t.icp.finest_width_px, "ICP works at the first level at most this wide");
  v("tracking.icp.iterations_per_level", t.icp.iterations_per_level, "ICP Gauss-Newton steps per level");
  v("tracking.icp.max_distance_m", t.icp.max_distance_m,
    "ICP correspondence distance at the coarsest level (halved per finer level)");
  v("tracking.icp.min_distance_m", t.icp.min_distance_m, "ICP correspondence distance at the finest level (floor)");
  v("tracking.icp.huber_m", t.icp.huber_m, "Huber threshold of the ICP point-to-plane residual (m)");
  v("tracking.icp.trim_sigmas", t.icp.trim_sigmas,
    "ICP leaves out residuals beyond this many robust sigmas of the previous iteration (0 = off)");
  v("tracking.icp.agree_m", t.icp.agree_m,
    "ICP skips its finest level when the coarser ones moved the prediction by at most this (m) and agree_deg "
    "(0 and 0: every level)");
  v("tracking.icp.agree_deg", t.icp.agree_deg, "see tracking.icp.agree_m (degrees)");
  v("tracking.icp.min_inlier_fraction", t.icp.min_inlier_fraction,
    "ICP result used only when this fraction of the frame's depth pixels found a correspondence");
  v("tracking.converge_translation_m", t.converge_translation_m,
    "stop a frame once a pose update moves less than this and converge_rotation_rad (0 = fixed count, the paper)");
  v("tracking.converge_rotation_rad", t.converge_rotation_rad, "see tracking.converge_translation_m");
  v("tracking.escalate_iterations", t.escalate_iterations,
    "extra iterations for a hard frame (not converged, unmapped, high residual, large motion); 0 = never (the paper)");
  v("tracking.escalate_ray_factor", t.escalate_ray_factor, "rays x this on an escalated frame");
  v("tracking.escalate_unmapped_fraction", t.escalate_unmapped_fraction,
    "escalate when more of the valid rays than this have accumulated weight < 0.5");
  v("tracking.escalate_residual_m", t.escalate_residual_m, "escalate when the median depth residual exceeds this (m)");
  v("tracking.large_motion_m", t.large_motion_m,
    "escalate when the ICP start moved more than this from the constant-velocity prediction (m)");
  v("tracking.recover_residual_m", t.recover_residual_m,
    "re-track from every start when the median depth residual stays above this; a frame still above is "
    "neither mapped nor a keyframe (0 = off, the paper)");
  v("tracking.huber_depth_m", t.huber_depth_m, "Huber threshold of the tracking depth residual (0 = squared, the paper)");
  v("tracking.huber_rgb", t.huber_rgb, "Huber threshold of the tracking colour residual (0 = squared, the paper)");
}

template <class V>
void visit_mapping(MappingOptions& m, V& v) {
  v("mapping.every", m.every, "global BA every n frames");
  v("mapping.unmapped_fraction", m.unmapped_fraction,
    "map a frame at once when more of its tracking rays than this fall in unmapped space (0 = off, the paper)");
  v("mapping.moving_margin_m", m.moving_margin_m,
    "leave out of a frame's mapping and keyframe the pixels whose depth is nearer than the map's surface, rendered "
    "without the depth guide, by more than this (m): a moving object (0 = off, the paper; beyond the paper)");
  v("mapping.rays", m.rays, "rays per mapping iteration");
  v("mapping.iterations", m.iterations, "iterations per mapping call");
  v("mapping.first_frame_iterations", m.first_frame_iterations, "iterations on the first frame");
  v("mapping.lr_grid", m.lr_grid, "Adam learning rate of both hash grids");
  v("mapping.lr_decoder", m.lr_decoder, "Adam learning rate of the decoders and beta");
  v("mapping.lr_pose", m.lr_pose, "Adam learning rate of keyframe poses in BA");
  v("mapping.field_optimizer", m.field_optimizer,
    "field Adam: persistent (one for the run, betas 0.9/0.99, eps 1e-15) | per_call (reset every mapping "
    "call, betas 0.9/0.999, eps 1e-8: the reference code)");
  v("mapping.dense_grid_adam", m.dense_grid_adam,
    "the grids' Adam steps every row every iteration, untouched rows with a zero gradient (dense, as the "
    "reference code); false: only the rows the batch touched (lazy Adam, beyond the paper; docs/method.md)");
  v("mapping.equal_ray_shares", m.equal_ray_shares,
    "every frame of a mapping window gets an equal share of the rays (the reference code); false: rays "
    "drawn uniformly from the window's pooled pixels, so the current frame takes ~10x a keyframe's share");
  v("mapping.local_window_overlap_only", m.local_window_overlap_only,
    "a local BA window takes only keyframes that overlap the current frame (co-visibility > 0); false: the "
    "highest scores fill it even at 0");
  v("mapping.fix_window_oldest", m.fix_window_oldest,
    "every BA window holds its oldest pose fixed (the reference code); false: only keyframe 0 is held");
  v("mapping.non_keyframes_follow", m.non_keyframes_follow,
    "frames that are not keyframes move with the keyframe before them when BA moves it (Co-SLAM's "
    "relative poses); false: they keep their tracked pose");
  visit_weights("mapping.weights", m.weights, v);
  visit_reweight("mapping.reweight", m.reweight, v);
  v("mapping.rgb_weight_without_depth", m.rgb_weight_without_depth,
    "colour loss weight, in [0, 1], of a mapping ray without valid depth (1: like every ray, the paper; "
    "0: none, so an opening onto a far backdrop stays empty and unexplained)");
  v("mapping.keyframe_pixel_fraction", m.keyframe_pixel_fraction, "fraction of valid pixels a keyframe stores");
  v("mapping.ba", m.ba, "BA strategy: none | global | local | global+local | global+local+llco");
  v("mapping.optimize_keyframe_poses", m.optimize_keyframe_poses, "refine keyframe poses in BA (never a window's oldest)");
  v("mapping.uncertainty_threshold", m.uncertainty_threshold, "image-level uncertainty that activates local BA");
  v("mapping.local_window", m.local_window, "local BA window: overlapping keyframes + the current frame");
  v("mapping.local_iteration_factor", m.local_iteration_factor, "local BA / LLCO iterations = this x iterations");
  v("mapping.loop_threshold", m.loop_threshold, "co-visibility tau_cov that triggers LLCO");
  v("mapping.loop_min_gap_frames", m.loop_min_gap_frames, "LLCO needs a keyframe at least this many frames older");
  v("mapping.replace_periodic", m.replace_periodic,
    "a local BA or LLCO on a frame due for periodic mapping replaces it (false: both run, the paper)");
  v("mapping.local_ba_cooldown_frames", m.local_ba_cooldown_frames,
    "after a local BA, none on the next n frames (0: the paper)");
  v("mapping.llco_cooldown_frames", m.llco_cooldown_frames, "after an LLCO, none on the next n frames (0: the paper)");
  v("mapping.covisibility.pixels", m.covisibility.pixels, "valid-depth pixels sampled for co-visibility");
  v("mapping.covisibility.points_per_ray", m.covisibility.points_per_ray, "points per pixel ray for co-visibility");
}

template <class V>
void visit_mesh(MeshOptions& mesh, V& v) {
  v("mesh.voxel_m", mesh.voxel_m, "marching cubes cell in metres");
  v("mesh.write", mesh.write, "write mesh.ply at the end of the run");
  v("mesh.bounds", mesh.bounds, "marching-cubes box [xmin, xmax, ymin, ymax, zmin, zmax] (empty = system.bounds)");
  v("mesh.observed_only", mesh.observed_only,
    "mesh only space some keyframe observed (its view up to its measured depth + render.truncation_m); false = the "
    "whole box");
}

template <class V>
void visit_system(SystemOptions& s, V& v) {
  v("system.mode", s.mode, "sync (deterministic) | threaded (tracking and mapping concurrently)");
  v("system.max_lead", s.max_lead, "threaded mode: frames tracking may run ahead of mapping");
  v("system.seed", s.seed, "random seed");
  v("system.threads", s.threads, "worker threads (0 = all cores)");
  v("system.checkpoint_every", s.checkpoint_every, "frames between checkpoints (0 = only at the end)");
  v("system.render_every", s.render_every, "write renders/ every k frames (0 = off)");
  v("system.render_final", s.render_final,
    "renders/ come from the final map at the final trajectory, after the last frame (false: each frame when the "
    "loop has mapped it, from the map of that moment)");
  v("system.render_depth_guide", s.render_depth_guide,
    "renders place their near-surface samples around the frame's measured depth, as the reference code's evaluation "
    "does (the sensor depth becomes an input of the image); false: from the model alone");
  v("system.bounds", s.bounds, "scene box [xmin, xmax, ymin, ymax, zmin, zmax] in metres (empty = estimate)");
  v("system.bounds_margin_m", s.bounds_margin_m, "margin added to estimated bounds");
  v("system.max_frames", s.max_frames, "stop after this many frames (0 = all)");
  v("system.label", s.label, "the run's row name in reports (empty = the preset name)");
}

template <class V>
void visit(SlamOptions& o, V& v) {
  visit_field(o.field, v);
  visit_render(o.render, v);
  visit_tracking(o.tracking, v);
  visit_mapping(o.mapping, v);
  visit_mesh(o.mesh, v);
  visit_system(o.system, v);
}

struct Reader {
  const Config& cfg;
  Status status = Status::Ok();
  void fail(const Status& s) {
    if (status.ok()) status = s;
  }
  void operator()(const std::string& k, int& x, const char*) {
    auto r = cfg.get_int(k, x);
    if (!r) return fail(r.status());
    if (*r < INT32_MIN || *r > INT32_MAX) return fail(Status::Error("key '" + k + "' out of range"));
    x = static_cast<int>(*r);
  }
  void operator()(const std::string& k, uint64_t& x, const char*) {
    auto r = cfg.get_int(k, static_cast<int64_t>(x));
    if (!r) return fail(r.status());
    if (*r < 0) return fail(Status::Error("key '" + k + "' must be >= 0"));
    x = static_cast<uint64_t>(*r);
  }
  void operator()(const std::string& k, double& x, const char*) {
    auto r = cfg.get_double(k, x);
    if (!r) return fail(r.status());
    x = *r;
  }
  void operator()(const std::string& k, bool& x, const char*) {
    auto r = cfg.get_bool(k, x);
    if (!r) return fail(r.status());
    x = *r;
  }
  void operator()(const std::string& k, std::string& x, const char*) {
    auto r = cfg.get_string(k, x);
    if (!r) return fail(r.status());
    x = *r;
  }
  void operator()(const std::string& k, std::vector<double>& x, const char*) {
    auto r = cfg.get_doubles(k, x);
    if (!r) return fail(r.status());
    x = *r;
  }
  template <class E, class Parse>
  void read_enum(const std::string& k, E& x, Parse parse) {
    auto r = cfg.get_string(k, to_string(x));
    if (!r) return fail(r.status());
    auto e = parse(*r);
    if (!e) return fail(e.status());
    x = *e;
  }
  void operator()(const std::string& k, BaStrategy& x, const char*) { read_enum(k, x, parse_ba_strategy); }
  void operator()(const std::string& k, RunMode& x, const char*) { read_enum(k, x, parse_run_mode); }
  void operator()(const std::string& k, FieldOptimizerMode& x, const char*) {
    read_enum(k, x, parse_field_optimizer_mode);
  }
  void operator()(const std::string& k, field::EncodingKind& x, const char*) {
    read_enum(k, x, [&](const std::string& name) { return field::parse_encoding_kind(name, k); });
  }
};

// YAML value of an option: enums by name.
template <class T>
const T& yaml_value(const T& x) {
  return x;
}
std::string yaml_value(BaStrategy x) { return to_string(x); }
std::string yaml_value(RunMode x) { return to_string(x); }
std::string yaml_value(FieldOptimizerMode x) { return to_string(x); }
std::string yaml_value(field::EncodingKind x) { return field::to_string(x); }

struct YamlWriter {
  YAML::Node root{YAML::NodeType::Map};
  template <class T>
  void operator()(const std::string& k, T& x, const char*) {
    std::vector<std::string> parts;
    std::stringstream ss(k);
    std::string p;
    while (std::getline(ss, p, '.')) parts.push_back(p);
    set(root, parts, 0, yaml_value(x));
  }
  template <class T>
  void set(YAML::Node node, const std::vector<std::string>& parts, size_t i, const T& x) {
    if (i + 1 == parts.size()) {
      node[parts[i]] = x;
      return;
    }
    YAML::Node child = node[parts[i]];
    if (!child.IsMap()) {
      child = YAML::Node(YAML::NodeType::Map);
      node[parts[i]] = child;
    }
    set(child, parts, i + 1, x);
  }
};

// Text of an option's value: numbers so that they read back exactly, lists in brackets, enums by
// name (what a checkpoint's fingerprint compares and its messages print).
std::string value_text(int x) { return std::to_string(x); }
std::string value_text(uint64_t x) { return std::to_string(x); }
std::string value_text(bool x) { return x ? "true" : "false"; }
std::string value_text(const std::string& x) { return x; }
std::string value_text(double x) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}
std::string value_text(const std::vector<double>& x) {
  std::string out = "[";
  for (size_t k = 0; k < x.size(); ++k) out += (k ? ", " : "") + value_text(x[k]);
  return out + "]";
}
std::string value_text(BaStrategy x) { return to_string(x); }
std::string value_text(RunMode x) { return to_string(x); }
std::string value_text(FieldOptimizerMode x) { return to_string(x); }
std::string value_text(field::EncodingKind x) { return field::to_string(x); }

struct ValueLister {
  std::vector<std::pair<std::string, std::string>> values;
  template <class T>
  void operator()(const std::string& k, T& x, const char*) {
    values.emplace_back(k, value_text(x));
  }
};

struct KeyLister {
  std::vector<std::pair<std::string, std::string>> keys;
  template <class T>
  void operator()(const std::string& k, T&, const char* doc) {
    keys.emplace_back(k, doc);
  }
};

}  // namespace

namespace {
template <class E, size_t N>
const char* enum_name(const std::pair<E, const char*> (&names)[N], E e) {
  for (const auto& [v, n] : names)
    if (v == e) return n;
  return "?";
}
template <class E, size_t N>
Result<E> enum_parse(const std::pair<E, const char*> (&names)[N], const std::string& s, const std::string& what) {
  std::string expected;
  for (const auto& [v, n] : names) {
    if (s == n) return v;
    expected += (expected.empty() ? "" : ", ") + std::string(n);
  }
  return Status::Error("unknown " + what + " '" + s + "' (expected " + expected + ")");
}
constexpr std::pair<RunMode, const char*> kModes[] = {{RunMode::kSync, "sync"}, {RunMode::kThreaded, "threaded"}};
constexpr std::pair<Preset, const char*> kPresets[] = {{Preset::kPaper, "paper"}, {Preset::kFast, "fast"}};
constexpr std::pair<DatasetFamily, const char*> kFamilies[] = {{DatasetFamily::kReplica, "replica"},
                                                               {DatasetFamily::kScanNet, "scannet"},
                                                               {DatasetFamily::kTum, "tum"},
                                                               {DatasetFamily::kSynthetic, "synthetic"}};
}  // namespace

const char* to_string(RunMode m) { return enum_name(kModes, m); }
const char* to_string(Preset p) { return enum_name(kPresets, p); }
const char* to_string(DatasetFamily f) { return enum_name(kFamilies, f); }
Result<RunMode> parse_run_mode(const std::string& s) {
  auto r = enum_parse(kModes, s, "system.mode");
  if (!r) return Status::Error("option 'system.mode' must be sync or threaded, got '" + s + "'");
  return r;
}
Result<Preset> parse_preset(const std::string& s) { return enum_parse(kPresets, s, "preset"); }
Result<DatasetFamily> parse_dataset_family(const std::string& s) { return enum_parse(kFamilies, s, "dataset family"); }

const std::vector<std::string>& dataset_families() {
  static const std::vector<std::string> f = [] {
    std::vector<std::string> names;
    for (const auto& [v, n] : kFamilies) names.push_back(n);
    return names;
  }();
  return f;
}

SlamOptions preset_options(Preset preset, DatasetFamily family) {
  SlamOptions o;
  o.preset = preset;
  o.family = family;
  // Paper values per family (docs/slam.md; supp. A.1). The struct defaults are Replica's, except
  // the appearance table (2^19 on Replica, 2^16 elsewhere) and the weight threshold (0, the
  // exact path, for a bare renderer; 1e-3 in every preset, docs/field.md).
  o.render.weight_threshold = 1e-3;
  switch (family) {
    case DatasetFamily::kReplica:
      o.field.log2_table_appearance = 19;
      break;
    case DatasetFamily::kSynthetic:
      o.field.log2_table_appearance = 19;
      // Deviation (docs/method.md): half the paper's BA pose step, measured better on the
      // synthetic room and office (ATE, accuracy and completion); Replica keeps the paper's 1e-3.
      o.mapping.lr_pose = 5e-4;
      break;
    case DatasetFamily::kScanNet:
      o.field.voxel_m = 0.02;
      o.render.n_stratified = 48;  // supp. A.1: N_str = 48 on ScanNet and TUM
      o.tracking.lr_translation = 5e-4;
      o.tracking.lr_rotation = 3e-3;
      o.tracking.iterations = 20;
      o.tracking.edge_margin_px = 75;
      o.mapping.every = 5;
      o.mapping.iterations = 20;
      break;
    case DatasetFamily::kTum:
      o.render.n_stratified = 48;
      o.tracking.lr_translation = 1e-2;
      o.tracking.lr_rotation = 5e-3;
      o.tracking.iterations = 20;
      o.tracking.rays = 4000;
      o.tracking.edge_margin_px = 20;
      o.mapping.iterations = 20;
      o.mapping.lr_grid = 2e-2;
      o.mapping.uncertainty_threshold = 2e-3;
      o.render.learn_beta = false;
      break;
  }
  // Tracking on hard frames (beyond the paper; docs/method.md, "Beyond the paper"), in both
  // presets and every family: the geometric start where it moves the constant-velocity
  // prediction by more than 1 cm or 1 degree and scores a lower loss, and Huber tracking terms.
  // Measured on the synthetic clean, degraded and sensor sequences (docs/slam.md, "Hard frames:
  // measured"); --set tracking.init=velocity --set tracking.huber_depth_m=0 --set
  // tracking.huber_rgb=0 gives the paper's tracking.
  o.tracking.init = "icp";
  o.tracking.icp_min_shift_m = 0.01;
  o.tracking.icp_min_shift_deg = 1.0;
  o.tracking.huber_depth_m = 0.05;
  o.tracking.huber_rgb = 0.1;
  // Mapping without the moving object (beyond the paper; docs/method.md): pixels nearer than the
  // map's surface by 30 cm, in space it holds as empty, train neither the map nor the keyframe.
  // Measured on the same sequences (docs/slam.md, "The moving object"); --set
  // mapping.moving_margin_m=0 gives the paper's mapping.
  o.mapping.moving_margin_m = 0.3;
  if (preset == Preset::kFast) {
    // CPU real-time: fewer rays, iterations and samples, smaller tables and at most one
    // activated local BA every other frame, chosen from the measured accuracy/speed front
    // (docs/performance.md, "Pareto study"); the regression tests hold its accuracy.
    o.tracking.rays = 512;
    o.tracking.iterations = 6;
    o.mapping.rays = 1024;
    o.mapping.iterations = 10;
    o.mapping.every = 5;
    o.mapping.first_frame_iterations = 100;
    o.mapping.local_ba_cooldown_frames = 1;
    o.render.n_stratified = 16;
    o.render.n_surface = 4;
    o.field.log2_table_geometry = std::min(o.field.log2_table_geometry, 14);
    o.field.log2_table_appearance = std::min(o.field.log2_table_appearance, 14);
  }
  return o;
}

Result<SlamOptions> preset_options(const std::string& preset, const std::string& family) {
  auto f = parse_dataset_family(family);
  if (!f) return f.status();
  auto p = parse_preset(preset);
  if (!p) return p.status();
  return preset_options(*p, *f);
}

namespace {
// Keys that were renamed: a config using the old name gets an error saying the new one.
constexpr std::pair<const char*, const char*> kRenamedKeys[] = {
    {"mapping.covisibility_pixels", "mapping.covisibility.pixels"},
    {"mapping.covisibility_points", "mapping.covisibility.points_per_ray"}};
}  // namespace

Status apply_config(const Config& cfg, SlamOptions* opt) {
  auto where = [&](const char* key) {
    const Config::Entry& e = cfg.entries().at(key);
    return e.file + (e.line > 0 ? ":" + std::to_string(e.line) : std::string());
  };
  for (const auto& [old_key, new_key] : kRenamedKeys)
    if (cfg.has(old_key))
      return Status::Error(where(old_key) + ": key '" + old_key + "' is now '" + new_key + "'");
  Reader r{cfg};
  cfg.mark_known("preset");
  cfg.mark_known("dataset");
  visit(*opt, r);
  if (!r.status) return r.status;
  Status unknown = cfg.check_no_unknown_keys();
  if (!unknown) return unknown;
  return opt->Check();
}

std::string options_to_yaml(const SlamOptions& opt) {
  SlamOptions copy = opt;
  YamlWriter w;
  w.root["preset"] = to_string(copy.preset);
  w.root["dataset"] = to_string(copy.family);
  visit(copy, w);
  YAML::Emitter e;
  e << w.root;
  return std::string(e.c_str()) + "\n";
}

std::vector<std::pair<std::string, std::string>> option_values(const SlamOptions& opt) {
  SlamOptions copy = opt;
  ValueLister l;
  l.values.emplace_back("preset", to_string(copy.preset));
  l.values.emplace_back("dataset", to_string(copy.family));
  visit(copy, l);
  return l.values;
}

std::vector<std::pair<std::string, std::string>> option_keys() {
  SlamOptions o;
  KeyLister l;
  visit(o, l);
  return l.keys;
}

namespace {
std::string positive(const std::string& key, double v) {
  return (v > 0 && std::isfinite(v)) ? "" : "option '" + key + "' must be positive, got " + std::to_string(v);
}
std::string non_negative(const std::string& key, double v) {
  return (v >= 0 && std::isfinite(v)) ? "" : "option '" + key + "' must be >= 0, got " + std::to_string(v);
}
}  // namespace

Status SlamOptions::Check() const {
  for (const Status& s : {field.Check(), render.Check(), tracking.Check(), mapping.Check()})
    if (!s.ok()) return s;
  std::vector<std::string> problems = {
      positive("mesh.voxel_m", mesh.voxel_m), non_negative("system.threads", system.threads),
      non_negative("system.checkpoint_every", system.checkpoint_every),
      non_negative("system.render_every", system.render_every),
      non_negative("system.bounds_margin_m", system.bounds_margin_m),
      non_negative("system.max_frames", system.max_frames)};
  for (const auto& p : problems)
    if (!p.empty()) return Status::Error(p);
  if (tracking.use_ground_truth && mapping.optimize_keyframe_poses && mapping.ba != BaStrategy::kNone)
    return Status::Error("option 'tracking.use_ground_truth' holds every pose at the ground truth, but BA would move "
                         "the keyframes' poses: set mapping.optimize_keyframe_poses=false too");
  // max_lead = 1 keeps the tracker exactly one mapping behind on every frame; measured, that
  // diverged (ATE > 1 m on the clean room, docs/slam.md), where 2 and 5 track like sync mode.
  if (system.max_lead < 2)
    return Status::Error("option 'system.max_lead' must be >= 2, got " + std::to_string(system.max_lead));
  for (const auto& [key, b] : {std::pair<const char*, const std::vector<double>*>{"system.bounds", &system.bounds},
                                {"mesh.bounds", &mesh.bounds}}) {
    if (b->empty()) continue;
    if (b->size() != 6)
      return Status::Error(std::string("option '") + key + "' needs 6 numbers [xmin, xmax, ymin, ymax, zmin, zmax]");
    for (int a = 0; a < 3; ++a)
      if (!((*b)[2 * a] < (*b)[2 * a + 1]) || !std::isfinite((*b)[2 * a]) || !std::isfinite((*b)[2 * a + 1]))
        return Status::Error(std::string("option '") + key + "': each min must be finite and < max");
  }
  return Status::Ok();
}

}  // namespace unislam
