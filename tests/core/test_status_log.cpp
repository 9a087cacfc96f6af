// Errors/status, logging levels (stderr only, never stdout), the log file (the stderr lines with
// UTC timestamps, appended or truncated, flushed line by line), build provenance, and the
// progress bar (silent when stderr is not a terminal).
#include <gtest/gtest.h>

#include <vector>

#include <regex>
#include <sstream>

#include "core/build_info.h"
#include "core/fileutil.h"
#include "core/log.h"
#include "core/log_file.h"
#include "core/progress.h"
#include "core/status.h"
#include "tests/support/run_tool.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {

TEST(Status, FormatNamesPathAndLine) {
  EXPECT_EQ(format_error("a/b.txt", 12, "expected 8 numbers"), "a/b.txt:12: expected 8 numbers");
  EXPECT_EQ(format_error("a/b.txt", 0, "file not found"), "a/b.txt: file not found");
  EXPECT_EQ(format_error("", 0, "bare"), "bare");
  const Status s = error_at("x.ply", 3, "bad");
  EXPECT_FALSE(s.ok());
  EXPECT_FALSE(static_cast<bool>(s));
  EXPECT_EQ(s.message(), "x.ply:3: bad");
  EXPECT_TRUE(Status::Ok().ok());
}

TEST(Status, ResultHoldsValueOrError) {
  Result<int> good(5);
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 5);
  Result<int> bad(error_at("f", "nope"));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(), "f: nope");
  // Reading the value of an error is a broken contract, not undefined behaviour.
  EXPECT_THROW(bad.value(), ContractError);
  // An OK status is not a value: the Result still reports an error.
  Result<int> odd{Status::Ok()};
  EXPECT_FALSE(odd.ok());
  EXPECT_THROW(value_or_throw(Result<int>(error_at("g", "why"))), InputError);
  EXPECT_EQ(value_or_throw(Result<int>(7)), 7);
  EXPECT_THROW(ok_or_throw(error_at("h", "x")), InputError);
  EXPECT_NO_THROW(ok_or_throw(Status::Ok()));
}

TEST(Status, ContractErrorCarriesFileAndLine) {
  try {
    UNISLAM_CHECK(1 + 1 == 3, "arithmetic");
    FAIL() << "no throw";
  } catch (const ContractError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("test_status_log.cpp:"), std::string::npos) << what;
    EXPECT_NE(what.find("arithmetic"), std::string::npos) << what;
  }
}

TEST(Log, LevelsFilterAndGoToStderrOnly) {
  LogLevel lv;
  ASSERT_TRUE(parse_log_level("warning", &lv));
  EXPECT_EQ(lv, LogLevel::kWarning);
  for (const char* name : {"debug", "info", "error", "quiet"}) EXPECT_TRUE(parse_log_level(name, &lv)) << name;
  EXPECT_FALSE(parse_log_level("verbose", &lv));

  const LogLevel before = log_level();
  set_log_level(LogLevel::kWarning);
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  log_info("hidden info");
  log_warning("shown warning");
  UNISLAM_LOG(kError) << "value " << 42;
  UNISLAM_LOG(kDebug) << "hidden debug";
  const std::string err = ::testing::internal::GetCapturedStderr();
  const std::string out = ::testing::internal::GetCapturedStdout();
  set_log_level(before);
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "[warning] shown warning\n[error] value 42\n");
  set_log_level(LogLevel::kQuiet);
  ::testing::internal::CaptureStderr();
  log_error("silenced");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  set_log_level(before);
}

TEST(LogFile, HoldsTheStderrLinesWithTimestampsWhileOpen) {
  test::TempDir dir;
  const std::string path = dir.file("run.log");
  const LogLevel before = log_level();
  set_log_level(LogLevel::kInfo);
  log_info("before the file");
  ::testing::internal::CaptureStderr();
  {
    auto sink = LogFileSink::open(path, /*append=*/false);
    ASSERT_TRUE(sink.ok()) << sink.status().message();
    log_info("one");
    log_debug("filtered out of both");
    UNISLAM_LOG(kWarning) << "two " << 2;
    // Written through to the file at once: what a crash now would leave.
    EXPECT_EQ(test::strip_log_timestamps(read_file(path).value()), "[info] one\n[warning] two 2\n");
    (*sink)->write_only_to_file(LogLevel::kError, "file only");
  }
  log_info("after the file");
  const std::string err = ::testing::internal::GetCapturedStderr();
  set_log_level(before);
  EXPECT_EQ(err, "[info] one\n[warning] two 2\n[info] after the file\n");
  EXPECT_EQ(test::strip_log_timestamps(read_file(path).value()), "[info] one\n[warning] two 2\n[error] file only\n");
  // The timestamp is today's UTC date.
  const std::string now = log_timestamp_now();
  EXPECT_EQ(read_file(path).value().substr(0, 10), now.substr(0, 10));
}

TEST(LogFile, AppendKeepsAndTruncateReplaces) {
  test::TempDir dir;
  const std::string path = dir.file("run.log");
  ASSERT_TRUE(write_file_atomic(path, "earlier line\n").ok());
  ::testing::internal::CaptureStderr();
  {
    auto sink = LogFileSink::open(path, /*append=*/true);
    ASSERT_TRUE(sink.ok());
    log_warning("resumed");
  }
  EXPECT_EQ(read_file(path).value().substr(0, 13), "earlier line\n");
  EXPECT_EQ(test::strip_log_timestamps(read_file(path).value().substr(13)), "[warning] resumed\n");
  {
    auto sink = LogFileSink::open(path, /*append=*/false);
    ASSERT_TRUE(sink.ok());
    log_warning("fresh");
  }
  ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(test::strip_log_timestamps(read_file(path).value()), "[warning] fresh\n");
}

TEST(LogFile, UnopenablePathIsAnErrorNamingIt) {
  test::TempDir dir;
  const std::string path = dir.file("missing/run.log");
  auto sink = LogFileSink::open(path, false);
  ASSERT_FALSE(sink.ok());
  EXPECT_EQ(sink.status().message(), path + ": cannot open the log file: No such file or directory");
}

TEST(BuildInfo, CpuModelIsTheFirstModelNameLine) {
  EXPECT_EQ(cpu_model_from_cpuinfo("processor\t: 0\nvendor_id\t: GenuineIntel\nmodel name\t: Intel(R) Xeon(R) "
                                   "CPU @ 2.20GHz  \nmodel name\t: second\n"),
            "Intel(R) Xeon(R) CPU @ 2.20GHz");
  EXPECT_EQ(cpu_model_from_cpuinfo("processor : 0\nBogoMIPS : 50.00\n"), "unknown");  // e.g. arm64
  EXPECT_EQ(cpu_model_from_cpuinfo(""), "unknown");
}

TEST(BuildInfo, DescribesThisBuild) {
  const BuildInfo& b = build_info();
  EXPECT_EQ(b.version, UNISLAM_VERSION);
  EXPECT_FALSE(b.git_commit.empty());
  EXPECT_TRUE(std::regex_match(b.compiler, std::regex(R"((GNU|Clang|AppleClang) \d+\.\d+.*)"))) << b.compiler;
  // This test is compiled with the project's flags too, so it sees the same instruction sets.
#if defined(__AVX512F__)
  EXPECT_TRUE(b.avx512);
#else
  EXPECT_FALSE(b.avx512);
#endif
#if defined(__AVX2__)
  EXPECT_TRUE(b.avx2);
#else
  EXPECT_FALSE(b.avx2);
#endif
  EXPECT_EQ(b.native, b.cxx_flags.find("-march=native") != std::string::npos) << b.cxx_flags;
}

// Without a terminal, no bar: lines, and none for a step shorter than 10 s (the clock stands still).
TEST(Progress, NoBarWithoutATerminalAndNoLineForAShortStep) {
  ::testing::internal::CaptureStderr();  // stderr now goes to a file: not a terminal
  {
    ProgressBar bar(100, "frames", ProgressMode::kAuto, [] { return 5.0; });
    EXPECT_FALSE(bar.enabled());
    for (int i = 0; i < 100; ++i) bar.tick(1, "x");
    bar.finish();
    bar.finish();  // idempotent
    EXPECT_EQ(bar.lines_written(), 0);
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

// The line rule with a clock the test drives: a line only when another tenth is done and 10 s
// have passed since the start or the previous line; one end line when any was written.
TEST(Progress, LinesEveryTenthAtMostEveryTenSeconds) {
  double now = 0;
  std::vector<std::string> lines;
  {
    ProgressBar bar(100, "frames", ProgressMode::kLines, [&] { return now; },
                    [&](const std::string& l) { lines.push_back(l); });
    for (int i = 0; i < 100; ++i) {
      now += 3;  // 300 s in all: the time rule allows a line every 4th tick at most
      bar.tick(1, "f" + std::to_string(i));
    }
    EXPECT_EQ(bar.lines_written(), 10);
  }
  // Every tenth (ticks 10, 20, ..., 100) is 30 s after the previous: ten lines, the last at 100 %.
  ASSERT_EQ(lines.size(), 10u);
  EXPECT_EQ(lines[0], "frames: 10/100 (10 %) after 30 s, about 270 s left | f9");
  EXPECT_EQ(lines[9], "frames: 100/100 (100 %) after 300 s | f99");

  // Fast ticks: the 10 s rule decides; the tenths that come too soon get no line.
  now = 0;
  lines.clear();
  {
    ProgressBar bar(1000, "blocks", ProgressMode::kLines, [&] { return now; },
                    [&](const std::string& l) { lines.push_back(l); });
    for (int i = 0; i < 1000; ++i) {
      now += 1.0 / 32;  // 31.25 s in all (exact in binary)
      bar.tick();
    }
  }
  // At 10 s (32 %), 20 s (64 %) and 30 s (96 %); 100 % comes 1.25 s later, so the end line.
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], "blocks: 320/1000 (32 %) after 10 s, about 21 s left");
  EXPECT_EQ(lines[1], "blocks: 640/1000 (64 %) after 20 s, about 11 s left");
  EXPECT_EQ(lines[2], "blocks: 960/1000 (96 %) after 30 s, about 1 s left");
  EXPECT_EQ(lines[3], "blocks: 1000/1000 (100 %) after 31 s | done");

  // Stopped short of the total: the end line says so.
  now = 0;
  lines.clear();
  {
    ProgressBar bar(10, "views", ProgressMode::kLines, [&] { return now; },
                    [&](const std::string& l) { lines.push_back(l); });
    now = 11;
    bar.tick(3);
    now = 12;
    bar.tick(3);  // within 10 s of the previous line: none
  }
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "views: 3/10 (30 %) after 11 s, about 26 s left");
  EXPECT_EQ(lines[1], "views: 6/10 (60 %) after 12 s, about 8 s left | done");

  // kOff and kBar write no line.
  for (ProgressMode m : {ProgressMode::kOff, ProgressMode::kBar}) {
    ::testing::internal::CaptureStderr();
    now = 0;
    lines.clear();
    {
      ProgressBar bar(10, "x", m, [&] { return now; }, [&](const std::string& l) { lines.push_back(l); });
      for (int i = 0; i < 10; ++i) {
        now += 20;
        bar.tick();
      }
    }
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_TRUE(lines.empty());
    EXPECT_EQ(err.empty(), m == ProgressMode::kOff);
  }
}

}  // namespace
}  // namespace unislam
