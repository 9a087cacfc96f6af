// Shared helpers for the synth tests: file hashing (and the shared TempDir under its old name).
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "core/fileutil.h"
#include "tests/support/temp_dir.h"

namespace unislam::synth::test {

using ::unislam::test::TempDir;  // tests/support/temp_dir.h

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
