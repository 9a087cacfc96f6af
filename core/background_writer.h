// One write at a time on a second thread: a long run hands each intermediate checkpoint, already
// copied into memory, to a BackgroundWriter and goes on with the next frame while the files are
// written. At most one job is in flight: submit() first waits for the previous one, so the jobs
// run in submission order and a crash mid-write can only interrupt the newest (whose commit
// point, written last, then never appears). A job's failure is returned by the next submit() or
// wait(), so the loop stops on it at its next checkpoint or at the end.
#pragma once

#include <functional>
#include <thread>

#include "core/status.h"

namespace unislam {

class BackgroundWriter {
 public:
  BackgroundWriter() = default;
  BackgroundWriter(const BackgroundWriter&) = delete;
  BackgroundWriter& operator=(const BackgroundWriter&) = delete;
  // Waits for the job in flight (its status is then lost: call wait() to see it).
  ~BackgroundWriter();

  // Waits for the job in flight; when it failed, returns its error and does not start `job`.
  // Otherwise starts `job` on a second thread and returns at once. An exception thrown by `job`
  // becomes its error status.
  Status submit(std::function<Status()> job);
  // Waits for the job in flight, if any; returns its status (Ok when none was in flight).
  Status wait();
  // Whether a job was submitted and not yet waited for (it may have finished).
  bool in_flight() const { return thread_.joinable(); }
  // Seconds the finished jobs ran on the second thread, summed.
  double busy_s() const { return busy_s_; }

 private:
  std::thread thread_;
  Status status_ = Status::Ok();  // the job's, written by the thread, read after join
  double job_s_ = 0;              // likewise
  double busy_s_ = 0;
};

}  // namespace unislam
