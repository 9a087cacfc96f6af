// A scripted RGB-D sequence of the analytic room (analytic_room.h) served through the FrameSource
// interface, for end-to-end tests of the SLAM strategy: any camera path, every frame traced
// exactly on demand (no files), ground truth for every frame, and frames that can be made
// unreadable. Tests set system.bounds themselves (the room is [-1, 1]^3). Needs unislam_datasets.
#pragma once

#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "datasets/frame_source.h"
#include "tests/support/analytic_room.h"

namespace unislam::test {

// The room camera's 70 x 56 degree field of view at width x height pixels.
inline PinholeCamera room_camera(int width, int height) {
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 45.0 * width / 64.0;
  c.cx = (width - 1) / 2.0;
  c.cy = (height - 1) / 2.0;
  return c;
}

// A camera at `eye` looking horizontally (world y is down in the room's views) at yaw `yaw_rad`
// about the world y axis: yaw 0 looks at the wall x = +1, pi / 2 at the wall z = +1.
inline SE3d room_yaw_view(const Vec3d& eye, double yaw_rad) {
  return look_at(eye, eye + Vec3d(std::cos(yaw_rad), 0.0, std::sin(yaw_rad)));
}

class RoomSequence : public FrameSource {
 public:
  RoomSequence(const PinholeCamera& cam, std::vector<SE3d> world_from_cam, std::set<size_t> unreadable = {})
      : cam_(cam), poses_(std::move(world_from_cam)), unreadable_(std::move(unreadable)) {
    summary_.type = "synthetic";
    summary_.root = "analytic room";
    summary_.frame_count = summary_.listed_frames = summary_.gt_pose_count = poses_.size();
    summary_.native_camera = cam_;
    summary_.intrinsics_source = "tests/support/room_sequence.h";
  }
  size_t size() const override { return poses_.size(); }
  const PinholeCamera& camera() const override { return cam_; }
  double depth_scale() const override { return 1.0; }
  bool has_ground_truth() const override { return true; }
  GtPose gt_pose(size_t i) const override {
    GtPose g;
    if (i >= poses_.size()) return g;
    g.present = g.valid = true;
    g.world_from_cam = poses_[i];
    return g;
  }
  double timestamp(size_t i) const override { return static_cast<double>(i) / 30.0; }
  Result<RgbdFrame> frame(size_t i) const override {
    if (i >= poses_.size() || unreadable_.count(i))
      return Status::Error("analytic room frame " + std::to_string(i) + ": unreadable (scripted)");
    RgbdFrame f = trace_room_frame(cam_, poses_[i], static_cast<int>(i));
    f.timestamp = timestamp(i);
    return f;
  }
  const DatasetSummary& summary() const override { return summary_; }
  const std::vector<SE3d>& poses() const { return poses_; }

 private:
  PinholeCamera cam_;
  std::vector<SE3d> poses_;
  std::set<size_t> unreadable_;
  DatasetSummary summary_;
};

}  // namespace unislam::test
