// The Uni-SLAM run loop (supp. algorithm box): track every frame; an uncertain frame activates
// local BA; otherwise a co-visible old keyframe activates local loop-closure optimisation; every
// n frames constant mapping with global BA. Writes the run directory (config.resolved.yaml,
// traj.txt, traj_tum.txt, mesh.ply, stats.json, renders/, checkpoint/) with atomic writes, and
// resumes from the last complete checkpoint.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "core/status.h"
#include "datasets/frame_source.h"
#include "slam/system/options.h"

namespace unislam {

struct FrameReport {
  int frame = 0;
  int frames_total = 0;
  double fps = 0;
  double uncertainty = 0;
  std::string events;  // e.g. "LBA", "LLCO", "GBA"
};

struct RunControl {
  // The run directory (run_dir.h): `resume` continues the checkpoint there (refused when its
  // fingerprint differs; from the first frame when there is none); `overwrite` empties a folder
  // holding another run first. With neither, a folder that is not empty is refused.
  bool resume = false;
  bool overwrite = false;
  // For tests of resume: stop (as if killed) after this many frames, right after any checkpoint
  // of that frame; 0 = run to the end.
  int stop_after_frames = 0;
  std::function<void(const FrameReport&)> on_frame;  // progress callback
  // Test-only fault injection: called with the frame index right before that frame is tracked
  // / mapped, on the thread that does the work (the mapping thread in system.mode=threaded).
  // Tests throw from them to check that a failure on either thread ends the run with its
  // message; `unislam run` sets them only under UNISLAM_TEST_FAULT_AT (core/test_hook.h), and
  // unset they change nothing.
  std::function<void(size_t)> before_tracking, before_mapping;
};

// Runs the whole sequence; returns an error for bad configuration or unusable data (before any
// work where possible). Bad individual frames are reported in stats.json, not fatal. In
// system.mode=threaded an exception on the mapping thread becomes an error naming the thread
// and the frame, and one on the tracking thread is rethrown after the mapping thread has been
// stopped and joined (as the synchronous loop lets it through), so neither ends in
// std::terminate.
Status run_slam(const SlamOptions& options, const FrameSource& source, const std::string& out_dir,
                const RunControl& control);

}  // namespace unislam
