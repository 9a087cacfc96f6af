// A planned matrix folder (docs/matrix.md, "The matrix folder"): the spec expanded into cells,
// one run plus its evaluations each, the synthesised datasets, and each cell's state as marker
// files. DIR/spec.resolved.yaml is the plan's identity (a folder planned from another spec is
// refused), DIR/cells.tsv the list of cells, DIR/cells/I/ a cell's markers and logs.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/status.h"
#include "datasets/dataset_options.h"
#include "matrix/spec.h"
#include "slam/system/options.h"

namespace unislam::matrix {

struct MatrixCell {
  int index = 0;
  std::string label;  // SCENE/[RUN/]VARIANT/sSEED: unique, the run directory below DIR/runs
  size_t dataset = 0, run = 0, variant = 0;
  int64_t seed = 0;
  std::string run_dir;  // absolute
};

// Seeds outermost (a partial matrix already holds every configuration once), then datasets,
// presets or configs, variants. The run's part of the label only when there are several.
std::vector<MatrixCell> expand_cells(const MatrixSpec& spec, const std::string& matrix_dir);

// The system.label of a cell's run: the variant's name, prefixed by the preset or config name
// when the matrix has several (so the report never merges runs of two presets as seeds).
std::string run_label(const MatrixSpec& spec, const MatrixCell& cell);
// The same label for run configuration `run` and the variant named `variant`.
std::string run_label(const MatrixSpec& spec, size_t run, const std::string& variant);

struct MatrixPlan {
  std::string dir;  // absolute
  MatrixSpec spec;  // dataset paths filled in (recipes: DIR/data/NAME)
  std::vector<MatrixCell> cells;
};

// Writes DIR/spec.resolved.yaml (refused when DIR holds another plan or files that are no plan),
// synthesises each recipe into DIR/data/NAME (aside, then renamed; a folder holding the same
// recipe is kept), creates DIR/cells/I/ and writes DIR/cells.tsv last. `on_synth` is told each
// recipe it renders. Planning the same spec again changes nothing that exists.
Result<MatrixPlan> plan_matrix(const MatrixSpec& spec, const std::string& dir,
                               const std::function<void(const std::string&)>& on_synth = {});
// A planned folder (cells.tsv present), read back from its spec.resolved.yaml.
Result<MatrixPlan> load_plan(const std::string& dir);

std::string cells_tsv(const MatrixPlan& plan);

// A cell's options, resolved as `unislam run` resolves its flags: the config file (configs:),
// `set`, then the variant's overrides on a Config; the preset is the variant's `preset`
// override, else the entry of presets:, else the config's own, else paper; the family is the
// config's `dataset`, else `family` (the dataset's loader type); then seed, label and threads.
struct CellOptions {
  SlamOptions slam;
  DatasetOptions dataset;
};
Result<CellOptions> cell_options(const MatrixSpec& spec, size_t run, size_t variant, const std::string& family,
                                 int64_t seed, const std::string& label, int threads);

// Everything that needs the files: dataset folders open (recipes are checked as `unislam synth`
// checks them), config files load, and every (dataset, run, variant) resolves its options; the
// message names `file` and the variant.
Status check_spec(const MatrixSpec& spec, const std::string& file);

// The marker files of a cell, in DIR/cells/I/.
struct CellPaths {
  std::string dir, log, done, failed, running, lock, ran, stderr_log;
};
CellPaths cell_paths(const MatrixPlan& plan, int index);

enum class CellState { kPending, kRunning, kInterrupted, kDone, kFailed };
const char* to_string(CellState s);
// done: the `done` marker; failed: the `failed` marker; running: a process holds the cell's lock;
// interrupted: a `running` marker that no process holds (killed); pending: none of these.
CellState cell_state(const MatrixPlan& plan, int index);

// The exclusive lock of a cell (flock on DIR/cells/I/lock), held while a process runs it.
class CellLock {
 public:
  // Not acquired (held() false) when another process holds it.
  explicit CellLock(const std::string& path);
  ~CellLock();
  CellLock(const CellLock&) = delete;
  CellLock& operator=(const CellLock&) = delete;
  bool held() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

}  // namespace unislam::matrix
