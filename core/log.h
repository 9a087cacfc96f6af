// Logging to stderr with levels; library code never writes to stdout (house rule 3).
#pragma once

#include <sstream>
#include <string>

namespace unislam {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3, kQuiet = 4 };

void set_log_level(LogLevel level);
LogLevel log_level();
// Parses debug|info|warning|error|quiet; returns false on an unknown name.
bool parse_log_level(const std::string& name, LogLevel* out);
void log_message(LogLevel level, const std::string& message);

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
