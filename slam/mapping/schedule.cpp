#include "slam/mapping/schedule.h"

namespace unislam {

namespace {
// True while frame is within `cooldown` frames after `last` (never when nothing ran yet).
bool cooling_down(int64_t frame, int64_t last, int cooldown) { return last >= 0 && frame - last <= cooldown; }
}  // namespace

FrameSchedule schedule_frame(const MappingOptions& config, int64_t frame, bool uncertain, bool loop_found,
                             MappingScheduleHistory* history) {
  FrameSchedule s;
  s.local_ba_triggered = uses_local_ba(config.ba) && uncertain;
  if (s.local_ba_triggered) {
    if (cooling_down(frame, history->last_local_ba_frame, config.local_ba_cooldown_frames)) {
      s.cooled_down = true;
    } else {
      s.extra = ExtraMapping::kLocalBa;
      history->last_local_ba_frame = frame;
    }
  }
  // "else co-visibility check -> LLCO": only when no local BA runs on this frame.
  if (s.extra == ExtraMapping::kNone && uses_llco(config.ba) && loop_found) {
    s.llco_triggered = true;
    if (cooling_down(frame, history->last_llco_frame, config.llco_cooldown_frames)) {
      s.cooled_down = true;
    } else {
      s.extra = ExtraMapping::kLlco;
      history->last_llco_frame = frame;
    }
  }
  const bool due = frame % config.every == 0;
  s.periodic_replaced = due && config.replace_periodic && s.extra != ExtraMapping::kNone;
  s.periodic = due && !s.periodic_replaced;
  return s;
}

}  // namespace unislam
