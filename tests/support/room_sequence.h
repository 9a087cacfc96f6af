// Scripted RGB-D sequences served through the FrameSource interface, for end-to-end tests of the
// SLAM strategy: any camera path, every frame rendered on demand (no files) by a function the
// test gives (the analytic room of analytic_room.h, traced exactly, or any other renderer),
// ground truth for every frame, and frames that can be made unreadable. Tests set system.bounds
// themselves (the analytic room is [-1, 1]^3). Needs unislam_datasets.
#pragma once

#include <cmath>
#include <functional>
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

// A FrameSource over scripted camera poses whose frames come from `render` (called on demand,
// from any thread), with ground truth for every frame; frames in `unreadable` fail to read.
class ScriptedSequence : public FrameSource {
 public:
  using RenderFn = std::function<RgbdFrame(const SE3d& world_from_cam)>;
  ScriptedSequence(const PinholeCamera& cam, std::vector<SE3d> world_from_cam, RenderFn render,
                   std::set<size_t> unreadable = {}, std::string name = "scripted sequence")
      : cam_(cam), poses_(std::move(world_from_cam)), render_(std::move(render)), unreadable_(std::move(unreadable)) {
    summary_.type = "synthetic";
    summary_.root = std::move(name);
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
      return Status::Error(summary_.root + " frame " + std::to_string(i) + ": unreadable (scripted)");
    RgbdFrame f = render_(poses_[i]);
    f.index = static_cast<int>(i);
    f.timestamp = timestamp(i);
    f.has_gt_pose = f.gt_pose_valid = true;
    f.world_from_cam_gt = poses_[i];
    return f;
  }
  const DatasetSummary& summary() const override { return summary_; }
  const std::vector<SE3d>& poses() const { return poses_; }

 private:
  PinholeCamera cam_;
  std::vector<SE3d> poses_;
  RenderFn render_;
  std::set<size_t> unreadable_;
  DatasetSummary summary_;
};

// The analytic room at scripted poses, traced exactly.
class RoomSequence : public ScriptedSequence {
 public:
  RoomSequence(const PinholeCamera& cam, std::vector<SE3d> world_from_cam, std::set<size_t> unreadable = {})
      : ScriptedSequence(
            cam, std::move(world_from_cam), [cam](const SE3d& pose) { return trace_room_frame(cam, pose, 0); },
            std::move(unreadable), "analytic room") {}
};

}  // namespace unislam::test
