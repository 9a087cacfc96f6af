// The run directory's rules (docs/slam.md, "The run directory"): a run writes only into an empty
// or new folder, unless it resumes the run there or is told to clear it; a checkpoint carries the
// fingerprint of what determines its run, and a resume with anything else is refused, naming
// what differs; nothing a previous run or an interrupted writer left (final outputs, renders,
// temporary files) survives into the run that follows.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/status.h"
#include "datasets/frame_source.h"
#include "slam/system/options.h"

namespace unislam {

// What determines a run, key -> value as text.
using RunFingerprint = std::map<std::string, std::string>;

// The keys of option_values() that a fingerprint leaves out, because they cannot change what a
// run computes: system.threads (parallel_for is deterministic for any thread count),
// system.checkpoint_every (a checkpoint restores the state exactly) and system.max_frames (a
// resumed run may go on past the frames of the run it continues; one that would stop before its
// checkpoint is refused on its own).
const std::vector<std::string>& fingerprint_excluded_keys();

// The fingerprint of a run of `opt` on `source`: every option (option_values(), less
// fingerprint_excluded_keys()), "unislam.version", and the data: "data.path" (absolute),
// "data.type", "data.frames" (frames the dataset serves), "data.camera" (intrinsics and size),
// and "data.first_frame" / "data.last_frame" (SHA-256 over the SHA-256 of the frame's colour
// and depth files; of its decoded pixels for a source without files; "unreadable: why").
RunFingerprint run_fingerprint(const SlamOptions& opt, const FrameSource& source);

// "key: checkpoint A, now B" for each key whose values differ ("(absent)" for a key one side
// lacks), in key order; empty when the two are equal.
std::vector<std::string> fingerprint_differences(const RunFingerprint& checkpoint, const RunFingerprint& now);

namespace detail {

// Prepares `dir` for a run and says whether it resumes from the checkpoint there:
//  - a missing or empty folder: created, a fresh run;
//  - a folder holding a run (config.resolved.yaml or checkpoint/): with `resume` and a
//    checkpoint, true and nothing changed (the caller checks the checkpoint's fingerprint, then
//    calls clean_resumed_run_dir); with `resume` and no checkpoint, or with `overwrite`, it is
//    emptied (with a notice) and the run starts from the first frame; with neither, an error
//    saying to pass --resume or --overwrite;
//  - any other non-empty folder, or a file: an error (--overwrite empties only run folders).
// `notice` receives what was done to the folder ("clearing DIR (--overwrite)", "DIR holds no
// checkpoint ..."), or "": the caller logs it once the folder's run.log is open, so the log holds
// it too.
Result<bool> prepare_run_dir(const std::string& dir, bool resume, bool overwrite, std::string* notice);
// Before a resumed run goes on: removes the temporary files an interrupted writer left anywhere
// in `dir` and the previous final outputs (traj.txt, traj_kitti.txt, traj_tum.txt,
// mesh.ply, stats.json), which
// the run writes again, so none of them can outlive it (an empty mesh writes no mesh.ply).
Status clean_resumed_run_dir(const std::string& dir);

}  // namespace detail
}  // namespace unislam
