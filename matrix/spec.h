// The benchmark matrix's spec (docs/matrix.md): datasets x presets (or config files) x seeds x
// named --set variants, the evaluations each run gets and the report of them all. Read from YAML
// with every key checked (an unknown key, a missing dataset or a bad value is an error naming the
// file, the line, the key and what was expected), and written back in one canonical form, the
// resolved spec a matrix folder keeps (spec.resolved.yaml).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/status.h"
#include "eval/metric_files.h"

namespace unislam::matrix {

// A `synth:` recipe: the options of `unislam synth` that shape the sequence.
struct SynthRecipe {
  std::string scene = "room";
  std::string variant = "clean";  // clean | degraded | sensor
  int width = 640, height = 480;
  int frames = 300;
  uint64_t seed = 0;
};

struct MatrixDataset {
  std::string name;  // the scene's name in the report (the folder's name)
  std::string path;  // a folder any loader reads (absolute); empty for a recipe until planned
  std::optional<SynthRecipe> synth;
};

// One entry of `presets` (preset set, config empty) or of `configs` (config set: a YAML file
// `unislam run --config` reads; its own `preset` key, else paper, chooses the preset).
struct MatrixRunConfig {
  std::string name;    // the preset's name, or the config file's stem
  std::string preset;  // "" for a config file without a preset override
  std::string config;  // absolute path, or ""
};

using Overrides = std::vector<std::pair<std::string, std::string>>;  // key -> value text, in order

struct MatrixVariant {
  std::string name;
  Overrides sets;
};

struct MatrixEvaluation {
  eval::MetricKind kind = eval::MetricKind::kTraj;
  std::string protocol;  // mesh and depth-l1: a named protocol of docs/evaluation.md
  int every = 1;         // render: frames whose number is a multiple of it
  int views = -1;        // depth-l1: virtual views (negative: the protocol's count)
  bool unseen = true;    // depth-l1: views avoid the dataset's unseen.ply when present
};

// `report.ablations`: a table per group and scene, the group's variants as rows, the paper's
// rows of the same ablation appended (reports/ablation_report.h).
struct MatrixAblation {
  std::string name;
  std::string caption;
  Overrides rows;     // variant name -> the row's text, in table order
  std::string paper;  // "" or reweighting | ba | design
};

struct MatrixReport {
  std::vector<std::string> formats = {"md", "tex", "csv", "json"};  // md | tex | csv | json | html
  std::string reference;  // "" or a dataset whose published tables are appended (replica)
  bool pareto = false;    // the Pareto study instead of the tables
  std::vector<MatrixAblation> ablations;  // tables written before the generic ones
};

struct MatrixSpec {
  std::vector<MatrixDataset> datasets;
  std::vector<MatrixRunConfig> runs;
  std::vector<int64_t> seeds;
  std::vector<MatrixVariant> variants;
  Overrides sets;  // `set`: overrides of every cell, before the variant's
  std::vector<MatrixEvaluation> evaluations;
  int threads = 0;     // per cell; 0 = the cores divided among the cells running at once
  bool resume = true;  // an interrupted cell goes on from its checkpoint; false: it starts again
  MatrixReport report;
};

// Parses a spec. `file` names it in messages; relative paths (datasets, configs) are taken
// relative to `base_dir`. Checks the shape and values only; check_spec() (matrix/plan.h) checks
// the files and every cell's options.
Result<MatrixSpec> parse_spec(const std::string& yaml_text, const std::string& file, const std::string& base_dir);
Result<MatrixSpec> load_spec(const std::string& path);

// Applies `KEY=YAML` overrides to a spec's text before it is parsed (docs/matrix.md, "Overrides"):
// a top-level key is replaced (`seeds=[0]`), `synth.KEY=V` sets KEY of every synth: recipe
// (`synth.size=64x48`), and `variants.only=[a, b]` keeps the named variants (each must exist).
Result<std::string> apply_spec_overrides(const std::string& yaml_text, const std::string& file,
                                         const std::vector<std::string>& overrides);

// The canonical YAML of a spec (absolute paths, every default spelled out); parse_spec reads it
// back to the same spec. Two specs plan the same matrix exactly when these texts are equal.
std::string resolved_spec_yaml(const MatrixSpec& spec);
// The resolved YAML of what decides the cells (everything but `report`): two specs with equal
// texts here plan the same cells and results, and differ at most in how they are reported.
std::string cells_spec_yaml(const MatrixSpec& spec);

// "--set KEY=VALUE" text of an override, as `unislam run --set` takes it.
std::string override_text(const std::pair<std::string, std::string>& kv);

}  // namespace unislam::matrix
