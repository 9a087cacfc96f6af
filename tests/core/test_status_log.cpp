// Errors/status, logging levels (stderr only, never stdout) and the progress bar (silent when
// stderr is not a terminal).
#include <gtest/gtest.h>

#include "core/log.h"
#include "core/progress.h"
#include "core/status.h"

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

TEST(Progress, SilentWhenStderrIsNotATerminal) {
  ::testing::internal::CaptureStderr();  // stderr now goes to a file: not a terminal
  {
    ProgressBar bar(100, "frames");
    EXPECT_FALSE(bar.enabled());
    for (int i = 0; i < 100; ++i) bar.tick(1, "x");
    bar.finish();
    bar.finish();  // idempotent
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace unislam
