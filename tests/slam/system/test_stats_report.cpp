// stats.json from the real run loop, read back through reports/ (read_run_dir, which reads it
// through the run's codec): the values are those the run reported frame by frame and recorded in
// its final checkpoint, the totals agree with the frames they count, and re-encoding what was
// read gives the file's bytes (the reader kept every key the writer wrote).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "core/fileutil.h"
#include "core/image_io.h"
#include "core/trajectory.h"
#include "datasets/dataset.h"
#include "datasets/synth/sequence.h"
#include "reports/run_report.h"
#include "slam/field/scene_field.h"
#include "slam/system/checkpoint.h"
#include "slam/system/run_stats.h"
#include "slam/system/slam_system.h"

namespace unislam {
namespace {
namespace fs = std::filesystem;

class StatsThroughReports : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = (fs::temp_directory_path() / ("unislam_stats_report_" + std::to_string(::getpid()))).string();
    synth::SequenceOptions so;
    so.scene = "room";
    so.frames = 10;
    so.width = 96;
    so.height = 72;
    ASSERT_TRUE(synth::write_sequence(so, root_ + "/room").ok());
    // Frame 4 cannot be read, frame 7 has no valid depth: their records have their own keys.
    ASSERT_TRUE(write_file_atomic(root_ + "/room/results/depth000004.png", "not a PNG").ok());
    ASSERT_TRUE(write_depth_png(root_ + "/room/results/depth000007.png", DepthImage(96, 72, 1), 6553.5).ok());
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  static SlamOptions small_options() {
    SlamOptions o = preset_options("fast", "synthetic").value();
    o.field.log2_table_geometry = 12;
    o.field.log2_table_appearance = 12;
    o.tracking.rays = 256;
    o.tracking.iterations = 4;
    o.mapping.rays = 512;
    o.mapping.iterations = 4;
    o.mapping.first_frame_iterations = 20;
    o.mapping.every = 3;
    o.mapping.uncertainty_threshold = 1e-12;  // local BA on every frame its cooldown allows
    o.mesh.voxel_m = 0.1;
    o.system.checkpoint_every = 4;
    o.system.threads = 2;
    return o;
  }

  // Runs `o`, then checks stats.json against what the run reported and recorded.
  static void check_run(const SlamOptions& o, const std::string& dir) {
    auto src = open_dataset(root_ + "/room", "auto");
    ASSERT_TRUE(src.ok()) << src.status().message();
    std::vector<FrameReport> reports;
    RunControl control;
    control.on_frame = [&](const FrameReport& r) { reports.push_back(r); };
    ASSERT_TRUE(run_slam(o, **src, dir, control).ok());
    const size_t n = 10;

    auto stats = read_run_stats(dir + "/stats.json");
    ASSERT_TRUE(stats.ok()) << stats.status().message();
    const RunStats& s = *stats;
    auto rec = read_run_dir(dir);
    ASSERT_TRUE(rec.ok()) << rec.status().message();

    // What reports/ reads is what stats.json holds.
    EXPECT_EQ(rec->label, "fast");  // no system.label: the preset
    EXPECT_EQ(rec->label, s.label);
    EXPECT_EQ(rec->scene, "room");
    EXPECT_EQ(rec->fps, s.summary.fps);
    EXPECT_EQ(rec->tracking_ms_per_it, s.summary.tracking_ms_per_iteration);
    EXPECT_EQ(rec->tracking_it_per_frame, s.summary.tracking_iterations_per_frame);
    EXPECT_EQ(rec->mapping_ms_per_it, s.summary.mapping_ms_per_iteration);
    EXPECT_EQ(rec->mapping_it_per_frame, s.summary.mapping_iterations_per_frame);
    EXPECT_EQ(rec->total_minutes, s.summary.total_minutes);
    EXPECT_EQ(rec->parameter_count, static_cast<double>(s.summary.parameter_count));
    EXPECT_EQ(rec->peak_memory_bytes, static_cast<double>(s.summary.peak_memory_bytes));

    // The run's settings and size.
    EXPECT_EQ(s.version, UNISLAM_VERSION);
    EXPECT_EQ(s.preset, "fast");
    EXPECT_EQ(s.family, "synthetic");
    EXPECT_EQ(s.mode, to_string(o.system.mode));
    EXPECT_EQ(s.seed, o.system.seed);
    EXPECT_EQ(s.threads, 2);
    EXPECT_EQ(s.dataset.type, "synthetic");
    EXPECT_EQ(s.dataset.width, 96);
    EXPECT_EQ(s.dataset.frames, n);
    EXPECT_EQ(s.summary.frames, n);
    ASSERT_EQ(s.frames.size(), n);
    auto traj = read_trajectory(dir + "/traj.txt", TrajectoryFormat::kReplica);
    ASSERT_TRUE(traj.ok());
    EXPECT_EQ(traj->size(), n);

    // Frame by frame, what the run reported while running (the synchronous loop reports each
    // frame's own events; the threaded one the latest the mapper finished).
    ASSERT_EQ(reports.size(), n);
    for (size_t i = 0; i < n; ++i) {
      const FrameStats& f = s.frames[i];
      EXPECT_EQ(f.frame, i);
      EXPECT_EQ(reports[i].frame, static_cast<int>(i));
      if (o.system.mode != RunMode::kSync) continue;
      std::string names;
      if (f.events)
        for (const auto& e : *f.events) names += (names.empty() ? "" : ",") + std::string(mapping_event_name(e.type));
      EXPECT_EQ(reports[i].events, names) << "frame " << i;
      if (i > 0 && f.uncertainty) {
        EXPECT_EQ(reports[i].uncertainty, *f.uncertainty) << "frame " << i;
      }
    }
    EXPECT_TRUE(s.frames[4].error.has_value());
    EXPECT_EQ(s.frames[4].handling, "skipped with the constant-velocity pose");
    ASSERT_TRUE(s.frames[7].tracking.has_value());
    EXPECT_EQ(s.frames[7].tracking->handling, "no valid depth: constant-velocity pose");

    // The totals count the frames' records.
    const RunTotals& t = s.totals;
    int64_t tracking = 0, retracking = 0, mapping = 0, max_frame = 0;
    int local = 0, llco = 0, periodic = 0, global = 0, failed = 0, no_depth = 0;
    for (size_t i = 0; i < n; ++i) {
      const FrameStats& f = s.frames[i];
      if (f.tracking) tracking += f.tracking->iterations;
      if (f.retracking) retracking += f.retracking->iterations;
      failed += f.error.has_value();
      no_depth += f.valid_depth_fraction && *f.valid_depth_fraction == 0.0;
      int64_t frame_mapping = 0;
      for (const auto& e : f.events.value_or(std::vector<MappingEvent>{})) {
        frame_mapping += e.iterations;
        local += e.type == MappingEventType::kLocalBa;
        llco += e.type == MappingEventType::kLlco;
        periodic += is_periodic_mapping(e.type);
        global += e.type == MappingEventType::kGlobalBa;
      }
      mapping += frame_mapping;
      if (i > 0) max_frame = std::max(max_frame, frame_mapping);
    }
    EXPECT_EQ(t.tracking_iterations, tracking);
    EXPECT_EQ(t.retracking_iterations, retracking);
    EXPECT_EQ(t.mapping_iterations, mapping);
    EXPECT_EQ(t.max_mapping_iterations_per_frame, max_frame);
    EXPECT_EQ(t.local_ba, local);
    EXPECT_GT(local, 0);
    EXPECT_EQ(t.llco, llco);
    EXPECT_EQ(t.periodic_mappings, periodic);
    EXPECT_EQ(t.global_ba, global);
    EXPECT_EQ(t.failed_frames, failed);
    EXPECT_EQ(failed, 1);
    EXPECT_EQ(t.no_depth_frames, no_depth);
    EXPECT_EQ(no_depth, 1);
    EXPECT_EQ(s.summary.keyframes, s.frames.back().keyframes.value());
    EXPECT_DOUBLE_EQ(s.summary.fps, n / s.summary.loop_s);
    EXPECT_DOUBLE_EQ(s.summary.total_minutes, t.elapsed_s / 60.0);

    // What the run recorded in its final checkpoint: the same frames and totals (written after
    // stats.json, its elapsed_s is a little later).
    auto c = detail::read_checkpoint(dir + "/checkpoint", true);
    ASSERT_TRUE(c.ok()) << c.status().message();

    // field_beta: the field's sharpness after each read frame's mapping. Mapping trains it away
    // from render.beta_init from frame 0 on, and the last frame's is the final field's.
    for (size_t i = 0; i < n; ++i)
      EXPECT_EQ(s.frames[i].field_beta.has_value(), s.frames[i].keyframes.has_value()) << "frame " << i;
    ASSERT_TRUE(s.frames[0].field_beta.has_value());
    EXPECT_NE(*s.frames[0].field_beta, o.render.beta_init);
    field::SceneField<float> final_field;
    ASSERT_TRUE(field::load_field_state<float>(dir + "/checkpoint/" + c->field_file, &final_field, nullptr).ok());
    ASSERT_TRUE(s.frames.back().field_beta.has_value());
    EXPECT_EQ(*s.frames.back().field_beta, static_cast<double>(final_field.beta()));
    EXPECT_EQ(c->next_frame, n);
    EXPECT_EQ(c->frames, s.frames);
    RunTotals ct = c->totals;
    EXPECT_GE(ct.elapsed_s, t.elapsed_s);
    ct.elapsed_s = t.elapsed_s;
    EXPECT_EQ(ct, t);

    // The reader kept every key: what it read encodes to the file's bytes.
    ASSERT_TRUE(write_run_stats(dir + "/reencoded.json", s).ok());
    EXPECT_EQ(read_file(dir + "/reencoded.json").value(), read_file(dir + "/stats.json").value());
  }
  static std::string root_;
};
std::string StatsThroughReports::root_;

TEST_F(StatsThroughReports, SynchronousRun) { check_run(small_options(), root_ + "/sync"); }

TEST_F(StatsThroughReports, ThreadedRun) {
  SlamOptions o = small_options();
  o.system.mode = RunMode::kThreaded;
  o.system.max_lead = 3;
  check_run(o, root_ + "/threaded");
}

}  // namespace
}  // namespace unislam
