// The installed package: `cmake --install` of this build into a temporary prefix, the files it
// holds, and tests/install/consumer (find_package(unislam), ten lines of ATE) configured, built
// and run against it. The consumer's own compile commands are checked for leaked build flags.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/support/run_tool.h"
#include "tests/support/temp_dir.h"

namespace unislam::test {
namespace {
namespace fs = std::filesystem;

std::string sh_quote(const std::string& s) { return "'" + s + "'"; }

// Files under `root` whose name starts with `prefix` and ends with `suffix`.
std::vector<std::string> find_files(const std::string& root, const std::string& prefix, const std::string& suffix) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.rfind(prefix, 0) == 0 && name.size() >= suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      out.push_back(e.path().string());
  }
  return out;
}

class Install : public ::testing::Test {
 protected:
  // One install for the suite: it copies every library and header.
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    prefix_ = dir_->file("prefix");
    install_ = run_command(UNISLAM_CMAKE, "--install " + sh_quote(UNISLAM_BUILD_DIR) + " --prefix " + sh_quote(prefix_));
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static TempDir* dir_;
  static std::string prefix_;
  static ToolRun install_;
};
TempDir* Install::dir_ = nullptr;
std::string Install::prefix_;
ToolRun Install::install_;

TEST_F(Install, InstallsToolLibrariesHeadersAndPackage) {
  ASSERT_EQ(install_.rc, 0) << install_.out << install_.err;
  EXPECT_TRUE(fs::is_regular_file(prefix_ + "/bin/unislam"));
  EXPECT_TRUE(fs::is_regular_file(prefix_ + "/include/unislam/core/trajectory.h"));
  EXPECT_TRUE(fs::is_regular_file(prefix_ + "/include/unislam/eval/trajectory_metrics.h"));
  EXPECT_TRUE(fs::is_regular_file(prefix_ + "/include/unislam/datasets/synth/scene.h"));
  for (const char* lib : {"libunislam_core.a", "libunislam_datasets.a", "libunislam_eval.a", "libunislam_system.a"})
    EXPECT_EQ(find_files(prefix_, lib, "").size(), 1u) << lib;
  EXPECT_EQ(find_files(prefix_, "unislamConfig.cmake", "").size(), 1u);
  EXPECT_EQ(find_files(prefix_, "unislamConfigVersion.cmake", "").size(), 1u);
  EXPECT_GE(find_files(prefix_, "unislamTargets", ".cmake").size(), 2u);  // targets + per-configuration file
  // The installed tool runs from the prefix.
  const ToolRun v = run_command(prefix_ + "/bin/unislam", "--version");
  EXPECT_EQ(v.rc, 0) << v.err;
  EXPECT_TRUE(Contains(v.out, "unislam "));
}

TEST_F(Install, PackageFilesCarryNoBuildFlags) {
  ASSERT_EQ(install_.rc, 0) << install_.out << install_.err;
  std::vector<std::string> files = find_files(prefix_, "unislamConfig", ".cmake");
  for (const auto& f : find_files(prefix_, "unislamTargets", ".cmake")) files.push_back(f);
  ASSERT_GE(files.size(), 4u);
  std::string args;
  for (const auto& f : files) args += " " + sh_quote(f);
  // The Done-when check of issue 16, literally: grep -c prints 0 for every file.
  const ToolRun grep = run_command("grep", "-c march=native" + args);
  EXPECT_EQ(grep.rc, 1) << grep.out;  // grep: 1 = no line matched in any file
  for (const auto& f : files) EXPECT_TRUE(Contains(grep.out, f + ":0")) << grep.out;
  for (const auto& f : files) {
    const std::string text = read_text_file(f);
    for (const char* flag : {"march", "-Werror", "-Wall", "EIGEN_DONT_PARALLELIZE", "fsanitize"})
      EXPECT_FALSE(Contains(text, flag)) << f << " holds " << flag;
    // The exported targets point into the prefix, never back into the source or build tree.
    EXPECT_FALSE(Contains(text, UNISLAM_BUILD_DIR)) << f;
  }
}

TEST_F(Install, ConsumerBuildsAgainstTheInstalledTreeAndEvaluatesATrajectory) {
  ASSERT_EQ(install_.rc, 0) << install_.out << install_.err;
  const std::string build = dir_->file("consumer-build");
  const ToolRun configure =
      run_command(UNISLAM_CMAKE, "-S " + sh_quote(UNISLAM_CONSUMER_DIR) + " -B " + sh_quote(build) + " -G " +
                                     sh_quote(UNISLAM_GENERATOR) + " -DCMAKE_CXX_COMPILER=" + sh_quote(UNISLAM_CXX) +
                                     " -DCMAKE_BUILD_TYPE=Release -DCMAKE_EXPORT_COMPILE_COMMANDS=ON"
                                     " -DCMAKE_PREFIX_PATH=" + sh_quote(prefix_));
  ASSERT_EQ(configure.rc, 0) << configure.out << configure.err;
  const ToolRun compile = run_command(UNISLAM_CMAKE, "--build " + sh_quote(build));
  ASSERT_EQ(compile.rc, 0) << compile.out << compile.err;
  // The consumer's compile line: the installed headers, Eigen's alignment pinned to the
  // libraries' (cmake/install.cmake), none of the build's own flags.
  const std::string commands = read_text_file(build + "/compile_commands.json");
  EXPECT_TRUE(Contains(commands, prefix_ + "/include")) << commands;
  EXPECT_TRUE(Contains(commands, "EIGEN_MAX_STATIC_ALIGN_BYTES=")) << commands;
  for (const char* flag : {"march=native", "-Werror", "-Wall", "EIGEN_DONT_PARALLELIZE"})
    EXPECT_FALSE(Contains(commands, flag)) << flag << " in " << commands;

  const std::string traj = dir_->file("traj.txt");
  {
    std::ofstream out(traj);
    out << "# timestamp tx ty tz qx qy qz qw\n"
           "0.0 0.1 0.2 0.3 0 0 0 1\n"
           "0.5 0.4 -0.2 1.3 0.0 0.6 0.0 0.8\n"
           "1.0 1.1 0.7 -0.3 0.48 0.0 0.0 0.8772684879784524\n";
  }
  const ToolRun run = run_command(build + "/ate_self", sh_quote(traj));
  EXPECT_EQ(run.rc, 0) << run.err;
  EXPECT_EQ(run.out, "0\n");
  // Bad input reaches the consumer as the library's error, naming the file.
  const ToolRun missing = run_command(build + "/ate_self", sh_quote(dir_->file("none.txt")));
  EXPECT_EQ(missing.rc, 1);
  EXPECT_TRUE(Contains(missing.err, dir_->file("none.txt"))) << missing.err;
}

}  // namespace
}  // namespace unislam::test
