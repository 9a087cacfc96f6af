// Input provenance: size and SHA-256 of each file a result was computed from.
#include "eval/input_file.h"

#include <filesystem>

#include "core/fileutil.h"

namespace unislam::eval {

Result<InputFile> describe_input(const std::string& role, const std::string& path) {
  InputFile f;
  f.role = role;
  f.path = path;
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return error_at(path, "cannot read the file (" + ec.message() + ")");
  f.size_bytes = size;
  auto h = sha256_file(path);
  if (!h.ok()) return h.status();
  f.sha256 = *h;
  return f;
}

}  // namespace unislam::eval
