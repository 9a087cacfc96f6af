// Thread-safe stderr logger with an optional log file.
#include "core/log.h"
#include "core/log_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <mutex>
#include <vector>

namespace unislam {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::kInfo)};
std::mutex g_mutex;
std::vector<int> g_files;  // the open LogFileSinks' descriptors, guarded by g_mutex
const char* kTags[] = {"debug", "info", "warning", "error", ""};

// The whole line in one write (retried on a short write), so that lines never interleave and a
// crash cuts at most the line being written.
void write_line(int fd, const std::string& line) {
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // a full disk must not stop the run; stderr still has the line
    done += static_cast<size_t>(n);
  }
}

std::string file_line(LogLevel level, const std::string& message) {
  return log_timestamp_now() + " [" + kTags[static_cast<int>(level)] + "] " + message + "\n";
}
}  // namespace

std::string log_timestamp_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t secs = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[96];  // room for any int the fields could hold (-Wformat-truncation)
  std::snprintf(buf, sizeof(buf), "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

Result<std::unique_ptr<LogFileSink>> LogFileSink::open(const std::string& path, bool append) {
  std::lock_guard<std::mutex> lock(g_mutex);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC | (append ? 0 : O_TRUNC), 0644);
  if (fd < 0) return error_at(path, std::string("cannot open the log file: ") + std::strerror(errno));
  g_files.push_back(fd);
  return std::unique_ptr<LogFileSink>(new LogFileSink(fd));
}

LogFileSink::~LogFileSink() {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_files.erase(std::remove(g_files.begin(), g_files.end(), fd_), g_files.end());
  ::close(fd_);
}

void LogFileSink::write_only_to_file(LogLevel level, const std::string& message) {
  std::lock_guard<std::mutex> lock(g_mutex);
  write_line(fd_, file_line(level, message));
}

void set_log_level(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel log_level() { return static_cast<LogLevel>(g_level.load()); }

bool parse_log_level(const std::string& name, LogLevel* out) {
  if (name == "debug") *out = LogLevel::kDebug;
  else if (name == "info") *out = LogLevel::kInfo;
  else if (name == "warning") *out = LogLevel::kWarning;
  else if (name == "error") *out = LogLevel::kError;
  else if (name == "quiet") *out = LogLevel::kQuiet;
  else return false;
  return true;
}

void log_message(LogLevel level, const std::string& message) {
  if (static_cast<int>(level) < g_level.load()) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "[%s] %s\n", kTags[static_cast<int>(level)], message.c_str());
  std::fflush(stderr);
  if (!g_files.empty()) {
    const std::string line = file_line(level, message);
    for (int fd : g_files) write_line(fd, line);
  }
}

}  // namespace unislam
