// Pictures for reports: a top-down plot of estimated vs ground-truth camera paths.
#pragma once

#include <string>
#include <vector>

#include "core/image.h"
#include "core/image_io.h"
#include "core/se3.h"
#include "core/status.h"

namespace unislam {

// Draws both paths projected on the plane of the ground truth's two principal axes (the floor
// plane for hand-held indoor sequences, whatever the dataset's up axis), with a metric scale
// bar and a legend. Non-finite poses are skipped. Sizes in pixels.
ImageU8 plot_trajectories_topdown(const std::vector<Vec3d>& gt_positions, const std::vector<Vec3d>& est_positions,
                                  int width = 640, int height = 640);

// Image files side by side (same height after scaling), for "rendered beside ground truth".
ImageU8 side_by_side(const std::vector<ImageU8>& images, int gap_px = 4);

// colorize() (a float map as a jet-coloured image) lives in core/image_io.h.

// A float map (pixel or depth uncertainty) coloured on a log10 scale whose range is the data's
// own: the 1st to the 99th percentile of its positive finite values (a fixed range shows a
// converged map as one colour). Pixels <= 0 or non-finite take the low end. `scale` receives the
// range (for the colour bar, reports/svg_plot.h). Error when no pixel is positive and finite.
struct LogColouredMap {
  ImageU8 image;
  double lo = 0, hi = 0;  // the value range of the colours (lo > 0)
  // Pixels <= 0 or non-finite (drawn at the low end): a converged uncertainty map is mostly
  // exact zeros, which a caption should say rather than let the colour suggest a value.
  size_t not_positive = 0;
};
Result<LogColouredMap> colorize_log(const ImageF& map);

}  // namespace unislam
