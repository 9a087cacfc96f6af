// Runs the built command-line tool (or any command) and captures its exit status, stdout and
// stderr. The tool's path comes from the compile definition UNISLAM_BIN (the one name for it:
// tests/CMakeLists.txt files set it with $<TARGET_FILE:unislam>).
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "tests/support/temp_dir.h"

namespace unislam::test {

struct ToolRun {
  int rc = -1;      // exit status; -1 when the command did not exit normally
  std::string out;  // stdout
  std::string err;  // stderr
};

inline std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// `program args` through /bin/sh (args may quote and redirect), stdout and stderr each into a
// file of a fresh temporary folder, read back after the command ends.
inline ToolRun run_command(const std::string& program, const std::string& args) {
  const TempDir scratch;
  const std::string out = scratch.file("stdout.txt"), err = scratch.file("stderr.txt");
  const std::string cmd = "'" + program + "' " + args + " > '" + out + "' 2> '" + err + "'";
  const int status = std::system(cmd.c_str());
  ToolRun r;
  r.rc = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text_file(out);
  r.err = read_text_file(err);
  return r;
}

// A log file's lines (core/log.h LogFileSink, a run's run.log) with the leading UTC timestamp
// `2026-12-20T03:45:12.345Z ` taken off each, so they compare with the stderr lines; a line
// without one becomes "(no timestamp) LINE", which no stderr line equals.
inline std::string strip_log_timestamps(const std::string& log) {
  static const std::regex stamp(R"(^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z )");
  std::istringstream in(log);
  std::string line, out;
  while (std::getline(in, line))
    out += (std::regex_search(line, stamp) ? std::regex_replace(line, stamp, "") : "(no timestamp) " + line) + "\n";
  return out;
}

#ifdef UNISLAM_BIN
// The unislam tool with `args`.
inline ToolRun run_unislam(const std::string& args) { return run_command(UNISLAM_BIN, args); }
#endif

}  // namespace unislam::test
