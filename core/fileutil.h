// Files: atomic, durable writes (temp + fsync + rename + fsync of the folder, so neither a killed
// run nor a power loss leaves a half-written or empty output), reading whole files, hashing for
// provenance in result JSON.
#pragma once

#include <cstdint>
#include <string>

#include "core/status.h"

namespace unislam {

// Writes `content` to `path` atomically and durably (creates parent folders): the bytes go to a
// temporary file beside it, which is fsynced, renamed over `path`, and the folder fsynced, so
// after a crash or power loss `path` holds either its old or its new content, never a prefix.
Status write_file_atomic(const std::string& path, const std::string& content);
Result<std::string> read_file(const std::string& path);
// A temporary path beside `path` for writers that need a filename (same folder, so rename is
// atomic): `path` + ".tmp.<pid>.<counter>" (an image writer may append its extension).
std::string temp_path_for(const std::string& path);
// Whether a file name is one temp_path_for made (what a killed writer may leave behind).
bool is_temp_name(const std::string& filename);
// Removes every file under `dir` (recursively) whose name is_temp_name; returns how many.
Result<size_t> remove_temp_files(const std::string& dir);
// fsyncs tmp, renames it over path and fsyncs the folder; on failure removes tmp and names both
// in the message.
Status commit_temp(const std::string& tmp, const std::string& path);
// SHA-256 of a file's bytes as lowercase hex.
Result<std::string> sha256_file(const std::string& path);
std::string sha256_hex(const std::string& bytes);
// Creates a folder and its parents; ok if it exists.
Status ensure_dir(const std::string& path);
// The same, durably: each folder it creates has its entry synced to disk in its parent, so after
// a crash or power loss a file committed inside it is not lost with a folder entry that never
// reached the disk.
Status ensure_dir_durable(const std::string& path);

}  // namespace unislam
