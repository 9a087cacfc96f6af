// Every hyperparameter of the SLAM system (method.md) as a typed option with a config key, a
// one-line description and a validation (house rule 2). Presets give the defaults: `paper` per
// dataset family (replica, scannet, tum, synthetic) and `fast` (CPU real time); a YAML config
// and --set overrides apply on top, and an unknown key is an error naming key and file.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/status.h"

namespace unislam {

struct LossWeights {
  double rgb = 5, depth = 1, center = 200, tail = 50, free_space = 10;
};

// Which loss terms the pixel confidence mask CF applies to (paper "Ablation on Reweighting").
struct Reweighting {
  bool sdf = true, depth = true, rgb = true;
};

struct FieldOptions {
  int levels = 16;                 // hash grid levels L
  int features_per_level = 2;      // F
  int base_resolution = 16;        // coarsest level resolution
  double voxel_m = 0.01;           // finest resolution = ceil(max box side / voxel)
  int log2_table_geometry = 16;    // geometry grid table size (log2)
  int log2_table_appearance = 19;  // appearance grid table size (log2); 16 outside Replica
  int hidden_width = 32;           // decoder width
  int hidden_layers = 2;           // decoder hidden layers
  double init_range = 1e-4;        // table entries uniform in [-r, r]
  bool decoupled = true;           // false: one grid feeds both decoders (ablation)
};

struct RenderOptions {
  int n_stratified = 32;           // N_str samples in [near, far_factor * d]
  int n_surface = 10;              // N_imp samples in d +- surface_band * tau
  double near_m = 0.0;             // ray start
  double far_factor = 1.2;         // stratified range end as a multiple of depth
  double truncation_m = 0.06;      // tau
  double surface_band = 1.5;       // surface samples within +- surface_band * tau
  double beta_init = 10.0;         // sharpness of SDF -> density (paper eq. 2)
  bool learn_beta = true;          // trained in mapping on Replica/ScanNet, fixed on TUM
  double pixel_uncertainty_threshold = 1e-2;  // CF = 1 when (1 - p)^2 <= this
  double weight_threshold = 1e-3;  // no colour / backward for samples below it (0 = exact)
};

struct TrackingOptions {
  bool enabled = true;             // false: constant-velocity poses only (a broken-pipeline check)
  int iterations = 8;
  int rays = 2000;
  int edge_margin_px = 0;          // rays drawn from the image minus this border
  double lr_translation = 2e-3;
  double lr_rotation = 1e-3;
  LossWeights weights{5, 1, 200, 50, 10};
  Reweighting reweight{true, true, true};
  double outlier_factor = 10.0;    // drop rays whose depth residual exceeds this x median
  bool constant_velocity = true;   // initialise with T_{k-1} (T_{k-2}^-1 T_{k-1})
};

struct MappingOptions {
  int every = 4;                   // constant mapping (global BA) every n frames
  int rays = 4000;
  int iterations = 13;
  int first_frame_iterations = 200;
  double lr_grid = 5e-2;
  double lr_decoder = 5e-3;        // beta learns with the decoders
  double lr_pose = 1e-3;
  LossWeights weights{5, 0.1, 200, 10, 5};
  Reweighting reweight{true, true, false};
  double keyframe_pixel_fraction = 0.1;
  // "none" | "global" | "local" | "global+local" | "global+local+llco" (paper Table "impact_BA")
  std::string ba = "global+local+llco";
  bool optimize_keyframe_poses = true;  // BA refines keyframe poses (never the first)
  double uncertainty_threshold = 1e-3;  // beta_unc: image-level uncertainty activating local BA
  int local_window = 20;           // 19 most co-visible keyframes + the current frame
  int local_iteration_factor = 2;  // local BA / LLCO run this many times the iterations
  double loop_threshold = 0.95;    // tau_cov
  int loop_min_gap_frames = 100;
  // Bounds on the extra mapping of strategic BA (docs/slam.md "Mapping work per frame");
  // replace_periodic = false with both cooldowns 0 is the paper's schedule.
  bool replace_periodic = false;     // a local BA / LLCO on a periodic-mapping frame replaces it
  int local_ba_cooldown_frames = 0;  // frames after a local BA during which none is activated
  int llco_cooldown_frames = 0;      // frames after an LLCO during which none runs
  int covisibility_pixels = 50;
  int covisibility_points = 8;
};

struct MeshOptions {
  double voxel_m = 0.01;           // marching cubes cell
  bool write = true;               // write mesh.ply at the end of the run
  std::vector<double> bounds;      // marching-cubes box (same layout as system.bounds); empty = system.bounds
};

struct SystemOptions {
  std::string mode = "sync";       // sync (deterministic) | threaded (tracking and mapping concurrently)
  int max_lead = 5;                // threaded: frames tracking may run ahead of mapping
  uint64_t seed = 0;
  int threads = 0;                 // 0 = all cores
  int checkpoint_every = 50;       // frames between checkpoints (0 = only at the end)
  int render_every = 0;            // write renders/ every k frames (0 = off)
  std::vector<double> bounds;      // xmin xmax ymin ymax zmin zmax; empty = from the first frame
  double bounds_margin_m = 0.5;    // margin when bounds are estimated
  int max_frames = 0;              // 0 = all
  std::string label;               // the run's row name in reports (default: the preset)
};

struct SlamOptions {
  std::string preset = "paper";
  std::string family = "replica";
  FieldOptions field;
  RenderOptions render;
  TrackingOptions tracking;
  MappingOptions mapping;
  MeshOptions mesh;
  SystemOptions system;

  // Empty when every value is in range, else what is wrong (naming the key).
  std::string validate() const;
};

// Families with paper defaults.
const std::vector<std::string>& dataset_families();
// Defaults for a preset ("paper" | "fast") and dataset family; error on unknown names.
Result<SlamOptions> preset_options(const std::string& preset, const std::string& family);
// Reads every key present in `cfg` into `opt` (the current values are the defaults), then
// fails on unknown keys and out-of-range values with a message naming key and file.
Status apply_config(const Config& cfg, SlamOptions* opt);
// Writes all options as YAML (config.resolved.yaml).
std::string options_to_yaml(const SlamOptions& opt);
// Every option key with its description, for --help-config.
std::vector<std::pair<std::string, std::string>> option_keys();

}  // namespace unislam
