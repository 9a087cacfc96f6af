// Logging to stderr with levels; library code never writes to stdout (house rule 3). A log file
// (LogFileSink) may receive a copy of every line, each with a UTC timestamp.
#pragma once

#include <memory>
#include <sstream>
#include <string>

#include "core/status.h"

namespace unislam {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3, kQuiet = 4 };

void set_log_level(LogLevel level);
LogLevel log_level();
// Parses debug|info|warning|error|quiet; returns false on an unknown name.
bool parse_log_level(const std::string& name, LogLevel* out);
void log_message(LogLevel level, const std::string& message);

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

inline void log_debug(const std::string& m) { log_message(LogLevel::kDebug, m); }
inline void log_info(const std::string& m) { log_message(LogLevel::kInfo, m); }
inline void log_warning(const std::string& m) { log_message(LogLevel::kWarning, m); }
inline void log_error(const std::string& m) { log_message(LogLevel::kError, m); }

// Stream-style: UNISLAM_LOG(kInfo) << "x = " << x;
class LogLine {
 public:
  explicit LogLine(LogLevel level) : level_(level) {}
  ~LogLine() { log_message(level_, stream_.str()); }
  template <class T>
  LogLine& operator<<(const T& v) {
    stream_ << v;
    return *this;
  }

 private:
  LogLevel level_;
  std::ostringstream stream_;
};

}  // namespace unislam

#define UNISLAM_LOG(level)                                              \
  if (::unislam::LogLevel::level < ::unislam::log_level()) {            \
  } else                                                                \
    ::unislam::LogLine(::unislam::LogLevel::level)
