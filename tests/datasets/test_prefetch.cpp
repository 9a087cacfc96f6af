// Prefetching source: same frames as direct reads in sequential and random order, bounded.
#include <gtest/gtest.h>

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
