// core/background_writer.h: a submitted job runs while the caller goes on, at most one is in
// flight (a second submit waits for the first), jobs run in order, and a failure (an error
// status or an exception) comes back from the next submit or wait, which then starts nothing.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/background_writer.h"

namespace unislam {
namespace {

// A gate the test opens: a job blocked on it proves the caller was not waiting for the job.
class Gate {
 public:
  void open() { open_ = true; }
  void pass() const {
    while (!open_) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }

 private:
  std::atomic<bool> open_{false};
};

TEST(BackgroundWriter, SubmitReturnsWhileTheJobStillRuns) {
  BackgroundWriter w;
  Gate gate;
  std::atomic<bool> done{false};
  // If submit ran the job on this thread it would never return: the gate opens below.
  ASSERT_TRUE(w.submit([&] {
    gate.pass();
    done = true;
    return Status::Ok();
  }).ok());
  EXPECT_TRUE(w.in_flight());
  EXPECT_FALSE(done);
  gate.open();
  EXPECT_TRUE(w.wait().ok());
  EXPECT_TRUE(done);
  EXPECT_FALSE(w.in_flight());
  EXPECT_GE(w.busy_s(), 0.0);
}

TEST(BackgroundWriter, AtMostOneJobInFlightAndInOrder) {
  BackgroundWriter w;
  std::mutex mu;
  std::vector<int> order;
  std::atomic<int> running{0}, most{0};
  Gate gate;
  std::thread opener;
  for (int k = 0; k < 5; ++k) {
    ASSERT_TRUE(w.submit([&, k] {
      const int now = ++running;
      most = std::max(most.load(), now);
      if (k == 0) gate.pass();  // the first job holds until every later submit has been issued
      {
        std::lock_guard<std::mutex> lock(mu);
        order.push_back(k);
      }
      --running;
      return Status::Ok();
    }).ok());
    if (k == 0) {
      // The second submit must wait for the first job: open the gate from another thread.
      opener = std::thread([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        gate.open();
      });
    }
  }
  EXPECT_TRUE(w.wait().ok());
  opener.join();
  EXPECT_EQ(most.load(), 1);
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4}));
}

TEST(BackgroundWriter, AFailureComesBackFromTheNextSubmitWhichStartsNothing) {
  BackgroundWriter w;
  ASSERT_TRUE(w.submit([] { return Status::Error("disk full: checkpoint/field_000008.bin"); }).ok());
  bool second_ran = false;
  const Status s = w.submit([&] {
    second_ran = true;
    return Status::Ok();
  });
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "disk full: checkpoint/field_000008.bin");
  EXPECT_TRUE(w.wait().ok());  // nothing in flight now
  EXPECT_FALSE(second_ran);
}

TEST(BackgroundWriter, AnExceptionBecomesTheJobsError) {
  BackgroundWriter w;
  ASSERT_TRUE(w.submit([]() -> Status { throw std::runtime_error("no space left"); }).ok());
  const Status s = w.wait();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("no space left"), std::string::npos);
}

TEST(BackgroundWriter, TheDestructorWaitsForTheJob) {
  std::atomic<bool> done{false};
  {
    BackgroundWriter w;
    ASSERT_TRUE(w.submit([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      done = true;
      return Status::Ok();
    }).ok());
  }
  EXPECT_TRUE(done);
}

}  // namespace
}  // namespace unislam
