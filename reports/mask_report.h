// Where the pixel-uncertainty masks should act, and where they did (docs/evaluation.md,
// "report.html"): a sensor-variant sequence's synth.json records per frame the share of the depth
// camera's pixels on dark, glossy, backdrop (seen through the window) and moving surfaces
// (docs/synth.md, "Sensor variant"); a run's stats.json records per frame the fraction of
// tracking rays the mask took out (docs/slam.md). Reports pick the picture frame from the first
// and plot the second over frames, with the frames that see the window, glass or the moving
// object marked.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/status.h"
#include "slam/system/run_stats.h"

namespace unislam {

// synth.json "sensor"."frame_surfaces": per frame, shares in [0, 1] of the depth camera's pixels.
struct FrameSurfaces {
  std::vector<double> dark, glossy, backdrop, mover;
  size_t frames() const { return dark.size(); }
  // The four shares of frame k together (0 past the last frame).
  double total(size_t k) const;
};

// The frame surfaces of the sequence whose synth.json is `path`. nullopt, no error, when there is
// no such file or it records no "sensor"."frame_surfaces" (data not made by `unislam synth
// --variant sensor`); an error naming the file and the key when the file does not parse or the
// key is not four equally long arrays of numbers in [0, 1].
Result<std::optional<FrameSurfaces>> read_frame_surfaces(const std::string& path);

// "frameNNNNNN": the stem of a rendered frame's files in renders/ (slam/system/run_outputs.h).
std::string render_stem(int frame);

// The frames a run rendered: NNNNNN of its renders/exr/frameNNNNNN_uncertainty.exr, ascending.
std::vector<int> rendered_frames(const std::string& run_dir);

// The frame whose pictures a report shows: with surfaces, the rendered frame with the largest
// total share (the most pixels the masks are there for; ties, within 1e-9, go to the later frame), otherwise
// the last rendered frame. nullopt when nothing was rendered.
std::optional<int> picture_frame(const std::vector<int>& rendered, const FrameSurfaces* surfaces);

// stats.json's tracking.masked_fraction of `frame`; nullopt for a frame without a tracking record
// (the first frame, a frame that could not be read) or not in the file.
std::optional<double> masked_fraction_at(const RunStats& stats, int frame);

// For captions: "the tracking of frame N masked X % of its tracking rays (stats.json ...)",
// X the masked fraction in percent with 4 significant digits, or why the frame has none.
std::string masked_fraction_caption(const RunStats& stats, int frame);
// For captions: why `frame` is the picture frame (picture_frame()): with surfaces, its total share.
std::string picture_frame_reason(int frame, const FrameSurfaces* surfaces);

// Consecutive frames of `frames` (ascending) as intervals [first - 0.5, last + 0.5], for bands
// that cover each frame's slot on a frame axis.
std::vector<std::pair<double, double>> frame_intervals(const std::vector<int>& frames);

// The frames on which a share of `surfaces` is positive: backdrop (the window), glossy, mover.
struct FramesInView {
  std::vector<int> window, glossy, mover;
};
FramesInView frames_in_view(const FrameSurfaces& surfaces);

// The masked fraction of tracking rays over frames (%), one point per tracked frame, as inline
// SVG (reports/svg_plot.h); with surfaces, bands mark the frames that see the window, glossy or
// glass parts and the moving object.
std::string masked_fraction_plot(const RunStats& stats, const FrameSurfaces* surfaces);

// The masked fraction over a group of tracked frames: all of them, and with surfaces those that
// see the window, glossy parts, the moving object, and none of the three.
struct MaskedGroup {
  std::string frames_that;  // "are tracked", "see the window", ...
  size_t frames = 0;
  double median = 0, max = 0;  // fractions in [0, 1]; 0 when the group is empty
};
std::vector<MaskedGroup> masked_fraction_groups(const RunStats& stats, const FrameSurfaces* surfaces);
// The groups in one sentence: "median a % (largest b %) over the N tracked frames; ...".
std::string masked_groups_sentence(const std::vector<MaskedGroup>& groups);

}  // namespace unislam
