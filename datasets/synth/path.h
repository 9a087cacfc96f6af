// Hand-held-like camera loops through a synthetic scene: smooth, about step_m and deg_per_frame
// per frame at 30 Hz, sweeping the view around the room, closing the loop at the end, keeping
// clear of every surface. The degraded variant adds one burst of fast motion by reparametrising
// the same path (the frame count stays the same).
#pragma once

#include <cstdint>
#include <vector>

#include "core/raycaster.h"
#include "core/se3.h"
#include "core/status.h"
#include "datasets/synth/scene.h"

namespace unislam::synth {

struct PathOptions {
  int frames = 300;             // number of poses
  double step_m = 0.015;        // translation per frame at normal speed (1-2 cm at 30 Hz)
  double deg_per_frame = 1.0;   // rotation per frame at normal speed (~1 degree)
  double clearance_m = 0.3;     // minimum distance from the camera centre to any surface
  double height_m = 1.45;       // mean camera height above the floor
  uint64_t seed = 0;
  // Fast-motion burst (degraded variant): `burst_frames` steps at `burst_speed` times the
  // normal speed, starting at fraction `burst_start` of the sequence.
  bool burst = false;
  int burst_frames = 15;
  double burst_speed = 4.0;
  double burst_start = 0.5;

  // Empty when valid, else the offending field and the expected range.
  Status Check() const;
};

struct SynthPath {
  std::vector<SE3d> world_from_cam;  // OpenCV camera axes, camera-to-world
  // Steps i in [burst_begin, burst_end) (frame i -> i+1) move at burst speed; -1 when no burst.
  int burst_begin = -1, burst_end = -1;
  double min_clearance_m = 0;  // smallest camera-to-surface distance along the path
  int laps = 1;                // times the position loop is traversed
};

// Builds the path for `scene`; `caster` must be built from scene.mesh (clearance checks).
Result<SynthPath> make_path(const SynthScene& scene, const RayCaster& caster, const PathOptions& options);

// Camera-to-world rotation looking along `forward` (world) with world +z up, rolled by `roll`
// radians about the optical axis; OpenCV axes (x right, y down, z forward).
Mat3d look_rotation(const Vec3d& forward, double roll);

}  // namespace unislam::synth
