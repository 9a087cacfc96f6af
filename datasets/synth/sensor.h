// The sensor variant (docs/synth.md, "Sensor variant"): what structured-light and time-of-flight
// RGB-D sensors and hand-held capture do to a clean render. The static ground-truth scene is the
// clean one with a window cut into one wall and some furniture materials made IR-dark or glossy;
// the world the sensor sees adds a far textured backdrop behind the window and a person-sized
// cylinder walking through the room for part of the sequence, both absent from the ground-truth
// mesh. Frames get depth invalid on dark, glossy and backdrop surfaces, beyond a range and at
// grazing incidence, depth edges dilated or eroded and mixed ("flying") at discontinuities, an
// exposure and white-balance drift, and colour taken a few milliseconds after depth.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/raycaster.h"
#include "core/rng.h"
#include "core/se3.h"
#include "core/status.h"
#include "datasets/synth/render.h"
#include "datasets/synth/scene.h"

namespace unislam::synth {

// What a pixel's ray hit first, in the sensor world (the per-pixel reason depth may be missing).
enum class Surface : uint8_t { kNone = 0, kPlain, kDark, kGlossy, kBackdrop, kMover };
const char* surface_name(Surface s);

struct SensorOptions {
  double dark_fraction = 0.1;       // share of the furniture's surface area made IR-absorbing
  double glossy_fraction = 0.1;     // share made specular / glass-like
  double max_range_m = 4.0;         // z-depth beyond this is invalid
  double max_incidence_deg = 75.0;  // angle between the ray and the surface normal beyond this: invalid
  bool opening = true;              // a window in one wall onto a far textured backdrop
  int edge_shift_px = 1;            // > 0: foreground depth dilated by this many px; < 0: eroded (invalid)
  double edge_jump = 0.05;          // neighbour depth jump (relative to the nearer) that makes an edge
  double flying_prob = 0.5;         // probability that an edge pixel takes a mixed depth
  bool mover = true;                // a person-sized cylinder walking through the room
  double mover_start = 0.2;         // its first frame, as a fraction of the sequence
  double mover_duration = 0.35;     // its frames, as a fraction of the sequence
  double mover_speed_mps = 0.6;     // its walking speed
  double exposure_drift = 0.3;      // amplitude of the log exposure gain (all channels)
  double wb_drift = 0.1;            // amplitude of the log red and blue gains (white balance)
  double color_offset_ms = 10.0;    // colour taken this long after depth

  // Empty when valid, else the offending field and its range.
  Status Check() const;
};

// The window: an axis-aligned rectangle in the plane of wall `wall` (0: x = 0, 1: x = Lx,
// 2: y = 0, 3: y = Ly), from lo to hi (equal coordinates along the wall normal).
struct Opening {
  int wall = -1;
  Vec3d lo = Vec3d::Zero(), hi = Vec3d::Zero();
  int frames_in_view = 0;  // frames that see one of its probe points unoccluded (sensor.cpp)
};

// The moving object: a closed cylinder standing on the floor, present in frames
// [frame_begin, frame_end), its axis moving at constant speed from `start` to `end`.
struct Mover {
  double radius_m = 0.25, height_m = 1.7;
  Vec3d start = Vec3d::Zero(), end = Vec3d::Zero();
  int frame_begin = 0, frame_end = 0;
  int frames_in_view = 0;  // frames whose axis mid-point projects into the image
};

struct SensorWorld {
  SensorOptions options;
  // The ground truth's faces first (the clean scene with the window cut and the dark materials'
  // colours darkened), then the backdrop's; materials of both.
  SynthScene statics;
  size_t gt_faces = 0;
  std::shared_ptr<const RayCaster> caster;  // built from statics.mesh
  std::vector<Surface> material_surface;    // per material of statics
  bool has_opening = false;
  Opening opening;
  bool has_mover = false;
  Mover mover;
  SynthScene mover_scene;                        // the cylinder in its own frame (base centre at 0)
  std::shared_ptr<const RayCaster> mover_caster;
  std::vector<Vec3f> gains;                      // per frame RGB colour gain (1 at frame 0)
  double color_offset_frames = 0;                // color_offset_ms x fps / 1000

  // The static ground-truth mesh (mesh.ply): no backdrop, no moving object.
  TriangleMesh gt_mesh() const;
  bool mover_in_frame(int k) const { return has_mover && k >= mover.frame_begin && k < mover.frame_end; }
  // The cylinder's pose at time s (in frames; clamped to its frames).
  SE3d world_from_mover(double s) const;
};

// Builds the sensor world for `scene` and its camera path (the moving object keeps clear of the
// camera and is placed where the camera sees it most). Draws from its own streams of `seed`.
Result<SensorWorld> make_sensor_world(const SynthScene& scene, const std::vector<SE3d>& world_from_cam,
                                      const PinholeCamera& cam, const SensorOptions& options, uint64_t seed,
                                      double fps);

// A clean render of the sensor world: colour and exact z-depth as render_rgbd, plus what each
// pixel hit (Surface) and |cos| of its incidence angle (0 on a miss; both only when `classify`,
// else left empty: colour-only views). `mover_time` < 0: no moving object in the view, else its
// time in frames.
struct SensorView {
  RgbdImage rgbd;
  Image<uint8_t> surface;
  ImageF cos_incidence;
};
SensorView render_sensor_view(const SensorWorld& world, const PinholeCamera& cam, const SE3d& world_from_cam,
                              double mover_time, bool classify = true);

// The camera pose at time s in frames, interpolated on SE(3) between the two frames around it
// (extrapolated along the last step past the last frame).
SE3d pose_at_time(const std::vector<SE3d>& world_from_cam, double s);

// Sensor depth from a clean view: invalid on dark, glossy, backdrop surfaces, beyond the range
// and at grazing incidence; then the edges shifted and the flying pixels mixed (drawing from
// `rng` in raster order). Noise, quantisation, holes and dropout are degrade_depth's, after.
DepthImage sensor_depth(const SensorView& view, const SensorOptions& options, Rng* rng);

// Multiplies colour by the frame's gain, clamped to [0, 1].
void apply_gain(ImageF* color, const Vec3f& gain);

}  // namespace unislam::synth
