// Build provenance (see build_info.h).
#include "core/build_info.h"

#include <sstream>

#include "core/fileutil.h"

namespace unislam {
namespace detail {
// Defined in the generated $BUILD_DIR/generated/build_config.cpp and
// $BUILD_DIR/generated/git_commit.cpp (cmake/build_info.cmake).
extern const char* const kCompiler;
extern const char* const kBuildType;
extern const char* const kCxxFlags;
extern const bool kNativeBuild;
extern const char* const kGitCommit;
}  // namespace detail

const BuildInfo& build_info() {
  static const BuildInfo info = [] {
    BuildInfo b;
    b.version = UNISLAM_VERSION;
    b.git_commit = detail::kGitCommit;
    b.compiler = detail::kCompiler;
    b.build_type = detail::kBuildType;
    b.cxx_flags = detail::kCxxFlags;
    b.native = detail::kNativeBuild;
    // This file is compiled with the same flags as the rest (unislam_flags), so the macros say
    // which of the instruction-set paths the other sources compiled in.
#if defined(__AVX2__)
    b.avx2 = true;
#endif
#if defined(__AVX512F__)
    b.avx512 = true;
#endif
    return b;
  }();
  return info;
}

std::string cpu_model_from_cpuinfo(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) != 0) continue;
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    const size_t start = line.find_first_not_of(" \t", colon + 1);
    if (start == std::string::npos) return "unknown";
    const size_t end = line.find_last_not_of(" \t\r");
    return line.substr(start, end - start + 1);
  }
  return "unknown";
}

std::string cpu_model() {
  auto text = read_file("/proc/cpuinfo");
  return text ? cpu_model_from_cpuinfo(*text) : "unknown";
}

}  // namespace unislam
