// Progress of long loops on stderr. On a terminal: a bar redrawn in place. Without one (a pipe,
// a file, CI, a Slurm job's log): an info log line (core/log.h) when another tenth of the step
// is done, but never within 10 s of the step's start or of the previous line; and, when any was
// written, one at the end ("... | done"). So a step shorter than 10 s writes nothing, a longer
// one at most 10 lines plus the end line, and no two but the end line within 10 s. The README
// ("Progress without a terminal") says the same.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace unislam {

// kAuto: kBar on a terminal, else kLines.
enum class ProgressMode { kAuto, kBar, kLines, kOff };

// The seconds of a monotonic clock: steady_clock, or the test clock (progress_test_clock).
using ProgressClock = std::function<double()>;

class ProgressBar {
 public:
  static constexpr double kLineIntervalS = 10.0;  // at least this long between two lines
  static constexpr int kLineSteps = 10;           // a line per tenth of the total at most

  ProgressBar(int64_t total, std::string label);
  // For tests: the mode, the clock and where the lines go (default log_info).
  ProgressBar(int64_t total, std::string label, ProgressMode mode, ProgressClock clock,
              std::function<void(const std::string&)> line_sink = {});
  ~ProgressBar();
  // Advances by n; a bar redraws at most ~10 times a second, lines follow the rule above;
  // `suffix` is shown after the counter.
  void tick(int64_t n = 1, const std::string& suffix = "");
  void finish();
  // Whether a bar is drawn (a terminal); lines may still be written when false.
  bool enabled() const { return mode_ == ProgressMode::kBar; }
  int lines_written() const { return lines_; }

 private:
  void draw(const std::string& suffix);
  void line(double now, const std::string& suffix);
  int64_t total_, done_ = 0;
  std::string label_;
  ProgressMode mode_;
  ProgressClock clock_;
  std::function<void(const std::string&)> sink_;
  bool finished_ = false;
  double start_ = 0, last_draw_ = 0, last_line_ = 0;
  int64_t last_line_step_ = 0;  // the tenth of the total the last line was at
  int lines_ = 0;
};

// True when stderr is an interactive terminal.
bool stderr_is_terminal();

// The clock every ProgressBar uses by default: steady_clock, unless the test-only environment
// variable UNISLAM_TEST_PROGRESS_CLOCK=S is set, when each reading is S seconds after the
// previous one (from 0), so that a test through the command line sees lines at a rate that
// does not depend on how fast the machine is.
ProgressClock default_progress_clock();

}  // namespace unislam
