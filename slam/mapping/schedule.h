// Which mappings a frame gets (the algorithm box of paper 3.4) and the bounds that keep the
// mapping work per frame finite on any scene: an activated local BA or an LLCO that falls on a
// frame due for periodic mapping can replace that mapping instead of adding to it, and each of
// the two can be given a cooldown. With every bound off (replace_periodic = false, cooldowns 0)
// this is the paper's schedule: track; uncertainty check -> local BA; else co-visibility check
// -> LLCO; every n frames -> constant mapping with global BA.
#pragma once

#include <cstdint>
#include <string>

namespace unislam {

struct MappingScheduleConfig {
  int every = 4;                  // periodic mapping on frames i with i % every == 0
  bool use_local_ba = true;       // activated local BA enabled (mapping.ba)
  bool use_llco = true;           // LLCO enabled (mapping.ba)
  bool replace_periodic = false;  // an extra mapping on a periodic frame is that frame's mapping
  int local_ba_cooldown_frames = 0;  // after a local BA on frame j, none on frames j+1 .. j+c
  int llco_cooldown_frames = 0;      // after an LLCO on frame j, none on frames j+1 .. j+c
  std::string validate() const;
};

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
FrameSchedule schedule_frame(const MappingScheduleConfig& config, int64_t frame, bool uncertain, bool loop_found,
                             MappingScheduleHistory* history);

}  // namespace unislam
