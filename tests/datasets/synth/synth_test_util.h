// Shared helpers for the synth tests: a temp folder removed at the end, file hashing.
#pragma once

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <string>

#include "core/fileutil.h"

namespace unislam::synth::test {

class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    path_ = (std::filesystem::temp_directory_path() /
             ("unislam_synth_" + std::to_string(::getpid()) + "_" + std::to_string(counter++))).string();
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& rel) const { return path_ + "/" + rel; }

 private:
  std::string path_;
};

// SHA-256 of every regular file under root, keyed by relative path.
inline std::map<std::string, std::string> hash_tree(const std::string& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    if (!e.is_regular_file()) continue;
    out[std::filesystem::relative(e.path(), root).string()] = sha256_file(e.path().string()).value();
  }
  return out;
}

}  // namespace unislam::synth::test
