// The datasets loaders read the generator's output back: Replica layout (detected as `synthetic`)
// and TUM layout, with the written intrinsics, depth scale, timestamps and ground-truth poses.
#include <gtest/gtest.h>

#include "core/image_io.h"
#include "datasets/dataset.h"
#include "datasets/synth/sequence.h"
#include "tests/datasets/synth/synth_test_util.h"

namespace unislam::synth {
namespace {
using test::TempDir;

SequenceOptions small(OutputFormat format) {
  SequenceOptions o;
  o.scene = "thin";
  o.seed = 4;
  o.frames = 20;
  o.width = 160;
  o.height = 120;
  o.format = format;
  return o;
}

void expect_same_camera(const PinholeCamera& a, const PinholeCamera& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_DOUBLE_EQ(a.fx, b.fx);
  EXPECT_DOUBLE_EQ(a.fy, b.fy);
  EXPECT_DOUBLE_EQ(a.cx, b.cx);
  EXPECT_DOUBLE_EQ(a.cy, b.cy);
}

TEST(SynthLoaders, ReplicaLayoutReadsBackAsSynthetic) {
  const SequenceOptions o = small(OutputFormat::kReplica);
  TempDir dir;
  ASSERT_TRUE(write_sequence(o, dir.path()).ok());
  const SequencePlan plan = plan_sequence(o).value();
  for (const char* type : {"auto", "synthetic", "replica"}) {
    auto src = open_dataset(dir.path(), type);
    ASSERT_TRUE(src.ok()) << src.status().message();
    const FrameSource& s = **src;
    if (std::string(type) != "replica") {
      EXPECT_EQ(s.type_name(), "synthetic");
    }
    ASSERT_EQ(s.size(), static_cast<size_t>(o.frames));
    expect_same_camera(s.camera(), plan.camera);
    EXPECT_EQ(s.depth_scale(), 6553.5);
    ASSERT_TRUE(s.has_ground_truth());
    for (int k = 0; k < o.frames; ++k) {
      const GtPose gt = s.gt_pose(k);
      ASSERT_TRUE(gt.present && gt.valid);
      EXPECT_LT((gt.world_from_cam.matrix() - plan.path.world_from_cam[k].matrix()).norm(), 1e-9) << k;
    }
    const RgbdFrame f = s.frame(7).value();
    const DepthImage written = read_depth_png(dir.file("results/depth000007.png"), 6553.5).value();
    EXPECT_EQ(f.depth_m.data, written.data);
    EXPECT_EQ(f.color.width, o.width);
    EXPECT_EQ(f.color.height, o.height);
  }
}

TEST(SynthLoaders, TumLayoutReadsBackWithTheWrittenIntrinsicsAndPoses) {
  const SequenceOptions o = small(OutputFormat::kTum);
  TempDir dir;
  ASSERT_TRUE(write_sequence(o, dir.path()).ok());
  const SequencePlan plan = plan_sequence(o).value();
  // Detected as synthetic (rgb.txt + cam.json + mesh.ply): camera and depth scale from cam.json,
  // poses in the mesh's world frame.
  auto src = open_dataset(dir.path(), "auto");
  ASSERT_TRUE(src.ok()) << src.status().message();
  const FrameSource& s = **src;
  EXPECT_EQ(s.type_name(), "synthetic");
  ASSERT_EQ(s.size(), static_cast<size_t>(o.frames));
  EXPECT_EQ(s.summary().dropped_frames, 0u);
  expect_same_camera(s.camera(), plan.camera);
  EXPECT_EQ(s.depth_scale(), 5000.0);
  for (int k = 0; k < o.frames; ++k) {
    EXPECT_NEAR(s.timestamp(k), k / 30.0, 1e-6);
    const GtPose gt = s.gt_pose(k);
    ASSERT_TRUE(gt.present && gt.valid);
    EXPECT_LT((gt.world_from_cam.matrix() - plan.path.world_from_cam[k].matrix()).norm(), 1e-9) << k;
  }
  const RgbdFrame f = s.frame(3).value();
  const DepthImage written = read_depth_png(dir.file("depth/0.100000.png"), 5000).value();
  EXPECT_EQ(f.depth_m.data, written.data);
  // Colour is lossless PNG in the TUM layout: the frame is the exact render, rounded to 8 bits.
  const RgbdImage exact = render_sequence_frame(plan, 3);
  double max_err = 0;
  for (size_t i = 0; i < exact.color.data.size(); ++i)
    max_err = std::max(max_err, static_cast<double>(std::abs(f.color.data[i] - exact.color.data[i])));
  EXPECT_LE(max_err, 0.5 / 255 + 1e-6);

  // Read as plain TUM: the written intrinsics still come from cam.json, and with the loader's
  // default (NICE-SLAM convention) the poses are relative to the first frame.
  auto tum = open_dataset(dir.path(), "tum");
  ASSERT_TRUE(tum.ok()) << tum.status().message();
  EXPECT_EQ((*tum)->type_name(), "tum");
  ASSERT_EQ((*tum)->size(), static_cast<size_t>(o.frames));
  expect_same_camera((*tum)->camera(), plan.camera);
  const SE3d first_inv = inverse(plan.path.world_from_cam[0]);
  for (int k : {0, 11}) {
    const SE3d expect = first_inv * plan.path.world_from_cam[k];
    EXPECT_LT(((*tum)->gt_pose(k).world_from_cam.matrix() - expect.matrix()).norm(), 1e-9);
  }
  // ... and with tum_first_pose_identity off, in groundtruth.txt's (the mesh's) frame.
  DatasetOptions keep;
  keep.tum_first_pose_identity = false;
  auto tum_world = open_dataset(dir.path(), "tum", keep);
  ASSERT_TRUE(tum_world.ok()) << tum_world.status().message();
  EXPECT_LT(((*tum_world)->gt_pose(11).world_from_cam.matrix() - plan.path.world_from_cam[11].matrix()).norm(), 1e-9);
}

}  // namespace
}  // namespace unislam::synth
