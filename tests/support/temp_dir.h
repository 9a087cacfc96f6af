// A fresh temporary folder per test (or per test suite), removed with the object, and a
// substring assertion with a readable failure. The one TempDir of the test suite.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>

namespace unislam::test {

// A unique empty folder under the system temp dir, removed (with everything in it) when the
// object goes out of scope. Its name holds the running test's suite and name (or the suite alone
// in SetUpTestSuite), the process id and a per-process counter, so tests running in parallel,
// from several build folders at once, never share a folder. With `leaf`, path() is the
// subfolder `leaf` of that folder (created too), for code that cares about a folder's name.
class TempDir {
 public:
  explicit TempDir(const std::string& leaf = "") {
    static std::atomic<int> counter{0};
    const auto* unit = ::testing::UnitTest::GetInstance();
    std::string name = "unislam_";
    if (const auto* info = unit->current_test_info())
      name += std::string(info->test_suite_name()) + "_" + info->name() + "_";
    else if (const auto* suite = unit->current_test_suite())
      name += std::string(suite->name()) + "_";
    name += std::to_string(::getpid()) + "_" + std::to_string(counter++);
    for (char& c : name)
      if (c == '/') c = '_';  // parameterised tests: "Suite/Test/0"
    base_ = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(base_);
    path_ = (leaf.empty() ? base_ : base_ / leaf).string();
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(base_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  // The path of `rel` inside the folder (nothing is created).
  std::string file(const std::string& rel) const { return path_ + "/" + rel; }

 private:
  std::filesystem::path base_;
  std::string path_;
};

// True when `haystack` contains `needle` (for error-message assertions with readable failures).
inline ::testing::AssertionResult Contains(const std::string& haystack, const std::string& needle) {
  if (haystack.find(needle) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << haystack << "' does not contain '" << needle << "'";
}

}  // namespace unislam::test
