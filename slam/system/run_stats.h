// The statistics of a SLAM run as types, and their one JSON codec: the run loop writes them
// (stats.json, and the frames and totals of a checkpoint), `unislam report` reads them back
// through the same functions, so the two cannot disagree on a key. The reader is strict: a key
// it does not know, a missing key it needs or a value of the wrong type is an error naming the
// key, so a key renamed on either side fails instead of reading as absent. Each record's keys are
// one field list in run_stats.cpp (its visit()), which the writer and the reader both go through;
// a member has the name of its key, and the keys that files written by earlier versions lack are
// marked there with the value they read as.
// Depends on core only (library unislam_run_stats), so reports can read run directories without
// the SLAM system.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"

namespace unislam {

// A mapping call of a frame (docs/slam.md, "Per frame"). The periodic mapping every
// mapping.every frames is kGlobalBa when the BA strategy includes global BA, kLocalMapping
// (BA over the local window) for strategy "local", kMapping (no pose optimisation, all
// keyframes) for "none".
enum class MappingEventType { kInit, kLocalBa, kLlco, kGlobalBa, kLocalMapping, kMapping };
// "init", "local_ba", "llco", "global_ba", "local_mapping", "mapping": the names in stats.json.
const char* mapping_event_name(MappingEventType t);
std::optional<MappingEventType> mapping_event_from_name(const std::string& name);
// The periodic mapping's types (the events totals.periodic_mappings counts).
bool is_periodic_mapping(MappingEventType t);

struct MappingEvent {
  MappingEventType type = MappingEventType::kInit;
  // Frame numbers of the keyframes in the window; kInit has no window (the key is not written).
  std::vector<int> keyframes;
  int64_t iterations = 0;
  double ms = 0, first_loss = 0, last_loss = 0;
  int64_t poses_optimized = 0;  // not written for kInit
  bool operator==(const MappingEvent&) const = default;
};

// The geometric start of one frame (tracking.init = icp): point-to-plane ICP of its depth against
// the previous frame's.
struct IcpStats {
  bool valid = false;
  int64_t iterations = 0;
  double inlier_fraction = 0, rmse_m = 0;
  double shift_m = 0, shift_deg = 0;  // how far ICP moved the prediction
  // The tracking loss at the ICP pose and at the prediction on the same rays (a valid ICP only;
  // the lower one is the start; -1: no loss term there).
  double loss = 0, velocity_loss = 0;
  bool operator==(const IcpStats&) const = default;
};

// Tracking of one frame: optimised (the losses, rays and time), or not (`handling` says why,
// and only it and iterations = 0 are written). `iterations` counts every iteration run,
// `extra_iterations` those an uncertain frame added (tracking.uncertain_iteration_factor).
struct TrackingStats {
  int64_t iterations = 0;
  std::string handling;
  double first_loss = 0, best_loss = 0, ms = 0;
  int64_t rays = 0;
  int64_t extra_iterations = 0;
  // Fraction of the frame's tracking rays (all iterations) that the pixel-uncertainty mask
  // excluded from the tracking loss; 0 with the tracking masks off.
  double masked_fraction = 0;
  // The diagnosis of hard frames (beyond the paper; docs/slam.md, "Per frame"). Files written
  // before it read as the defaults (an empty `start` and no ICP).
  std::string start;                // the start the kept pose came from: velocity | previous | icp
  std::optional<IcpStats> icp;      // tracking.init = icp ran on this frame
  double last_loss = 0;
  bool converged = false;           // stopped on tracking.converge_*
  std::string escalation;           // why the budget was raised; empty when not
  double pose_change_m = 0, pose_change_deg = 0;  // what the optimisation moved the start by
  double unmapped_fraction = 0;     // first iteration's valid rays with weight < 0.5
  double median_depth_residual_m = 0;
  // tracking.recover_residual_m: "recovered" (tracked again, now below it) or "failed" (still
  // above: the frame is neither mapped nor a keyframe); empty when no re-tracking ran.
  std::string recovery;
  bool operator==(const TrackingStats&) const = default;
};

// The threaded loop's second tracking of a frame against the live map.
struct RetrackingStats {
  int64_t iterations = 0;
  double first_loss = 0, best_loss = 0, ms = 0;
  int64_t extra_iterations = 0;  // as in TrackingStats
  bool operator==(const RetrackingStats&) const = default;
};

// One frame's record (stats.json "frames"). An absent optional is a key not written: which keys
// a frame has depends on what happened to it (read or not, first frame, threaded loop).
struct FrameStats {
  uint64_t frame = 0;
  double timestamp = 0;
  double ms = 0;  // from reading the frame to the end of its mapping
  std::optional<double> valid_depth_fraction;  // frames that were read
  // A frame that could not be read: the reason and what was done instead.
  std::optional<std::string> error, handling;
  std::optional<TrackingStats> tracking;  // every read frame but the first
  std::optional<double> uncertainty;      // image-level uncertainty used by the schedule
  // Threaded loop: the second tracking and the uncertainty the first one had.
  std::optional<RetrackingStats> retracking;
  std::optional<double> uncertainty_at_tracking;
  std::optional<uint64_t> lead_frames;        // threaded loop: frames tracked but not yet mapped
  std::optional<double> covisibility_best;    // best co-visibility score with a keyframe
  std::optional<std::string> cooled_down;     // "local_ba" or "llco": triggered but suppressed
  bool periodic_replaced = false;             // written only when true
  bool mapped_for_unmapped_space = false;     // mapping.unmapped_fraction; written only when true
  // mapping.moving_margin_m: of the mapped frame's valid-depth pixels, the share left out as
  // moving (frames that were mapped with it on).
  std::optional<double> moving_pixel_fraction;
  std::optional<std::vector<MappingEvent>> events;  // read frames (may be empty)
  std::optional<uint64_t> keyframes;                // keyframes after the frame (read frames)
  // The field's SDF-to-density sharpness beta (paper eq. 2) after the frame's mapping (read
  // frames): a falling beta blurs every surface, so the rendered depth falls short of it.
  std::optional<double> field_beta;
  bool operator==(const FrameStats&) const = default;
};

// The counters and times the run accumulates (stats.json "totals", and a checkpoint's). In the
// threaded loop the tracking thread writes only the tracking and frame-count members and the
// mapping thread only the mapping and BA members.
struct RunTotals {
  double tracking_s = 0, mapping_s = 0;
  int64_t tracking_iterations = 0, mapping_iterations = 0;
  int local_ba = 0, llco = 0, failed_frames = 0, no_depth_frames = 0;
  // Periodic mappings run, and those of them that were global BA (the BA strategy includes
  // global BA); global_ba <= periodic_mappings.
  int periodic_mappings = 0, global_ba = 0;
  // The schedule's decisions (slam/mapping/schedule.h): frames whose uncertainty test or loop
  // test fired, extra mappings a cooldown suppressed, periodic mappings an extra one replaced.
  int local_ba_triggers = 0, llco_triggers = 0, cooled_down = 0, periodic_replaced = 0;
  int64_t max_mapping_iterations_per_frame = 0;  // the most mapping iterations one frame took (not frame 0)
  double elapsed_s = 0;  // accumulated over resumed segments
  double retracking_s = 0;  // threaded loop: frames tracked again against the live map
  // The intermediate checkpoints (system.checkpoint_every) in the frame loop: copying the state
  // into memory (and waiting for the previous write, when it is still running); part of the
  // frame loop's time (loop_s) but of no frame's. A resumed run's count lacks the checkpoint it
  // resumed from, which that checkpoint's totals could not hold.
  double checkpoint_s = 0;
  // Writing them to disk, on a second thread while the loop goes on (not part of loop_s); counted
  // when the loop next waits for the write, so a checkpoint's totals lack its own write.
  double checkpoint_write_s = 0;
  int64_t retracking_iterations = 0;
  // Tracking iterations that uncertain frames added (part of tracking_iterations).
  int64_t tracking_extra_iterations = 0;
  // Iterations whose loss or gradients were not finite and that therefore took no step, by stage
  // (tracking: the tracking thread; mapping calls and re-tracking: the mapping thread).
  int64_t skipped_nonfinite_tracking_steps = 0, skipped_nonfinite_mapping_steps = 0,
          skipped_nonfinite_retracking_steps = 0;
  // Hard frames (beyond the paper; docs/slam.md): frames whose start came from a valid ICP,
  // frames whose tracking budget was raised, frames tracked again from other starts (recovered:
  // below tracking.recover_residual_m after it; unrecovered: not mapped, not keyframes), and
  // mappings run because a frame looked into unmapped space (mapping.unmapped_fraction).
  int icp_starts = 0, escalated_frames = 0, recovered_frames = 0, unrecovered_frames = 0, unmapped_mappings = 0;
  bool operator==(const RunTotals&) const = default;
};

// What the end of a run adds to the totals (stats.json "totals", beside RunTotals' keys).
struct RunSummary {
  double loop_s = 0;  // the frame loop (tracking and mapping of every frame)
  uint64_t frames = 0;
  double fps = 0;               // frames / loop_s (the paper's FPS)
  double fps_with_outputs = 0;  // frames / elapsed_s (+ mesh, trajectories)
  double total_minutes = 0;
  double tracking_ms_per_iteration = 0, mapping_ms_per_iteration = 0;
  double tracking_iterations_per_frame = 0, mapping_iterations_per_frame = 0;
  int64_t parameter_count = 0;
  uint64_t keyframes = 0, keyframe_bytes = 0;
  int64_t peak_memory_bytes = 0;
  double mesh_s = 0;
  int64_t skipped_nonfinite_steps = 0;  // the three skipped-step counts of RunTotals together
  bool operator==(const RunSummary&) const = default;
};

// The rates and per-iteration figures of `t` (its elapsed_s the whole run's) for `frames` frames
// whose loop took `loop_s`; the measured members (parameters, keyframes, memory, mesh time) are
// left for the caller.
RunSummary summarize(const RunTotals& t, uint64_t frames, double loop_s);

struct DatasetStats {
  std::string type, root;
  uint64_t frames = 0;
  int width = 0, height = 0;
  bool operator==(const DatasetStats&) const = default;
};

// What built the binary that wrote the run and the CPU it ran on (stats.json "provenance"; the
// values of core/build_info.h): they change the numbers and the speed as much as the options do.
// Files written before it was recorded lack the key.
struct RunProvenance {
  std::string git_commit;  // `git describe --always --dirty` at build time, or "unknown"
  std::string compiler, build_type, cxx_flags;
  bool native = false, avx2 = false, avx512 = false;
  std::string cpu_model;  // /proc/cpuinfo "model name", or "unknown"
  bool operator==(const RunProvenance&) const = default;
};

// stats.json.
struct RunStats {
  std::string version;  // of the software that wrote it
  std::optional<RunProvenance> provenance;
  DatasetStats dataset;
  std::string label, preset, family, mode;
  uint64_t seed = 0;
  int threads = 0;
  std::vector<FrameStats> frames;
  RunTotals totals;   // elapsed_s: the whole run, outputs included
  RunSummary summary;  // in "totals" too
  bool operator==(const RunStats&) const = default;
};

// The codec. from_json leaves *out unspecified on error; the message names the key path
// (e.g. "frames[3].tracking.rays"), the caller names the file.
nlohmann::json to_json(const FrameStats& f);
Status from_json(const nlohmann::json& j, FrameStats* out);
nlohmann::json to_json(const std::vector<FrameStats>& frames);
Status from_json(const nlohmann::json& j, std::vector<FrameStats>* out);
nlohmann::json to_json(const RunTotals& t);
Status from_json(const nlohmann::json& j, RunTotals* out);
nlohmann::json to_json(const RunStats& s);
Status from_json(const nlohmann::json& j, RunStats* out);

// stats.json as the run writes it (atomically, one space indentation) and reads it back;
// errors name the file.
Status write_run_stats(const std::string& path, const RunStats& s);
Result<RunStats> read_run_stats(const std::string& path);

}  // namespace unislam
