// Shared by the libFuzzer harnesses: one private scratch folder per process (the only place a
// harness writes), emptied before each input so that no input sees an earlier one's files, and
// removed at exit; plus splitting one input into several files.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace unislam::fuzz {

// Files of a multi-file input are separated by this line (the seed corpora use it, so the
// fuzzer's splicing moves whole files around).
inline constexpr const char* kFileSeparator = "\n@@@\n";

class Scratch {
 public:
  Scratch() {
    std::string pattern = (std::filesystem::temp_directory_path() / "unislam_fuzz_XXXXXX").string();
    if (!::mkdtemp(pattern.data())) std::abort();  // no scratch folder: nothing can be tested
    dir_ = pattern;
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  // Removes everything the previous input left.
  void clear() const {
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir_, ec)) std::filesystem::remove_all(e.path(), ec);
  }
  const std::string& dir() const { return dir_; }
  std::string file(const std::string& name) const { return dir_ + "/" + name; }
  // Writes `bytes` to `name` (a relative path) inside the folder and returns its path.
  std::string write(const std::string& name, const std::string& bytes) const {
    const std::string path = file(name);
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) std::abort();  // a full disk would make every later result meaningless
    return path;
  }

 private:
  std::string dir_;
};

// The process's scratch folder (created on first use, removed at exit).
inline const Scratch& scratch() {
  static Scratch s;
  return s;
}

inline std::string as_string(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// The input cut at each kFileSeparator: part 0 is the first file, and so on.
inline std::vector<std::string> split_files(const std::string& input) {
  std::vector<std::string> parts;
  const std::string sep = kFileSeparator;
  size_t begin = 0;
  for (size_t pos; (pos = input.find(sep, begin)) != std::string::npos; begin = pos + sep.size())
    parts.push_back(input.substr(begin, pos - begin));
  parts.push_back(input.substr(begin));
  return parts;
}

}  // namespace unislam::fuzz
