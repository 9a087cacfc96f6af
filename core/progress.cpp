// ProgressBar implementation.
#include "core/progress.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "core/log.h"

namespace unislam {

bool stderr_is_terminal() { return isatty(fileno(stderr)) != 0; }

ProgressClock default_progress_clock() {
  static const double step = [] {
    const char* v = std::getenv("UNISLAM_TEST_PROGRESS_CLOCK");
    return v != nullptr && *v != '\0' ? std::atof(v) : 0.0;
  }();
  if (step > 0) {
    return [] {
      static std::atomic<long> readings{0};
      return step * static_cast<double>(readings++);
    };
  }
  return [] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  };
}

ProgressBar::ProgressBar(int64_t total, std::string label)
    : ProgressBar(total, std::move(label), ProgressMode::kAuto, default_progress_clock()) {}

ProgressBar::ProgressBar(int64_t total, std::string label, ProgressMode mode, ProgressClock clock,
                         std::function<void(const std::string&)> line_sink)
    : total_(total), label_(std::move(label)),
      mode_(mode == ProgressMode::kAuto ? (stderr_is_terminal() ? ProgressMode::kBar : ProgressMode::kLines) : mode),
      clock_(std::move(clock)), sink_(line_sink ? std::move(line_sink) : [](const std::string& m) { log_info(m); }) {
  start_ = last_draw_ = last_line_ = clock_();
}

ProgressBar::~ProgressBar() { finish(); }

void ProgressBar::tick(int64_t n, const std::string& suffix) {
  done_ += n;
  if (mode_ == ProgressMode::kOff) return;
  const double now = clock_();
  if (mode_ == ProgressMode::kLines) {
    const int64_t step = total_ > 0 ? done_ * kLineSteps / total_ : last_line_step_ + 1;
    if (step > last_line_step_ && now - last_line_ >= kLineIntervalS) {
      last_line_ = now;
      last_line_step_ = step;
      line(now, suffix);
    }
    return;
  }
  if (done_ < total_ && now - last_draw_ < 0.1) return;
  last_draw_ = now;
  draw(suffix);
}

void ProgressBar::line(double now, const std::string& suffix) {
  const double secs = now - start_;
  char buf[160];
  if (total_ > 0) {
    const double frac = static_cast<double>(done_) / static_cast<double>(total_);
    const int n = std::snprintf(buf, sizeof(buf), "%s: %lld/%lld (%.0f %%) after %.0f s", label_.c_str(),
                                static_cast<long long>(done_), static_cast<long long>(total_), 100.0 * frac, secs);
    if (done_ > 0 && done_ < total_ && n > 0 && n < static_cast<int>(sizeof(buf)))
      std::snprintf(buf + n, sizeof(buf) - static_cast<size_t>(n), ", about %.0f s left", secs * (1.0 - frac) / frac);
  } else {
    std::snprintf(buf, sizeof(buf), "%s: %lld after %.0f s", label_.c_str(), static_cast<long long>(done_), secs);
  }
  ++lines_;
  sink_(std::string(buf) + (suffix.empty() ? "" : " | " + suffix));
}

void ProgressBar::draw(const std::string& suffix) {
  const double frac = total_ > 0 ? static_cast<double>(done_) / static_cast<double>(total_) : 1.0;
  const int width = 30;
  const int filled = static_cast<int>(frac * width + 0.5);
  const double secs = clock_() - start_;
  std::string bar(filled > width ? width : filled, '#');
  bar.resize(width, '.');
  std::fprintf(stderr, "\r%s [%s] %lld/%lld %.1fs %s\033[K", label_.c_str(), bar.c_str(),
               static_cast<long long>(done_), static_cast<long long>(total_), secs, suffix.c_str());
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (finished_) return;
  finished_ = true;
  if (mode_ == ProgressMode::kBar) {
    draw("");
    std::fprintf(stderr, "\n");
  } else if (mode_ == ProgressMode::kLines && lines_ > 0 && !(total_ > 0 && last_line_step_ >= kLineSteps)) {
    line(clock_(), "done");
  }
}

}  // namespace unislam
