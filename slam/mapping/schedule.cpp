#include "slam/mapping/schedule.h"

namespace unislam {

std::string MappingScheduleConfig::validate() const {
  if (every <= 0) return "option 'mapping.every' must be positive, got " + std::to_string(every);
  if (local_ba_cooldown_frames < 0)
    return "option 'mapping.local_ba_cooldown_frames' must be >= 0, got " + std::to_string(local_ba_cooldown_frames);
  if (llco_cooldown_frames < 0)
    return "option 'mapping.llco_cooldown_frames' must be >= 0, got " + std::to_string(llco_cooldown_frames);
  return "";
}

namespace {
// True while frame is within `cooldown` frames after `last` (never when nothing ran yet).
bool cooling_down(int64_t frame, int64_t last, int cooldown) { return last >= 0 && frame - last <= cooldown; }
}  // namespace

FrameSchedule schedule_frame(const MappingScheduleConfig& config, int64_t frame, bool uncertain, bool loop_found,
                             MappingScheduleHistory* history) {
  FrameSchedule s;
  s.local_ba_triggered = config.use_local_ba && uncertain;
  if (s.local_ba_triggered) {
    if (cooling_down(frame, history->last_local_ba_frame, config.local_ba_cooldown_frames)) {
      s.cooled_down = true;
    } else {
      s.extra = ExtraMapping::kLocalBa;
      history->last_local_ba_frame = frame;
    }
  }
  // "else co-visibility check -> LLCO": only when no local BA runs on this frame.
  if (s.extra == ExtraMapping::kNone && config.use_llco && loop_found) {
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
