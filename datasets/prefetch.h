// Read-ahead for sequential access: a FrameSource wrapper whose background thread reads the next
// few frames into a bounded buffer while the caller works on the current one.
#pragma once

#include <memory>

#include "datasets/frame_source.h"

namespace unislam {

// Wraps `inner`; at most `depth` frames (>= 1) are held ahead of the last one requested.
// Random access still works (a miss reads synchronously and restarts the read-ahead there).
std::unique_ptr<FrameSource> make_prefetching_source(std::unique_ptr<FrameSource> inner, int depth);

}  // namespace unislam
