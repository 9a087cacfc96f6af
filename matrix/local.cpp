// The local scheduler of a matrix: child processes, N at a time (docs/matrix.md, "Locally").
#include "matrix/local.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>

extern char** environ;

namespace unislam::matrix {

namespace {

using Clock = std::chrono::steady_clock;

volatile sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }

// SIGTERM, SIGINT and SIGHUP set g_stop_signal while alive (no SA_RESTART, so waitpid returns
// EINTR), and the previous handlers come back afterwards.
class StopSignals {
 public:
  StopSignals() {
    g_stop_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &sa, &old_[i]);
  }
  ~StopSignals() {
    for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &old_[i], nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  static constexpr int kSignals[3] = {SIGTERM, SIGINT, SIGHUP};
  struct sigaction old_[3] {};
};

// Starts `unislam [--log-level L] --threads T matrix run DIR --cell I`, stdout and stderr
// appended to the cell's stderr.log (what the process prints besides its log: a crash's last
// words).
Result<pid_t> spawn_cell(const MatrixPlan& plan, int index, const LocalOptions& o) {
  std::vector<std::string> args = {o.exe};
  if (!o.log_level.empty()) args.insert(args.end(), {"--log-level", o.log_level});
  args.insert(args.end(), {"--threads", std::to_string(o.threads), "matrix", "run", plan.dir, "--cell",
                           std::to_string(index)});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string out = cell_paths(plan, index).stderr_log;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, o.exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return Status::Error("cannot start " + o.exe + " for cell " + std::to_string(index) + ": " +
                                    std::strerror(rc));
  return pid;
}

}  // namespace

int threads_per_cell(const MatrixSpec& spec, int total_threads, int jobs) {
  if (spec.threads > 0) return spec.threads;
  return std::max(1, total_threads / std::max(1, jobs));
}

std::string format_duration(double seconds) {
  const long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof(buf), "%ldh%02ldm", s / 3600, (s % 3600) / 60);
  else if (s >= 60)
    std::snprintf(buf, sizeof(buf), "%ldm%02lds", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof(buf), "%lds", s);
  return buf;
}

Result<LocalResult> run_local(const MatrixPlan& plan, const LocalOptions& o,
                              const std::function<void(const LocalProgress&)>& on_progress) {
  LocalResult result;
  LocalProgress p;
  p.total = static_cast<int>(plan.cells.size());
  std::deque<int> queue;
  for (const auto& c : plan.cells) {
    const CellState s = cell_state(plan, c.index);
    if (s == CellState::kDone) {
      ++p.done;
    } else if (s == CellState::kRunning) {
      ++result.skipped_running;  // another process runs it; it writes its own markers
    } else {
      queue.push_back(c.index);
    }
  }
  p.pending = static_cast<int>(queue.size());
  const int jobs = std::max(1, o.jobs);
  std::map<pid_t, std::pair<int, Clock::time_point>> running;
  double finished_s = 0;
  int finished = 0;
  auto report = [&](const std::string& event) {
    p.running = static_cast<int>(running.size());
    p.pending = static_cast<int>(queue.size());
    // Remaining cells times the mean wall time of a cell finished in this session, over the
    // cells that run at once.
    p.eta_s = finished > 0 ? (finished_s / finished) * (p.pending + p.running) / jobs : -1;
    p.event = event;
    if (on_progress) on_progress(p);
  };
  report("start: " + std::to_string(p.done) + " of " + std::to_string(p.total) + " cells done before, " +
         std::to_string(queue.size()) + " to run" +
         (result.skipped_running ? ", " + std::to_string(result.skipped_running) + " running elsewhere" : ""));
  const StopSignals stop;
  while (!queue.empty() || !running.empty()) {
    if (g_stop_signal != 0) {
      // Stopped: the running cells get the signal too (each leaves its `running` marker, so it
      // shows as interrupted and resumes next time), then the scheduler returns.
      const int sig = g_stop_signal;
      for (const auto& [pid, cell] : running) kill(pid, SIGTERM);
      for (const auto& [pid, cell] : running) waitpid(pid, nullptr, 0);
      return Status::Error(std::string("stopped by ") + strsignal(sig) + " with " + std::to_string(running.size()) +
                           " cell(s) running (interrupted: start `unislam matrix local` again to resume them)");
    }
    while (!queue.empty() && static_cast<int>(running.size()) < jobs) {
      const int cell = queue.front();
      queue.pop_front();
      auto pid = spawn_cell(plan, cell, o);
      if (!pid) return pid.status();
      running[*pid] = {cell, Clock::now()};
      ++result.ran;
      report("cell " + std::to_string(cell) + " started (" + plan.cells[cell].label + ")");
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      return Status::Error(std::string("waitpid: ") + std::strerror(errno));
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;  // not one of ours
    const auto [cell, t0] = it->second;
    running.erase(it);
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0 && cell_state(plan, cell) == CellState::kDone;
    if (ok) {
      ++p.done;
      ++result.done;
      finished_s += secs;
      ++finished;
    } else {
      ++p.failed;
      ++result.failed;
      result.failed_cells.push_back(cell);
    }
    report("cell " + std::to_string(cell) + (ok ? " done (" : " FAILED (") + plan.cells[cell].label + ", " +
           format_duration(secs) + (ok ? ")" : "; see " + cell_paths(plan, cell).log + ")"));
  }
  return result;
}

}  // namespace unislam::matrix
