// A planned matrix as a Slurm job array (`unislam matrix slurm`, docs/matrix.md, "On Slurm"):
// one array task per cell, each `unislam matrix run DIR --cell $SLURM_ARRAY_TASK_ID`, which is
// idempotent, so `--requeue` and resubmission are safe. The job ids submitted are kept in
// DIR/slurm/jobs, one a line, for `matrix status` to ask sacct about.
#pragma once

#include <string>
#include <vector>

#include "core/status.h"
#include "matrix/plan.h"

namespace unislam::matrix {

struct SlurmOptions {
  std::string exe;        // the unislam binary, absolute
  std::string partition;  // "" = the cluster's default
  std::string time;       // "" = the partition's default; else sbatch --time (e.g. 2:00:00)
  int cpus = 1;           // --cpus-per-task, and the cell's --threads
  int max_parallel = 0;   // %K of --array; 0 = no limit
  std::string job_name = "unislam-matrix";
};

// The sbatch script: #SBATCH lines (--array=0-N[%K], per-task logs DIR/cells/%a/slurm-%A_%a.log,
// --requeue, --cpus-per-task, partition and time when given), then the cell's command.
std::string slurm_script(const MatrixPlan& plan, const SlurmOptions& options);

// Checks the options (cpus >= 1, max_parallel >= 0, names without spaces or newlines).
Status check_slurm_options(const SlurmOptions& options);

// Runs `sbatch --parsable SCRIPT`; the job id (recorded in DIR/slurm/jobs).
Result<std::string> submit_slurm(const MatrixPlan& plan, const std::string& script_path);

// The job ids recorded by submit_slurm, oldest first.
std::vector<std::string> submitted_jobs(const MatrixPlan& plan);

// Whether a program is on PATH.
bool on_path(const std::string& program);

// `sacct` lines of the recorded jobs (JobID, JobName, State, ExitCode, Elapsed, End), from the
// accounting database, or, when accounting storage is off, with `sacct -c` from the job
// completion log (jobcomp/filetxt) for the raw job ids the cells recorded
// (DIR/cells/I/slurm_job_id); an error saying why there are none otherwise.
Result<std::string> sacct_lines(const MatrixPlan& plan);

}  // namespace unislam::matrix
