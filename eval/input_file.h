// The provenance of one input file in a result: its role, path, size and SHA-256 hash.
#pragma once

#include <cstdint>
#include <string>

#include "core/status.h"

namespace unislam::eval {

struct InputFile {
  std::string role;  // "gt", "est", "rec", "poses", ...
  std::string path;
  uint64_t size_bytes = 0;
  std::string sha256;
};
// Error when the file cannot be read.
Result<InputFile> describe_input(const std::string& role, const std::string& path);

}  // namespace unislam::eval
