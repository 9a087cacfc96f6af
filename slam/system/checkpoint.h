// The checkpoint of a run (checkpoint/ in the run directory): what a resumed run needs to go on
// exactly as an uninterrupted one. Three files: the field with its optimiser state
// (field_NNNNNN.bin), the keyframe database (keyframes_NNNNNN.bin), and state.json, the commit
// point, written last and atomically, naming the other two; NNNNNN is the next frame. Files of
// older checkpoints are removed once state.json is written.
//
// state.json versions (each reads in this one):
//   1  the random stream as "rng": [4 words], "rng_has_spare", "rng_spare"; no mapper stream,
//      tracking uncertainty or schedule history (a resumed run starts them afresh)
//   2  "rng" and "rng_mapper" as {"s", "has_spare", "spare"}, "last_uncertainty",
//      "last_local_ba_frame", "last_llco_frame" (the last three absent in early files)
//   3  totals.periodic_mappings; totals.global_ba counts only periodic mappings that were global
//      BA (in 1 and 2 it counted every periodic mapping)
//   4  "fingerprint": {key: value} of what determines the run (run_dir.h), which --resume
//      compares (absent in 1 to 3: such a checkpoint resumes unchecked, with a warning)
//   5  "keyframes_sha256": the keyframes file's SHA-256, and "state_sha256": the SHA-256 of
//      state.json's own text as written without that key (the field file carries its own
//      checksum); --resume refuses a damaged file, naming it (absent in 1 to 4: unchecked)
// Internal to unislam_system.
#pragma once

#include <map>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/rng.h"
#include "core/se3.h"
#include "core/status.h"
#include "slam/field/scene_field.h"
#include "slam/mapping/keyframe_database.h"
#include "slam/mapping/schedule.h"
#include "slam/system/run_stats.h"

namespace unislam::detail {

inline constexpr int kCheckpointVersion = 5;

// state.json.
struct Checkpoint {
  int version = kCheckpointVersion;  // of the file read; written as kCheckpointVersion
  size_t next_frame = 0;             // frames [0, next_frame) are done
  std::vector<double> bounds;        // the scene bounds the field was made with
  Rng::State rng{};                  // the tracking (and synchronous loop's) stream
  std::optional<Rng::State> rng_mapper;  // the mapping thread's stream (absent: version 1)
  double last_uncertainty = 0;       // the tracking stage's, for frames it cannot track
  MappingScheduleHistory schedule;
  std::vector<SE3d> poses;           // frames [0, next_frame)
  std::vector<FrameStats> frames;    // their records
  RunTotals totals;                  // elapsed_s: up to the checkpoint
  std::map<std::string, std::string> fingerprint;  // empty: versions 1 to 3
  std::string keyframes_sha256;  // the keyframes file's, checked on reading it; empty: versions 1 to 4
  // The data files, relative to the checkpoint folder (set by write_checkpoint).
  std::string field_file, keyframes_file;
};

// Whether `dir` holds a committed checkpoint (its state.json).
bool has_checkpoint(const std::string& dir);

// A checkpoint copied into memory: what write_checkpoint_snapshot puts on disk, taken at one point
// of the frame loop so that the loop can go on changing the field while it is written.
struct CheckpointSnapshot {
  size_t next_frame = 0;
  std::string field_payload;           // field::field_state_payload
  std::string keyframes;               // KeyframeDatabase::serialize
  std::shared_ptr<nlohmann::json> state;  // state.json without its checksums (added when written)
  std::string field_file, keyframes_file;
};

// The snapshot of `c` with the field, optimiser and keyframes as they are now.
CheckpointSnapshot snapshot_checkpoint(const Checkpoint& c, const field::SceneField<float>& field,
                                       const field::FieldOptimizer<float>* optimizer, const KeyframeDatabase& kfs);
// Writes a snapshot's three files into `dir` (created), state.json last, then removes older data
// files. Safe on another thread: it touches only the snapshot and `dir`.
Status write_checkpoint_snapshot(const std::string& dir, const CheckpointSnapshot& snap);
// Both at once. The data file names follow from c.next_frame.
Status write_checkpoint(const std::string& dir, const Checkpoint& c, const field::SceneField<float>& field,
                        const field::FieldOptimizer<float>* optimizer, const KeyframeDatabase& kfs);

// Reads `dir`/state.json; errors name the file and the key. `strategy_has_global_ba`: whether
// the run's BA strategy includes global BA, which version 1 and 2 totals need (their global_ba
// counted every periodic mapping; read here as version 3 counts).
Result<Checkpoint> read_checkpoint(const std::string& dir, bool strategy_has_global_ba);

// Loads the field, optimiser state and keyframes that `c` names (`field` made with c.bounds).
Status read_checkpoint_data(const std::string& dir, const Checkpoint& c, field::SceneField<float>* field,
                            field::FieldOptimizer<float>* optimizer, KeyframeDatabase* kfs);

}  // namespace unislam::detail
