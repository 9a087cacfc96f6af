// Failures on either thread of system.mode=threaded end the run with their message instead of
// std::terminate: RunControl's test-only hooks throw right before a frame is mapped (on the
// mapping thread) or tracked (on the tracking thread while the mapper runs). Also checks that
// the hooks, when set and not throwing, are called where documented and change no result.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/fileutil.h"
#include "datasets/dataset.h"
#include "datasets/synth/sequence.h"
#include "slam/system/slam_system.h"
#include "tests/support/temp_dir.h"

namespace unislam {
namespace {
namespace fs = std::filesystem;

constexpr int kFrames = 6;

class SlamThreads : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = std::make_unique<test::TempDir>();
    synth::SequenceOptions so;
    so.scene = "room";
    so.frames = kFrames;
    so.width = 64;
    so.height = 48;
    ASSERT_TRUE(synth::write_sequence(so, tmp_->path() + "/data").ok());
    auto src = open_dataset(tmp_->path() + "/data", "auto");
    ASSERT_TRUE(src.ok()) << src.status().message();
    source_ = std::move(src).value();
  }
  static void TearDownTestSuite() {
    source_.reset();
    tmp_.reset();
  }
  static SlamOptions options(RunMode mode) {
    SlamOptions o = preset_options("fast", "synthetic").value();
    o.field.log2_table_geometry = 12;
    o.field.log2_table_appearance = 12;
    o.tracking.rays = 128;
    o.tracking.iterations = 2;
    o.mapping.rays = 256;
    o.mapping.iterations = 2;
    o.mapping.first_frame_iterations = 5;
    o.mapping.every = 2;
    o.mesh.voxel_m = 0.2;
    o.system.checkpoint_every = 0;
    o.system.threads = 2;
    o.system.mode = mode;
    o.system.max_lead = 2;
    return o;
  }
  static std::string dir(const std::string& name) { return tmp_->path() + "/" + name; }
  static inline std::unique_ptr<test::TempDir> tmp_;
  static inline std::unique_ptr<FrameSource> source_;
};

TEST_F(SlamThreads, MappingThreadExceptionEndsTheRunWithItsMessage) {
  RunControl control;
  control.before_mapping = [](size_t i) {
    if (i == 3) throw std::runtime_error("injected mapping fault");
  };
  const std::string out = dir("map-fault");
  const Status s = run_slam(options(RunMode::kThreaded), *source_, out, control);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "mapping thread failed on frame 3: injected mapping fault");
  EXPECT_FALSE(fs::exists(out + "/traj.txt"));  // no final output from a failed run
}

// A fault on the last frame surfaces while the loop shuts the mapper down (draining).
TEST_F(SlamThreads, MappingFaultOnTheLastFrameIsNotLost) {
  RunControl control;
  control.before_mapping = [](size_t i) {
    if (i == kFrames - 1) throw std::logic_error("last frame");
  };
  const Status s = run_slam(options(RunMode::kThreaded), *source_, dir("map-fault-last"), control);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.message(), "mapping thread failed on frame 5: last frame");
}

TEST_F(SlamThreads, TrackingExceptionWhileTheMapperRunsPropagatesAfterTheMapperStops) {
  RunControl control;
  control.before_tracking = [](size_t i) {
    if (i == 4) throw std::runtime_error("injected tracking fault");
  };
  const std::string out = dir("track-fault");
  try {
    (void)run_slam(options(RunMode::kThreaded), *source_, out, control);
    ADD_FAILURE() << "expected the tracking fault to propagate";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "injected tracking fault");
  }
  EXPECT_FALSE(fs::exists(out + "/traj.txt"));
}

// Set but not throwing, the hooks see every tracked frame once, in order, mapping on a thread
// other than the caller's in threaded mode; in the deterministic synchronous mode the
// trajectory is byte-identical to a run without hooks.
TEST_F(SlamThreads, HooksAreCalledWhereDocumentedAndChangeNothing) {
  std::mutex mu;
  std::vector<size_t> tracked, mapped;
  std::atomic<bool> mapped_elsewhere{true};
  const std::thread::id caller = std::this_thread::get_id();
  RunControl hooks;
  hooks.before_tracking = [&](size_t i) {
    std::lock_guard<std::mutex> lock(mu);
    tracked.push_back(i);
  };
  hooks.before_mapping = [&](size_t i) {
    std::lock_guard<std::mutex> lock(mu);
    mapped.push_back(i);
    if (std::this_thread::get_id() == caller) mapped_elsewhere = false;
  };
  ASSERT_TRUE(run_slam(options(RunMode::kThreaded), *source_, dir("threaded-hooks"), hooks).ok());
  const std::vector<size_t> expected = {1, 2, 3, 4, 5};  // frame 0 initialises the map
  EXPECT_EQ(tracked, expected);
  EXPECT_EQ(mapped, expected);
  EXPECT_TRUE(mapped_elsewhere);

  tracked.clear();
  mapped.clear();
  ASSERT_TRUE(run_slam(options(RunMode::kSync), *source_, dir("sync-hooks"), hooks).ok());
  ASSERT_TRUE(run_slam(options(RunMode::kSync), *source_, dir("sync-plain"), RunControl{}).ok());
  EXPECT_EQ(tracked, expected);
  EXPECT_EQ(mapped, expected);
  auto with = read_file(dir("sync-hooks") + "/traj.txt");
  auto without = read_file(dir("sync-plain") + "/traj.txt");
  ASSERT_TRUE(with.ok() && without.ok());
  EXPECT_EQ(*with, *without);
}

}  // namespace
}  // namespace unislam
