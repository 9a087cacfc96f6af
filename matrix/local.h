// Running a planned matrix on this machine (`unislam matrix local`): every unfinished cell as a
// child process `unislam matrix run DIR --cell I`, N at a time, the threads divided among them.
// A cell is a process of its own so that a crash or a kill stops one cell, its log is its own,
// and a cell run here is exactly the cell a Slurm task runs (docs/matrix.md).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/status.h"
#include "matrix/plan.h"

namespace unislam::matrix {

struct LocalOptions {
  std::string exe;        // the unislam binary
  int jobs = 1;           // cells at once
  int threads = 0;        // threads per cell (> 0)
  std::string log_level;  // passed to each cell ("" = the tool's default)
};

struct LocalProgress {
  int total = 0, done = 0, failed = 0, running = 0, pending = 0;
  double eta_s = -1;  // < 0: unknown (no cell finished in this session yet)
  std::string event;  // what just happened ("cell 3 done (room/full/s0, 12.5 s)")
};

struct LocalResult {
  int ran = 0, done = 0, failed = 0, skipped_running = 0;
  std::vector<int> failed_cells;
};

// The threads of one cell: the spec's `threads`, else max(1, total / jobs).
int threads_per_cell(const MatrixSpec& spec, int total_threads, int jobs);

// Runs the cells not done (failed and interrupted ones again; one another process holds is left
// to it), at most `jobs` at once; `on_progress` hears each start and end. SIGTERM, SIGINT or
// SIGHUP stops it: the running cells get SIGTERM (they stay interrupted, to resume next time),
// and the result is an error naming the signal.
Result<LocalResult> run_local(const MatrixPlan& plan, const LocalOptions& options,
                              const std::function<void(const LocalProgress&)>& on_progress);

// "3m05s" / "1h02m" / "12s".
std::string format_duration(double seconds);

}  // namespace unislam::matrix
