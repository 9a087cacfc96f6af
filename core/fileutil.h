// Files: atomic writes (temp + rename, so a killed run leaves no half-written output), reading
// whole files, hashing for provenance in result JSON.
#pragma once

#include <cstdint>
#include <string>

#include "core/status.h"

namespace unislam {

// Writes `content` to `path` atomically (creates parent folders).
Status write_file_atomic(const std::string& path, const std::string& content);
Result<std::string> read_file(const std::string& path);
// A temporary path beside `path` for writers that need a filename (same folder, so rename is atomic).
std::string temp_path_for(const std::string& path);
// Renames tmp over path; on failure removes tmp and names both in the message.
Status commit_temp(const std::string& tmp, const std::string& path);
// SHA-256 of a file's bytes as lowercase hex.
Result<std::string> sha256_file(const std::string& path);
std::string sha256_hex(const std::string& bytes);
// Creates a folder and its parents; ok if it exists.
Status ensure_dir(const std::string& path);

}  // namespace unislam
