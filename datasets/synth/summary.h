// What `unislam synth` leaves besides the frames: the rule for its output folder and the one-line
// JSON summary of --json, shared by the tool and the Python module's synth() (docs/python.md), so
// both refuse the same folders and report the same numbers.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "core/output_dir.h"
#include "datasets/synth/sequence.h"

namespace unislam::synth {

// A sequence of synth's own is marked by synth.json (written last); any other folder, a user's
// dataset included, is never written into or cleared.
OutputDirRule sequence_output_rule();

// unseen.ply's count: points seen by no frame, of the mesh samples drawn.
struct UnseenCount {
  size_t points = 0, samples = 0;
};

// The --json object on one line (no newline): out, scene, variant, format, frames, width, height,
// seed, triangles, burst_begin, burst_end, min_clearance_m, unseen_points and unseen_fraction
// (null when no unseen.ply was written).
std::string summary_json(const std::string& out, const SequenceOptions& seq, const std::string& variant,
                         const std::string& format, const SequenceSummary& summary,
                         const std::optional<UnseenCount>& unseen);

}  // namespace unislam::synth
