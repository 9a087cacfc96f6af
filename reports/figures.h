// Pictures for reports: a top-down plot of estimated vs ground-truth camera paths.
#pragma once

#include <string>
#include <vector>

#include "core/image.h"
#include "core/image_io.h"
#include "core/se3.h"

namespace unislam {

// Draws both paths projected on the plane of the ground truth's two principal axes (the floor
// plane for hand-held indoor sequences, whatever the dataset's up axis), with a metric scale
// bar and a legend. Non-finite poses are skipped. Sizes in pixels.
ImageU8 plot_trajectories_topdown(const std::vector<Vec3d>& gt_positions, const std::vector<Vec3d>& est_positions,
                                  int width = 640, int height = 640);

// Image files side by side (same height after scaling), for "rendered beside ground truth".
ImageU8 side_by_side(const std::vector<ImageU8>& images, int gap_px = 4);

// colorize() (a float map as a jet-coloured image) lives in core/image_io.h.

}  // namespace unislam
