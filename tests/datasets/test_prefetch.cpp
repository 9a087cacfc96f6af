// Prefetching source: same frames as direct reads in sequential and random order, bounded.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "datasets/dataset.h"
#include "datasets/prefetch.h"
#include "tests/datasets/fixtures.h"

namespace unislam {
namespace {
using test::TempDir;

TEST(DatasetsPrefetch, SameFramesAsDirectReads) {
  TempDir dir;
  test::write_replica(dir.path(), 8, 32, 24);
  test::write_text(dir.file("cam.json"), test::cam_json(32, 24, 30, 30, 15.5, 11.5, 1000.0));
  auto direct = open_dataset(dir.path(), "replica");
  DatasetOptions opt;
  opt.prefetch_frames = 3;
  auto ahead = open_dataset(dir.path(), "replica", opt);
  ASSERT_TRUE(direct.ok() && ahead.ok());
  EXPECT_EQ((*ahead)->size(), 8u);
  EXPECT_EQ((*ahead)->camera().fx, 30.0);
  // Sequential, then random order with repeats (misses read synchronously).
  const std::vector<size_t> order = {0, 1, 2, 3, 4, 5, 6, 7, 3, 0, 7, 7, 2, 5};
  for (size_t i : order) {
    auto a = (*direct)->frame(i);
    auto b = (*ahead)->frame(i);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(b->index, static_cast<int>(i));
    EXPECT_EQ(a->depth_m.data, b->depth_m.data) << i;
    EXPECT_EQ(a->color.data, b->color.data) << i;
  }
  EXPECT_FALSE((*ahead)->frame(8).ok());
}

// An in-memory source that records the furthest frame anyone asked it for.
class CountingSource final : public FrameSource {
 public:
  size_t size() const override { return 100; }
  const PinholeCamera& camera() const override { return camera_; }
  double depth_scale() const override { return 1000.0; }
  bool has_ground_truth() const override { return false; }
  GtPose gt_pose(size_t) const override { return {}; }
  double timestamp(size_t i) const override { return i / 30.0; }
  const DatasetSummary& summary() const override { return summary_; }
  Result<RgbdFrame> frame(size_t i) const override {
    size_t prev = max_requested.load();
    while ((prev == kNone || i > prev) && !max_requested.compare_exchange_weak(prev, i)) {
    }
    ++reads;
    RgbdFrame f;
    f.index = static_cast<int>(i);
    f.depth_m = DepthImage(4, 3, 1, static_cast<float>(i));
    return f;
  }
  static constexpr size_t kNone = static_cast<size_t>(-1);
  mutable std::atomic<size_t> max_requested{kNone};
  mutable std::atomic<int> reads{0};

 private:
  PinholeCamera camera_;
  DatasetSummary summary_;
};

TEST(DatasetsPrefetch, ReadsAheadAtMostDepthFrames) {
  auto counting = std::make_unique<CountingSource>();
  const CountingSource* inner = counting.get();
  const int depth = 4;
  auto src = make_prefetching_source(std::move(counting), depth);
  for (size_t k = 0; k < 20; ++k) {
    auto f = src->frame(k);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->index, static_cast<int>(k));
    EXPECT_EQ(f->depth_m.at(0, 0), static_cast<float>(k));
    // Safety: whatever the scheduling, nothing beyond k + depth has been read.
    EXPECT_LE(inner->max_requested.load(), k + depth);
  }
  // Liveness: the reader thread gets to frame 19 + depth (generous wait, no timing assertion).
  for (int spin = 0; spin < 5000 && inner->max_requested.load() != 19 + depth; ++spin)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(inner->max_requested.load(), 19u + depth);
  // Each frame read once while the access is sequential (no wasted reads).
  EXPECT_EQ(inner->reads.load(), 20 + depth);
}

TEST(DatasetsPrefetch, DestroyWhileReadingAhead) {
  TempDir dir;
  test::write_replica(dir.path(), 6, 32, 24);
  test::write_text(dir.file("cam.json"), test::cam_json(32, 24, 30, 30, 15.5, 11.5, 1000.0));
  for (int rep = 0; rep < 5; ++rep) {
    DatasetOptions opt;
    opt.prefetch_frames = 4;
    auto src = open_dataset(dir.path(), "replica", opt);
    ASSERT_TRUE(src.ok());
    if (rep % 2) {
      ASSERT_TRUE((*src)->frame(0).ok());
    }
  }  // destructors join the reader thread
}

}  // namespace
}  // namespace unislam
