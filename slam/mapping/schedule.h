// Which mappings a frame gets (the algorithm box of paper 3.4) and the bounds that keep the
// mapping work per frame finite on any scene: an activated local BA or an LLCO that falls on a
// frame due for periodic mapping can replace that mapping instead of adding to it, and each of
// the two can be given a cooldown. With every bound off (replace_periodic = false, cooldowns 0)
// this is the paper's schedule: track; uncertainty check -> local BA; else co-visibility check
// -> LLCO; every n frames -> constant mapping with global BA.
#pragma once

#include <cstdint>
#include <string>

#include "slam/mapping/mapping_options.h"

namespace unislam {


// The frames of the last extra mappings (-1: none yet); part of a checkpoint so that a resumed
// run schedules exactly as an uninterrupted one.
struct MappingScheduleHistory {
  int64_t last_local_ba_frame = -1;
  int64_t last_llco_frame = -1;
};

enum class ExtraMapping { kNone, kLocalBa, kLlco };

struct FrameSchedule {
  ExtraMapping extra = ExtraMapping::kNone;
  bool periodic = false;            // run the periodic (constant) mapping
  bool local_ba_triggered = false;  // the uncertainty test fired (whether or not local BA ran)
  bool llco_triggered = false;      // a loop was tested and found (whether or not LLCO ran)
  bool cooled_down = false;         // a triggered extra mapping was suppressed by its cooldown
  bool periodic_replaced = false;   // the periodic mapping gave way to the extra one
};

// The schedule of frame `frame` (> 0; frame 0 is the initialisation). `uncertain`: tracking
// succeeded and the image-level uncertainty exceeds beta_unc. `loop_found`: the LLCO test
// (detect_loop) fires; it is consulted only when local BA does not run, as in the paper.
// Updates `history` with the extra mapping chosen.
FrameSchedule schedule_frame(const MappingOptions& options, int64_t frame, bool uncertain, bool loop_found,
                             MappingScheduleHistory* history);

}  // namespace unislam
