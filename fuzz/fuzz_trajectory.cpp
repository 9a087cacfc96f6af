// Trajectory readers: format detection and the TUM, Replica (16 values), KITTI (12 values) and
// EuRoC CSV parsers of core/trajectory.h on the same text, each parsed trajectory written and read back;
// and ScanNet's 4x4 pose/intrinsic matrix reader (datasets/scannet.h).
#include "core/log.h"
#include "core/trajectory.h"
#include "datasets/scannet.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace unislam;
  set_log_level(LogLevel::kQuiet);
  const std::string text = fuzz::as_string(data, size);
  (void)detect_trajectory_format_text(text, "in.txt", "pass --format");
  for (TrajectoryFormat f : {TrajectoryFormat::kTum, TrajectoryFormat::kReplica, TrajectoryFormat::kKitti,
                             TrajectoryFormat::kEuroc}) {
    auto traj = parse_trajectory(text, f, "in.txt");
    if (!traj.ok()) continue;
    (void)traj->count_non_finite();
    // What the writer produces must parse again with the same number of poses.
    auto back = parse_trajectory(format_trajectory(*traj, f), f, "out.txt");
    if (!back.ok() || back->size() != traj->size()) std::abort();
  }
  const auto& s = fuzz::scratch();
  s.clear();
  (void)read_matrix4(s.write("pose.txt", text));
  return 0;
}
