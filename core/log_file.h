// A copy of the log (core/log.h) in a file, for the duration of a run: `unislam run` keeps its
// run directory's run.log with it (slam/system/slam_system.cpp).
#pragma once

#include <memory>
#include <string>

#include "core/log.h"
#include "core/status.h"

namespace unislam {

// While alive, every line log_message prints (same level filter) is also appended to a file as
// `2026-12-20T03:45:12.345Z [info] message`. Each line is one write(2) on a descriptor opened
// with O_APPEND and no user-space buffer, so a crash or a kill leaves every line logged before
// it. Sinks open at the same time each get every line; destroying one detaches and closes it.
class LogFileSink {
 public:
  // `append` keeps what the file holds (a resumed run), else it is truncated.
  static Result<std::unique_ptr<LogFileSink>> open(const std::string& path, bool append);
  ~LogFileSink();
  LogFileSink(const LogFileSink&) = delete;
  LogFileSink& operator=(const LogFileSink&) = delete;
  // A line for the file alone, e.g. the failure the caller will print itself.
  void write_only_to_file(LogLevel level, const std::string& message);

 private:
  explicit LogFileSink(int fd) : fd_(fd) {}
  int fd_;
};

// `2026-12-20T03:45:12.345Z`: the current UTC time as the log file writes it.
std::string log_timestamp_now();

}  // namespace unislam
