// The geometric start's cost per frame (slam/tracking/depth_icp.h) as a run pays it: the frame's
// depth pyramid (which the run keeps as the next frame's reference) and one alignment against
// the previous frame's pyramid, on 640x480 depth of a box room seen into a corner (three walls,
// every pixel valid), the frame 3 cm and 2 degrees from the previous one, started at the
// previous pose. Reported as frames per second; the argument is tracking.icp.finest_width_px
// (320, the default, and 160).
#include <benchmark/benchmark.h>

#include <cmath>

#include "core/camera.h"
#include "core/se3.h"
#include "slam/tracking/depth_icp.h"

namespace unislam {
namespace {

// z-depth of the inside of the box [-2, 2] x [-1.5, 1.5] x [-2, 2] seen from `pose`.
DepthImage box_depth(const PinholeCamera& cam, const SE3d& pose) {
  DepthImage d(cam.width, cam.height, 1, 0.0f);
  const Vec3d half(2.0, 1.5, 2.0);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const Vec3d dc((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0);
      const Vec3d dw = pose.linear() * dc, o = pose.translation();
      double t = 1e30;
      for (int a = 0; a < 3; ++a)
        if (std::abs(dw[a]) > 1e-12) t = std::min(t, ((dw[a] > 0 ? half[a] : -half[a]) - o[a]) / dw[a]);
      d.at(x, y) = static_cast<float>(t);  // dc.z() = 1: t is the z-depth
    }
  return d;
}

SE3d look_into_corner(const Vec3d& eye) {
  const Vec3d z = (Vec3d(2, 1.5, 2) - eye).normalized();
  const Vec3d x = Vec3d(0, 1, 0).cross(z).normalized();
  SE3d p = SE3d::Identity();
  p.linear().col(0) = x;
  p.linear().col(1) = z.cross(x);
  p.linear().col(2) = z;
  p.translation() = eye;
  return p;
}

// The benchmarks' frame pair: 640x480, the current frame 3 cm and 2 degrees from the reference.
struct IcpPair {
  PinholeCamera cam;
  SE3d ref_pose, cur_pose;
  DepthImage cur;
  IcpPair() {
    cam.width = 640;
    cam.height = 480;
    cam.fx = cam.fy = 525;
    cam.cx = 319.5;
    cam.cy = 239.5;
    ref_pose = look_into_corner(Vec3d(0.1, 0.2, -0.3));
    cur_pose = ref_pose;
    cur_pose.translation() += Vec3d(0.018, -0.012, 0.02);
    cur_pose.linear() = so3_exp(2 * M_PI / 180 * Vec3d(0.36, 0.8, -0.48)) * ref_pose.linear();
    cur = box_depth(cam, cur_pose);
  }
};

void BM_DepthIcp(benchmark::State& state) {
  const IcpPair pair;
  const PinholeCamera& cam = pair.cam;
  const SE3d& ref_pose = pair.ref_pose;
  const DepthImage& cur = pair.cur;
  DepthIcpOptions opt;
  opt.finest_width_px = static_cast<int>(state.range(0));
  const DepthPyramid ref = make_depth_pyramid(box_depth(cam, ref_pose), cam, opt);
  int64_t steps = 0;
  for (auto _ : state) {
    const DepthPyramid pyr = make_depth_pyramid(cur, cam, opt);
    const DepthIcpResult r = align_depth_icp(pyr, ref, ref_pose, ref_pose, opt);
    benchmark::DoNotOptimize(r.world_from_cam);
    steps += r.iterations;
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["steps/frame"] = static_cast<double>(steps) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DepthIcp)->Arg(320)->Arg(160)->Unit(benchmark::kMillisecond);

// An easy frame: the same pair, started at the true pose (a right
// constant-velocity prediction), with tracking.icp.agree_* at 5 mm and 0.5 degrees (measured,
// not in the presets), so the coarse levels confirm the start and the finest level is skipped.
void BM_DepthIcpRightPrediction(benchmark::State& state) {
  const IcpPair pair;
  const PinholeCamera& cam = pair.cam;
  const SE3d &ref_pose = pair.ref_pose, &cur_pose = pair.cur_pose;
  const DepthImage& cur = pair.cur;
  DepthIcpOptions opt;
  opt.agree_m = 0.005;
  opt.agree_deg = 0.5;
  const DepthPyramid ref = make_depth_pyramid(box_depth(cam, ref_pose), cam, opt);
  int64_t skipped = 0;
  for (auto _ : state) {
    const DepthPyramid pyr = make_depth_pyramid(cur, cam, opt);
    const DepthIcpResult r = align_depth_icp(pyr, ref, ref_pose, cur_pose, opt);
    benchmark::DoNotOptimize(r.world_from_cam);
    skipped += r.agrees_with_start;
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["skipped"] = static_cast<double>(skipped) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DepthIcpRightPrediction)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace unislam
