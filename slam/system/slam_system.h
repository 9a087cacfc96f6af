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
  bool resume = false;
  // For tests of resume: stop (as if killed) after this many frames, right after any checkpoint
  // of that frame; 0 = run to the end.
  int stop_after_frames = 0;
  std::function<void(const FrameReport&)> on_frame;  // progress callback
};

// Runs the whole sequence; returns an error for bad configuration or unusable data (before any
// work where possible). Bad individual frames are reported in stats.json, not fatal.
Status run_slam(const SlamOptions& options, const FrameSource& source, const std::string& out_dir,
                const RunControl& control);

}  // namespace unislam
