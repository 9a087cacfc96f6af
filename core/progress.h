// A progress bar for long loops on stderr; silent when stderr is not a terminal (CI logs).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace unislam {

class ProgressBar {
 public:
  ProgressBar(int64_t total, std::string label);
  ~ProgressBar();
  // Advances by n and redraws at most ~10 times a second; `suffix` is shown after the counter.
  void tick(int64_t n = 1, const std::string& suffix = "");
  void finish();
  bool enabled() const { return enabled_; }

 private:
  void draw(const std::string& suffix);
  int64_t total_, done_ = 0;
  std::string label_;
  bool enabled_, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

// True when stderr is an interactive terminal.
bool stderr_is_terminal();

}  // namespace unislam
