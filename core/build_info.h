// What built this binary and what it runs on: the facts besides the options and the data that
// change a run's numbers and speed (stats.json "provenance", docs/slam.md). The strings come
// from sources cmake/build_info.cmake generates.
#pragma once

#include <string>

namespace unislam {

struct BuildInfo {
  std::string version;     // the project version (UNISLAM_VERSION)
  std::string git_commit;  // `git describe --always --dirty` of the source tree, or "unknown"
  std::string compiler;    // CMake's compiler id and version, e.g. "GNU 12.2.0"
  std::string build_type;  // CMAKE_BUILD_TYPE
  std::string cxx_flags;   // the flags every project source was compiled with
  bool native = false;     // built for the build machine's CPU (UNISLAM_NATIVE, -march=native)
  bool avx2 = false, avx512 = false;  // the instruction sets compiled in (AVX-512 hash-grid paths)
};

const BuildInfo& build_info();

// The "model name" of the first processor in /proc/cpuinfo, or "unknown" where there is none.
std::string cpu_model();
// The same from cpuinfo text (for tests and other sources).
std::string cpu_model_from_cpuinfo(const std::string& text);

}  // namespace unislam
