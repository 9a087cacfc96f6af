// The run statistics' codec (slam/system/run_stats.h): a record with every key round-trips to the
// same value and the same bytes; the keys are exactly the documented ones (a rename inside the
// codec, which would round-trip, fails here); a key renamed or dropped in a file is an error
// naming it, and so is a value of the wrong type, except the keys older files lack, which read
// with their documented values.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "core/fileutil.h"
#include "slam/system/run_stats.h"

namespace unislam {
namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

MappingEvent event(MappingEventType type, double seed) {
  MappingEvent e;
  e.type = type;
  if (type != MappingEventType::kInit) {
    e.keyframes = {0, 3, 5};
    e.poses_optimized = 2;
  }
  e.iterations = 10 + static_cast<int64_t>(seed);
  e.ms = 1.25 * seed;
  e.first_loss = 0.5 + seed;
  e.last_loss = 0.25 + seed;
  return e;
}

// Every shape of frame the run writes: the first frame, a threaded frame with every optional key
// and every mapping type, a frame without valid depth, and one that could not be read.
RunStats full_stats() {
  RunStats s;
  s.version = "0.1.0";
  s.dataset = {"synthetic", "/data/room", 4, 96, 72};
  s.label = "fast-a";
  s.preset = "fast";
  s.family = "synthetic";
  s.mode = "threaded";
  s.seed = 7;
  s.threads = 2;
  FrameStats f0;
  f0.frame = 0;
  f0.timestamp = 0.0;
  f0.ms = 120.5;
  f0.valid_depth_fraction = 1.0;
  f0.events = std::vector<MappingEvent>{event(MappingEventType::kInit, 1)};
  f0.keyframes = 1;
  FrameStats f1;
  f1.frame = 1;
  f1.timestamp = 0.033;
  f1.ms = 40.25;
  f1.valid_depth_fraction = 0.75;
  f1.tracking = TrackingStats{};
  {
    TrackingStats& t = *f1.tracking;
    t.iterations = 6;
    t.first_loss = 0.09;
    t.best_loss = 0.07;
    t.ms = 3.5;
    t.rays = 512;
    t.extra_iterations = 3;
    t.masked_fraction = 0.125;
    // The hard-frame diagnosis, every member away from its default.
    t.start = "icp";
    t.icp = IcpStats{true, 17, 0.875, 0.0042, 0.031, 1.5, 0.061, 0.25};
    t.last_loss = 0.075;
    t.converged = true;
    t.escalation = "unmapped";
    t.pose_change_m = 0.004;
    t.pose_change_deg = 0.2;
    t.unmapped_fraction = 0.375;
    t.median_depth_residual_m = 0.0125;
    t.recovery = "recovered";
  }
  f1.uncertainty = 0.0021;
  f1.retracking = RetrackingStats{4, 0.08, 0.06, 2.5, 2};
  f1.uncertainty_at_tracking = 0.0031;
  f1.lead_frames = 2;
  f1.covisibility_best = 0.82;
  f1.cooled_down = "llco";
  f1.periodic_replaced = true;
  f1.mapped_for_unmapped_space = true;
  f1.events = std::vector<MappingEvent>{event(MappingEventType::kLocalBa, 2), event(MappingEventType::kLlco, 3),
                                        event(MappingEventType::kGlobalBa, 4), event(MappingEventType::kLocalMapping, 5),
                                        event(MappingEventType::kMapping, 6)};
  f1.keyframes = 2;
  f1.field_beta = 9.5;
  f1.moving_pixel_fraction = 0.25;
  FrameStats f2;
  f2.frame = 2;
  f2.timestamp = 0.066;
  f2.ms = 3.0;
  f2.valid_depth_fraction = 0.0;
  f2.tracking = TrackingStats{};
  f2.tracking->handling = "no valid depth: constant-velocity pose";
  f2.uncertainty = 0.0021;
  f2.covisibility_best = 0.0;
  f2.events = std::vector<MappingEvent>{};
  f2.keyframes = 2;
  FrameStats f3;
  f3.frame = 3;
  f3.timestamp = 0.099;
  f3.ms = 0.5;
  f3.error = "depth000003.png: not a PNG";
  f3.handling = "skipped with the constant-velocity pose";
  s.frames = {f0, f1, f2, f3};
  RunTotals& t = s.totals;
  t.tracking_s = 1.5;
  t.mapping_s = 2.5;
  t.tracking_iterations = 18;
  t.mapping_iterations = 130;
  t.local_ba = 1;
  t.llco = 1;
  t.failed_frames = 1;
  t.no_depth_frames = 1;
  t.periodic_mappings = 3;
  t.global_ba = 2;
  t.local_ba_triggers = 4;
  t.llco_triggers = 5;
  t.cooled_down = 6;
  t.periodic_replaced = 7;
  t.max_mapping_iterations_per_frame = 60;
  t.elapsed_s = 9.5;
  t.retracking_s = 0.75;
  t.checkpoint_s = 1.25;
  t.checkpoint_write_s = 2.5;
  t.retracking_iterations = 4;
  t.tracking_extra_iterations = 3;
  t.icp_starts = 8;
  t.escalated_frames = 9;
  t.recovered_frames = 10;
  t.unrecovered_frames = 11;
  t.unmapped_mappings = 12;
  t.skipped_nonfinite_tracking_steps = 2;
  t.skipped_nonfinite_mapping_steps = 5;
  t.skipped_nonfinite_retracking_steps = 1;
  s.summary = summarize(t, 4, 8.0);
  s.summary.parameter_count = 984325;
  s.summary.keyframes = 2;
  s.summary.keyframe_bytes = 4096;
  s.summary.peak_memory_bytes = 1 << 28;
  s.summary.mesh_s = 1.5;
  return s;
}

// Every key path, array elements as [] ("frames[].tracking.rays").
void key_paths(const json& j, const std::string& at, std::set<std::string>* out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string p = at.empty() ? it.key() : at + "." + it.key();
      out->insert(p);
      key_paths(it.value(), p, out);
    }
  } else if (j.is_array()) {
    for (const auto& e : j) key_paths(e, at + "[]", out);
  }
}

// Where every key is: its object's pointer and the key.
void key_locations(const json& j, const json::json_pointer& at, std::vector<std::pair<json::json_pointer, std::string>>* out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      out->push_back({at, it.key()});
      key_locations(it.value(), at / it.key(), out);
    }
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) key_locations(j[i], at / i, out);
  }
}

TEST(RunStatsCodec, EveryKeyRoundTripsToTheSameValueAndBytes) {
  const RunStats s = full_stats();
  const json j = to_json(s);
  RunStats back;
  ASSERT_TRUE(from_json(j, &back).ok()) << from_json(j, &back).message();
  EXPECT_EQ(back, s);
  EXPECT_EQ(to_json(back).dump(1), j.dump(1));

  const std::string dir = (fs::temp_directory_path() / ("unislam_stats_" + std::to_string(::getpid()))).string();
  ASSERT_TRUE(write_run_stats(dir + "/stats.json", s).ok());
  auto read = read_run_stats(dir + "/stats.json");
  ASSERT_TRUE(read.ok()) << read.status().message();
  EXPECT_EQ(*read, s);
  ASSERT_TRUE(write_run_stats(dir + "/again.json", *read).ok());
  EXPECT_EQ(read_file(dir + "/again.json").value(), read_file(dir + "/stats.json").value());
  fs::remove_all(dir);

  // The frames and the totals alone (a checkpoint's) round-trip too.
  std::vector<FrameStats> frames;
  ASSERT_TRUE(from_json(to_json(s.frames), &frames).ok());
  EXPECT_EQ(frames, s.frames);
  RunTotals totals;
  ASSERT_TRUE(from_json(to_json(s.totals), &totals).ok());
  EXPECT_EQ(totals, s.totals);
}

// The names are the file format: stats.json of earlier runs, docs/slam.md and the scripts that
// read it use them. Renaming a key inside the codec (writer and reader together) round-trips, so
// it is this list that fails.
TEST(RunStatsCodec, KeysAreTheDocumentedOnes) {
  std::set<std::string> keys;
  key_paths(to_json(full_stats()), "", &keys);
  const std::set<std::string> expected = {
      "dataset", "dataset.frames", "dataset.height", "dataset.root", "dataset.type", "dataset.width", "family",
      "frames", "frames[].cooled_down", "frames[].covisibility_best", "frames[].error", "frames[].events",
      "frames[].events[].first_loss", "frames[].events[].iterations", "frames[].events[].keyframes",
      "frames[].events[].last_loss", "frames[].events[].ms", "frames[].events[].poses_optimized",
      "frames[].events[].type", "frames[].frame", "frames[].handling", "frames[].keyframes", "frames[].lead_frames",
      "frames[].ms", "frames[].periodic_replaced", "frames[].retracking", "frames[].retracking.best_loss",
      "frames[].retracking.extra_iterations", "frames[].retracking.first_loss", "frames[].retracking.iterations",
      "frames[].retracking.ms",
      "frames[].timestamp", "frames[].tracking", "frames[].tracking.best_loss",
      "frames[].tracking.extra_iterations", "frames[].tracking.first_loss",
      "frames[].tracking.handling", "frames[].tracking.iterations", "frames[].tracking.masked_fraction",
      "frames[].tracking.ms", "frames[].tracking.rays", "frames[].tracking.start", "frames[].tracking.last_loss",
      "frames[].tracking.converged", "frames[].tracking.escalation", "frames[].tracking.pose_change_m",
      "frames[].tracking.pose_change_deg", "frames[].tracking.unmapped_fraction",
      "frames[].tracking.median_depth_residual_m", "frames[].tracking.recovery", "frames[].tracking.icp",
      "frames[].tracking.icp.valid", "frames[].tracking.icp.iterations", "frames[].tracking.icp.inlier_fraction",
      "frames[].tracking.icp.rmse_m", "frames[].tracking.icp.shift_m", "frames[].tracking.icp.shift_deg",
      "frames[].tracking.icp.loss", "frames[].tracking.icp.velocity_loss", "frames[].mapped_for_unmapped_space",
      "totals.icp_starts", "totals.escalated_frames", "totals.recovered_frames", "totals.unrecovered_frames",
      "totals.unmapped_mappings", "frames[].field_beta", "frames[].moving_pixel_fraction",
      "frames[].uncertainty", "frames[].uncertainty_at_tracking", "frames[].valid_depth_fraction", "label", "mode",
      "preset", "seed", "threads", "totals", "totals.checkpoint_s", "totals.checkpoint_write_s", "totals.cooled_down", "totals.elapsed_s",
      "totals.failed_frames",
      "totals.fps", "totals.fps_with_outputs", "totals.frames", "totals.global_ba", "totals.keyframe_bytes",
      "totals.keyframes", "totals.llco", "totals.llco_triggers", "totals.local_ba", "totals.local_ba_triggers",
      "totals.loop_s", "totals.mapping_iterations", "totals.mapping_iterations_per_frame",
      "totals.mapping_ms_per_iteration", "totals.mapping_s", "totals.max_mapping_iterations_per_frame",
      "totals.mesh_s", "totals.no_depth_frames", "totals.parameter_count", "totals.peak_memory_bytes",
      "totals.periodic_mappings", "totals.periodic_replaced", "totals.retracking_iterations", "totals.retracking_s",
      "totals.skipped_nonfinite_mapping_steps", "totals.skipped_nonfinite_retracking_steps",
      "totals.skipped_nonfinite_steps", "totals.skipped_nonfinite_tracking_steps",
      "totals.total_minutes", "totals.tracking_extra_iterations", "totals.tracking_iterations",
      "totals.tracking_iterations_per_frame",
      "totals.tracking_ms_per_iteration", "totals.tracking_s", "version"};
  EXPECT_EQ(keys, expected);
  std::vector<std::string> names;
  for (MappingEventType t : {MappingEventType::kInit, MappingEventType::kLocalBa, MappingEventType::kLlco,
                             MappingEventType::kGlobalBa, MappingEventType::kLocalMapping, MappingEventType::kMapping})
    names.push_back(mapping_event_name(t));
  EXPECT_EQ(names, (std::vector<std::string>{"init", "local_ba", "llco", "global_ba", "local_mapping", "mapping"}));
}

// What a writer that renamed one key would produce: the reader names the key, wherever it is.
TEST(RunStatsCodec, AKeyRenamedInTheFileIsAnErrorNamingIt) {
  const json j = to_json(full_stats());
  std::vector<std::pair<json::json_pointer, std::string>> where;
  key_locations(j, json::json_pointer(), &where);
  ASSERT_GT(where.size(), 100u);
  for (const auto& [parent, key] : where) {
    json renamed = j;
    json& obj = renamed[parent];
    obj[key + "_renamed"] = obj[key];
    obj.erase(key);
    RunStats out;
    const Status s = from_json(renamed, &out);
    ASSERT_FALSE(s.ok()) << parent.to_string() << "/" << key;
    // Missing under the old name or unknown under the new one (both contain the old name);
    // without "handling" a tracking record is one of an optimised frame, whose losses are missing.
    const bool shape = key == "handling" && parent.back() == "tracking";
    EXPECT_NE(s.message().find(shape ? "tracking.first_loss" : key), std::string::npos) << s.message();
    EXPECT_EQ(s.message().rfind("key '", 0), 0u) << s.message();
  }
  // The path, with the element, in the message.
  json bad = j;
  bad["frames"][1]["tracking"]["rays"] = "512";
  RunStats out;
  EXPECT_EQ(from_json(bad, &out).message(), "key 'frames[1].tracking.rays': expected an integer");
  bad = j;
  bad["frames"][1]["events"][2]["type"] = "global";
  EXPECT_EQ(from_json(bad, &out).message(), "key 'frames[1].events[2].type': unknown mapping event 'global'");
}

// Dropping a key is an error, except for the keys files written before them lack.
TEST(RunStatsCodec, OnlyTheKeysOlderFilesLackMayBeAbsent) {
  const RunStats full = full_stats();
  const json j = to_json(full);
  const std::set<std::string> optional_in_totals = {
      "retracking_s", "retracking_iterations", "checkpoint_s", "checkpoint_write_s", "local_ba_triggers", "llco_triggers",
      "cooled_down", "periodic_replaced", "max_mapping_iterations_per_frame", "periodic_mappings",
      "tracking_extra_iterations",
      "skipped_nonfinite_tracking_steps", "skipped_nonfinite_mapping_steps", "skipped_nonfinite_retracking_steps",
      "skipped_nonfinite_steps", "icp_starts", "escalated_frames", "recovered_frames", "unrecovered_frames",
      "unmapped_mappings"};
  for (auto it = j["totals"].begin(); it != j["totals"].end(); ++it) {
    json dropped = j;
    dropped["totals"].erase(it.key());
    RunStats out;
    const Status s = from_json(dropped, &out);
    EXPECT_EQ(s.ok(), optional_in_totals.count(it.key()) > 0) << it.key() << ": " << s.message();
    if (!s.ok()) {
      EXPECT_EQ(s.message(), "key 'totals." + it.key() + "': missing");
    }
  }
  for (const char* key : {"version", "dataset", "preset", "family", "mode", "seed", "threads", "frames", "totals"}) {
    json dropped = j;
    dropped.erase(key);
    RunStats out;
    EXPECT_EQ(from_json(dropped, &out).message(), std::string("key '") + key + "': missing");
  }
  // Before the split, global_ba counted every periodic mapping; before labels, a run went by
  // its preset.
  json old = j;
  old["totals"].erase("periodic_mappings");
  old["totals"]["global_ba"] = 5;
  old.erase("label");
  RunStats out;
  ASSERT_TRUE(from_json(old, &out).ok());
  EXPECT_EQ(out.totals.periodic_mappings, 5);
  EXPECT_EQ(out.totals.global_ba, 5);
  EXPECT_EQ(out.label, "fast");
  // Before the masked fraction was recorded, a tracked frame had none: it reads as 0.
  json unmasked = j;
  ASSERT_EQ(unmasked["frames"][1]["tracking"]["masked_fraction"], 0.125);
  unmasked["frames"][1]["tracking"].erase("masked_fraction");
  ASSERT_TRUE(from_json(unmasked, &out).ok());
  EXPECT_EQ(out.frames[1].tracking->masked_fraction, 0.0);
  EXPECT_EQ(out.frames[1].tracking->rays, 512);
  // Before the hard-frame diagnosis a tracked frame had none of its keys: the defaults; one of
  // them without the others is a file of no version, and the first missing one is named.
  json plain = j;
  for (const char* k : {"start", "last_loss", "converged", "escalation", "pose_change_m", "pose_change_deg",
                        "unmapped_fraction", "median_depth_residual_m", "recovery", "icp"})
    plain["frames"][1]["tracking"].erase(k);
  ASSERT_TRUE(from_json(plain, &out).ok());
  TrackingStats before;
  before.iterations = 6;
  before.first_loss = 0.09;
  before.best_loss = 0.07;
  before.ms = 3.5;
  before.rays = 512;
  before.extra_iterations = 3;
  before.masked_fraction = 0.125;
  EXPECT_EQ(*out.frames[1].tracking, before);
  json partial = j;
  partial["frames"][1]["tracking"].erase("start");
  EXPECT_EQ(from_json(partial, &out).message(), "key 'frames[1].tracking.start': missing");
  // Frames: only frame, timestamp and ms are always there.
  for (const char* key : {"frame", "timestamp", "ms"}) {
    json dropped = j;
    dropped["frames"][0].erase(key);
    EXPECT_EQ(from_json(dropped, &out).message(), std::string("key 'frames[0].") + key + "': missing");
  }
}

// Every key with the path the reader names it by ("frames[1].tracking.rays") and its array
// elements as [] ("frames[].tracking.rays").
struct KeyAt {
  json::json_pointer parent;
  std::string key, path, generic;
};
void keys_at(const json& j, const json::json_pointer& at, const std::string& path, const std::string& generic,
             std::vector<KeyAt>* out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string p = path.empty() ? it.key() : path + "." + it.key();
      const std::string g = generic.empty() ? it.key() : generic + "." + it.key();
      out->push_back({at, it.key(), p, g});
      keys_at(it.value(), at / it.key(), p, g, out);
    }
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i)
      keys_at(j[i], at / i, path + "[" + std::to_string(i) + "]", generic + "[]", out);
  }
}

RunStats full_stats_with_provenance() {
  RunStats s = full_stats();
  s.provenance = RunProvenance{"0123abc-dirty", "GNU 12.2.0", "Release", "-O3", true, true, false, "AMD EPYC"};
  return s;
}

// A stats.json written before each key that was added later reads as the default the field list
// gives it (which the writer then writes out).
TEST(RunStatsCodec, AFileLackingALaterKeyReadsItsDefault) {
  const json full = to_json(full_stats_with_provenance());
  // parent, key, the value it reads as (null: the key stays absent, an unset optional).
  const json::json_pointer totals("/totals"), tracking("/frames/1/tracking"), retracking("/frames/1/retracking");
  const std::vector<std::tuple<json::json_pointer, std::string, json>> later = {
      {totals, "retracking_s", 0.0},
      {totals, "retracking_iterations", 0},
      {totals, "checkpoint_s", 0.0},
      {totals, "checkpoint_write_s", 0.0},
      {totals, "local_ba_triggers", 0},
      {totals, "llco_triggers", 0},
      {totals, "cooled_down", 0},
      {totals, "periodic_replaced", 0},
      {totals, "max_mapping_iterations_per_frame", 0},
      {totals, "tracking_extra_iterations", 0},
      {totals, "skipped_nonfinite_tracking_steps", 0},
      {totals, "skipped_nonfinite_mapping_steps", 0},
      {totals, "skipped_nonfinite_retracking_steps", 0},
      {totals, "periodic_mappings", full["totals"]["global_ba"]},  // global_ba counted them all
      {totals, "icp_starts", 0},
      {totals, "escalated_frames", 0},
      {totals, "recovered_frames", 0},
      {totals, "unrecovered_frames", 0},
      {totals, "unmapped_mappings", 0},
      {totals, "skipped_nonfinite_steps", 0},
      {tracking, "extra_iterations", 0},
      {tracking, "masked_fraction", 0.0},
      {retracking, "extra_iterations", 0},
      {json::json_pointer(), "label", full["preset"]},  // a run went by its preset
      {json::json_pointer(), "provenance", nullptr}};
  const std::string dir = (fs::temp_directory_path() / ("unislam_later_" + std::to_string(::getpid()))).string();
  fs::create_directories(dir);
  for (const auto& [parent, key, value] : later) {
    json old = full;
    ASSERT_TRUE(old[parent].contains(key)) << parent.to_string() << "/" << key;
    old[parent].erase(key);
    ASSERT_TRUE(write_file_atomic(dir + "/stats.json", old.dump(1) + "\n").ok());
    const auto read = read_run_stats(dir + "/stats.json");
    ASSERT_TRUE(read.ok()) << key << ": " << read.status().message();
    json expected = full;
    if (value.is_null())
      expected[parent].erase(key);
    else
      expected[parent][key] = value;
    EXPECT_EQ(json::diff(expected, to_json(*read)), json::array()) << parent.to_string() << "/" << key;
  }
  fs::remove_all(dir);
  // The per-frame diagnosis's keys, added together: OnlyTheKeysOlderFilesLackMayBeAbsent.
}

// Every key a file must have is refused, named by its path, when it is missing or of the wrong
// type; only the later keys above and the keys written only when they apply may be absent.
TEST(RunStatsCodec, AMissingOrMistypedRequiredKeyIsRefusedNamingItsPath) {
  const json full = to_json(full_stats_with_provenance());
  std::vector<KeyAt> keys;
  keys_at(full, json::json_pointer(), "", "", &keys);
  ASSERT_GT(keys.size(), 150u);
  const std::set<std::string> may_be_absent = {
      // Written since a later version.
      "label", "provenance", "frames[].tracking.extra_iterations", "frames[].tracking.masked_fraction",
      "frames[].retracking.extra_iterations", "totals.retracking_s", "totals.retracking_iterations",
      "totals.checkpoint_s", "totals.checkpoint_write_s", "totals.local_ba_triggers", "totals.llco_triggers",
      "totals.cooled_down", "totals.periodic_replaced", "totals.max_mapping_iterations_per_frame",
      "totals.periodic_mappings", "totals.tracking_extra_iterations", "totals.skipped_nonfinite_tracking_steps",
      "totals.skipped_nonfinite_mapping_steps", "totals.skipped_nonfinite_retracking_steps",
      "totals.skipped_nonfinite_steps", "totals.icp_starts", "totals.escalated_frames", "totals.recovered_frames",
      "totals.unrecovered_frames", "totals.unmapped_mappings", "frames[].field_beta",
      "frames[].moving_pixel_fraction",
      // Written only when they apply to the frame.
      "frames[].valid_depth_fraction", "frames[].error", "frames[].handling", "frames[].tracking",
      "frames[].uncertainty", "frames[].retracking", "frames[].uncertainty_at_tracking", "frames[].lead_frames",
      "frames[].covisibility_best", "frames[].cooled_down", "frames[].periodic_replaced",
      "frames[].mapped_for_unmapped_space", "frames[].events", "frames[].keyframes", "frames[].tracking.icp"};
  size_t refused = 0;
  for (const KeyAt& k : keys) {
    RunStats out;
    json dropped = full;
    dropped[k.parent].erase(k.key);
    const Status missing = from_json(dropped, &out);
    if (may_be_absent.count(k.generic)) {
      EXPECT_TRUE(missing.ok()) << k.path << ": " << missing.message();
    } else if (k.generic == "frames[].tracking.handling") {
      // Without it, the record is one of an optimised frame, whose losses are missing.
      EXPECT_EQ(missing.message(), "key '" + k.path.substr(0, k.path.size() - 8) + "first_loss': missing");
    } else {
      EXPECT_EQ(missing.message(), "key '" + k.path + "': missing");
      ++refused;
    }
    json mistyped = full;
    json& v = mistyped[k.parent][k.key];
    v = v.is_string() ? json(1) : json("x");
    const Status wrong = from_json(mistyped, &out);
    EXPECT_EQ(wrong.message().rfind("key '" + k.path + "': expected ", 0), 0u) << k.path << ": " << wrong.message();
  }
  EXPECT_GT(refused, 100u);
}

// NaN and infinities are written as null (nlohmann::json) and read back as NaN.
TEST(RunStatsCodec, NonFiniteNumbersAreNull) {
  RunStats s = full_stats();
  s.summary.fps = std::numeric_limits<double>::infinity();
  s.frames[1].tracking->first_loss = std::numeric_limits<double>::quiet_NaN();
  const std::string text = to_json(s).dump(1);
  RunStats back;
  ASSERT_TRUE(from_json(json::parse(text), &back).ok());
  EXPECT_TRUE(std::isnan(back.summary.fps));
  EXPECT_TRUE(std::isnan(back.frames[1].tracking->first_loss));
  EXPECT_EQ(to_json(back).dump(1), text);
}

TEST(RunStatsCodec, SummaryRates) {
  RunTotals t;
  t.tracking_s = 2.0;
  t.tracking_iterations = 40;
  t.mapping_s = 3.0;
  t.mapping_iterations = 150;
  t.elapsed_s = 12.0;
  t.skipped_nonfinite_tracking_steps = 1;
  t.skipped_nonfinite_mapping_steps = 2;
  t.skipped_nonfinite_retracking_steps = 4;
  const RunSummary s = summarize(t, 11, 10.0);
  EXPECT_DOUBLE_EQ(s.fps, 1.1);
  EXPECT_DOUBLE_EQ(s.fps_with_outputs, 11 / 12.0);
  EXPECT_DOUBLE_EQ(s.total_minutes, 0.2);
  EXPECT_DOUBLE_EQ(s.tracking_ms_per_iteration, 50.0);
  EXPECT_DOUBLE_EQ(s.mapping_ms_per_iteration, 20.0);
  EXPECT_DOUBLE_EQ(s.tracking_iterations_per_frame, 4.0);  // the first frame is not tracked
  EXPECT_DOUBLE_EQ(s.mapping_iterations_per_frame, 150 / 11.0);
  EXPECT_EQ(s.skipped_nonfinite_steps, 7);  // tracking, mapping and re-tracking together
  const RunSummary none = summarize(RunTotals{}, 1, 0.0);
  EXPECT_EQ(none.fps, 0.0);
  EXPECT_EQ(none.tracking_ms_per_iteration, 0.0);
  EXPECT_EQ(none.tracking_iterations_per_frame, 0.0);
}

}  // namespace
}  // namespace unislam
