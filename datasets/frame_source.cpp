// FrameSource helpers shared by all loaders.
#include "datasets/frame_source.h"

namespace unislam {

Trajectory ground_truth_trajectory(const FrameSource& source) {
  Trajectory traj;
  traj.has_timestamps = source.summary().type == "tum";
  for (size_t i = 0; i < source.size(); ++i) {
    const GtPose gt = source.gt_pose(i);
    if (gt.present) traj.push_back(source.timestamp(i), gt.world_from_cam);
  }
  return traj;
}

}  // namespace unislam
