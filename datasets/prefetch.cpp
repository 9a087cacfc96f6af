// Bounded read-ahead: one worker thread keeps frames [next, next + depth) ready; memory is at most
// `depth` frames plus the one being read, whatever the sequence length.
#include "datasets/prefetch.h"

#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

namespace unislam {
namespace {

class PrefetchingSource final : public FrameSource {
 public:
  PrefetchingSource(std::unique_ptr<FrameSource> inner, int depth)
      : inner_(std::move(inner)), depth_(depth < 1 ? 1 : static_cast<size_t>(depth)) {
    worker_ = std::thread([this] { run(); });
  }
  ~PrefetchingSource() override {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    worker_.join();
  }

  size_t size() const override { return inner_->size(); }
  const PinholeCamera& camera() const override { return inner_->camera(); }
  double depth_scale() const override { return inner_->depth_scale(); }
  bool has_ground_truth() const override { return inner_->has_ground_truth(); }
  GtPose gt_pose(size_t i) const override { return inner_->gt_pose(i); }
  double timestamp(size_t i) const override { return inner_->timestamp(i); }
  const DatasetSummary& summary() const override { return inner_->summary(); }

  Result<RgbdFrame> frame(size_t i) const override {
    std::unique_lock<std::mutex> lock(mu_);
    if (in_flight_ == i && ready_.find(i) == ready_.end()) {
      window_begin_ = i;  // keep i wanted so the worker stores it
      cv_.wait(lock, [&] { return in_flight_ != i; });
    }
    std::optional<Result<RgbdFrame>> got;
    auto it = ready_.find(i);
    if (it != ready_.end()) {
      got.emplace(std::move(it->second));
      ready_.erase(it);
    }
    window_begin_ = i + 1;
    for (auto e = ready_.begin(); e != ready_.end();)
      e = in_window(e->first) ? std::next(e) : ready_.erase(e);
    cv_.notify_all();
    if (got) return std::move(*got);
    lock.unlock();
    return inner_->frame(i);
  }

 private:
  static constexpr size_t kNone = static_cast<size_t>(-1);
  bool in_window(size_t i) const { return i >= window_begin_ && i < window_begin_ + depth_; }

  void run() {
    std::unique_lock<std::mutex> lock(mu_);
    while (!stop_) {
      size_t next = kNone;
      for (size_t i = window_begin_; i < window_begin_ + depth_ && i < inner_->size(); ++i)
        if (ready_.find(i) == ready_.end()) {
          next = i;
          break;
        }
      if (next == kNone) {
        cv_.wait(lock);
        continue;
      }
      in_flight_ = next;
      lock.unlock();
      Result<RgbdFrame> r = inner_->frame(next);
      lock.lock();
      in_flight_ = kNone;
      if (in_window(next)) ready_.emplace(next, std::move(r));
      cv_.notify_all();
    }
  }

  std::unique_ptr<FrameSource> inner_;
  size_t depth_;
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  mutable std::map<size_t, Result<RgbdFrame>> ready_;
  mutable size_t window_begin_ = 0;
  mutable size_t in_flight_ = kNone;
  bool stop_ = false;
  std::thread worker_;
};

}  // namespace

std::unique_ptr<FrameSource> make_prefetching_source(std::unique_ptr<FrameSource> inner, int depth) {
  return std::make_unique<PrefetchingSource>(std::move(inner), depth);
}

}  // namespace unislam
