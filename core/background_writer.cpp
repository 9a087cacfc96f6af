// One write at a time on a second thread (see background_writer.h).
#include "core/background_writer.h"

#include <chrono>
#include <exception>

namespace unislam {

BackgroundWriter::~BackgroundWriter() {
  if (thread_.joinable()) thread_.join();
}

Status BackgroundWriter::wait() {
  if (!thread_.joinable()) return Status::Ok();
  thread_.join();  // synchronises with the thread's writes of status_ and job_s_
  busy_s_ += job_s_;
  Status s = status_;
  status_ = Status::Ok();
  return s;
}

Status BackgroundWriter::submit(std::function<Status()> job) {
  if (Status s = wait(); !s) return s;
  thread_ = std::thread([this, job = std::move(job)] {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      status_ = job();
    } catch (const std::exception& e) {
      status_ = Status::Error(std::string("background write failed: ") + e.what());
    } catch (...) {
      status_ = Status::Error("background write failed: unknown exception");
    }
    job_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  return Status::Ok();
}

}  // namespace unislam
