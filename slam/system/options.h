// Every hyperparameter of the SLAM system (docs/slam.md) as a typed option with a config key, a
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
#include "slam/field/field_options.h"
#include "slam/mapping/mapping_options.h"
#include "slam/render/render_options.h"
#include "slam/tracking/tracking_options.h"

namespace unislam {

struct MeshOptions {
  double voxel_m = 0.01;           // marching cubes cell
  bool write = true;               // write mesh.ply at the end of the run
  std::vector<double> bounds;      // marching-cubes box (same layout as system.bounds); empty = system.bounds
  // Mesh only the space some keyframe observed: its view up to its measured depth plus the
  // truncation band (slam/mesh/observed_space.h); false: the whole box, as the paper's meshes.
  bool observed_only = true;
};

enum class RunMode { kSync, kThreaded };  // system.mode
enum class Preset { kPaper, kFast };
enum class DatasetFamily { kReplica, kScanNet, kTum, kSynthetic };
const char* to_string(RunMode m);       // sync | threaded
const char* to_string(Preset p);        // paper | fast
const char* to_string(DatasetFamily f); // replica | scannet | tum | synthetic
Result<RunMode> parse_run_mode(const std::string& name);
Result<Preset> parse_preset(const std::string& name);
Result<DatasetFamily> parse_dataset_family(const std::string& name);

struct SystemOptions {
  RunMode mode = RunMode::kSync;   // sync (deterministic) | threaded (tracking and mapping concurrently)
  int max_lead = 5;                // threaded: frames tracking may run ahead of mapping
  uint64_t seed = 0;
  int threads = 0;                 // 0 = all cores
  int checkpoint_every = 50;       // frames between checkpoints (0 = only at the end)
  int render_every = 0;            // write renders/ every k frames (0 = off)
  // false: frame k is rendered when the loop has mapped it, from the map as it was then; true:
  // after the last frame, from the final map at the final trajectory (docs/evaluation.md).
  bool render_final = false;
  // true: a render places its near-surface samples around the frame's measured depth (as the
  // reference code's evaluation renders), so the sensor's depth is an input of the image; false:
  // the samples come from the model alone (docs/evaluation.md).
  bool render_depth_guide = false;
  std::vector<double> bounds;      // xmin xmax ymin ymax zmin zmax; empty = from the first frame
  double bounds_margin_m = 0.5;    // margin when bounds are estimated
  int max_frames = 0;              // 0 = all
  std::string label;               // the run's row name in reports (default: the preset)
};

// Every config section is the options struct of the component that reads it.
struct SlamOptions {
  Preset preset = Preset::kPaper;
  DatasetFamily family = DatasetFamily::kReplica;
  field::FieldOptions field;
  render::RenderOptions render;
  TrackingOptions tracking;
  MappingOptions mapping;
  MeshOptions mesh;
  SystemOptions system;

  // Ok when every value is in range, else what is wrong (naming the key).
  Status Check() const;
};

// Families with paper defaults, by name.
const std::vector<std::string>& dataset_families();
// Defaults for a preset and dataset family.
SlamOptions preset_options(Preset preset, DatasetFamily family);
// The same by name ("paper" | "fast", a family name); error on unknown names.
Result<SlamOptions> preset_options(const std::string& preset, const std::string& family);
// Reads every key present in `cfg` into `opt` (the current values are the defaults), then
// fails on unknown keys and out-of-range values with a message naming key and file.
Status apply_config(const Config& cfg, SlamOptions* opt);
// Writes all options as YAML (config.resolved.yaml).
std::string options_to_yaml(const SlamOptions& opt);
// Every option key (and "preset", "dataset") with its value as text: numbers that read back
// exactly, lists as "[a, b]", enums by name. A checkpoint's fingerprint is made of these.
std::vector<std::pair<std::string, std::string>> option_values(const SlamOptions& opt);
// Every option key with its description, for --help-config.
std::vector<std::pair<std::string, std::string>> option_keys();

}  // namespace unislam
