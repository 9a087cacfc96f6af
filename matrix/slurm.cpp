// The Slurm job array of a matrix, its submission and sacct (docs/matrix.md, "On Slurm").
#include "matrix/slurm.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "core/fileutil.h"

namespace unislam::matrix {
namespace fs = std::filesystem;

namespace {

// The shell's single-quoted form of a word.
std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs a shell command; its stdout, and its exit status in *rc.
std::string capture(const std::string& cmd, int* rc) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) {
    *rc = -1;
    return out;
  }
  char buf[4096];
  size_t n = 0;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  *rc = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

std::string jobs_file(const MatrixPlan& plan) { return plan.dir + "/slurm/jobs"; }

}  // namespace

Status check_slurm_options(const SlurmOptions& o) {
  if (o.cpus < 1) return Status::Error("--cpus must be >= 1, got " + std::to_string(o.cpus));
  if (o.max_parallel < 0) return Status::Error("--max-parallel must be >= 0 (0 = no limit), got " +
                                               std::to_string(o.max_parallel));
  for (const auto& [name, v] : {std::pair<const char*, const std::string&>{"--partition", o.partition},
                                {"--time", o.time}})
    if (v.find_first_of(" \t\n'\"") != std::string::npos)
      return Status::Error(std::string(name) + ": expected a word without spaces or quotes, got '" + v + "'");
  return Status::Ok();
}

std::string slurm_script(const MatrixPlan& plan, const SlurmOptions& o) {
  const int n = static_cast<int>(plan.cells.size());
  std::ostringstream s;
  s << "#!/bin/bash\n";
  s << "# The cells of the matrix " << plan.dir << " (cells.tsv), one array task each; written by\n"
    << "# `unislam matrix slurm`. A task runs its cell with `unislam matrix run`, which skips a done\n"
    << "# cell and resumes an interrupted one, so a requeued or resubmitted task is safe.\n";
  s << "#SBATCH --job-name=" << o.job_name << "\n";
  s << "#SBATCH --array=0-" << (n - 1);
  if (o.max_parallel > 0) s << "%" << o.max_parallel;
  s << "\n";
  s << "#SBATCH --output=" << plan.dir << "/cells/%a/slurm-%A_%a.log\n";
  s << "#SBATCH --requeue\n";
  s << "#SBATCH --ntasks=1\n";
  s << "#SBATCH --cpus-per-task=" << o.cpus << "\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time.empty()) s << "#SBATCH --time=" << o.time << "\n";
  s << "set -eu\n";
  s << "exec " << quote(o.exe) << " --threads \"${SLURM_CPUS_PER_TASK:-" << o.cpus << "}\" matrix run "
    << quote(plan.dir) << " --cell \"$SLURM_ARRAY_TASK_ID\"\n";
  return s.str();
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::stringstream ss(path);
  std::string dir;
  while (std::getline(ss, dir, ':'))
    if (!dir.empty() && ::access((dir + "/" + program).c_str(), X_OK) == 0) return true;
  return false;
}

Result<std::string> submit_slurm(const MatrixPlan& plan, const std::string& script_path) {
  if (!on_path("sbatch")) return Status::Error("--submit: sbatch is not on PATH (is Slurm installed here?)");
  int rc = 0;
  const std::string out = capture("sbatch --parsable " + quote(script_path) + " 2>&1", &rc);
  std::string id = out.substr(0, out.find_first_of(";\n"));
  if (rc != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    return Status::Error("sbatch " + script_path + " failed (exit " + std::to_string(rc) + "): " + out);
  if (Status s = ensure_dir(plan.dir + "/slurm"); !s) return s;
  std::string jobs;
  if (auto old = read_file(jobs_file(plan))) jobs = *old;
  if (Status s = write_file_atomic(jobs_file(plan), jobs + id + "\n"); !s) return s;
  return id;
}

std::vector<std::string> submitted_jobs(const MatrixPlan& plan) {
  std::vector<std::string> ids;
  auto text = read_file(jobs_file(plan));
  if (!text) return ids;
  std::stringstream ss(*text);
  std::string line;
  while (std::getline(ss, line))
    if (!line.empty()) ids.push_back(line);
  return ids;
}

Result<std::string> sacct_lines(const MatrixPlan& plan) {
  const auto ids = submitted_jobs(plan);
  if (ids.empty()) return Status::Error("no Slurm job submitted for this matrix (DIR/slurm/jobs is empty)");
  if (!on_path("sacct")) return Status::Error("sacct is not on PATH");
  std::string list;
  for (const auto& id : ids) list += (list.empty() ? "" : ",") + id;
  const std::string fmt = " --format=JobID%-14,JobName%-16,State%-11,ExitCode%-8,Elapsed%-10,End%-20";
  int rc = 0;
  std::string out = capture("sacct -X -j " + list + fmt + " 2>&1", &rc);
  if (rc == 0 && out.find("accounting storage is disabled") == std::string::npos) return out;
  // Without an accounting database, sacct -c reads the job completion log (jobcomp/filetxt),
  // which knows the array's tasks by their raw job ids only: those the cells recorded.
  std::string raw = list;
  for (const auto& c : plan.cells)
    if (auto id = read_file(cell_paths(plan, c.index).dir + "/slurm_job_id")) {
      std::string s = *id;
      while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
      if (!s.empty() && s.find_first_not_of("0123456789") == std::string::npos) raw += "," + s;
    }
  // stderr dropped: this sacct complains about the log's array fields it does not parse.
  out = capture("sacct -c -j " + raw + fmt + " 2>/dev/null", &rc);
  if (rc != 0) return Status::Error("sacct failed (exit " + std::to_string(rc) + "): " + out);
  return "(from the job completion log, sacct -c: array tasks by their raw job ids, as the cells record them)\n" + out;
}

}  // namespace unislam::matrix
