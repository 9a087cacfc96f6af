// A whole synthetic RGB-D sequence on disk: scene + path + renders (+ degradations), written in the
// Replica layout (results/frame%06d.jpg, results/depth%06d.png, traj.txt) or the TUM layout
// (rgb/, depth/, rgb.txt, depth.txt, groundtruth.txt), with cam.json, mesh.ply, bounds.json and
// synth.json (the options, for provenance). Output bytes depend only on the options.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "core/camera.h"
#include "core/status.h"
#include "datasets/synth/path.h"
#include "datasets/synth/render.h"
#include "datasets/synth/scene.h"
#include "datasets/synth/sensor.h"

namespace unislam::synth {

enum class OutputFormat { kReplica, kTum };

struct SequenceOptions {
  std::string scene = "room";     // scene_names()
  uint64_t seed = 0;              // scene layout, path and sensor noise
  int frames = 300;
  int width = 640, height = 480;
  bool degraded = false;          // --variant degraded: burst + depth degradations + blur
  bool sensor = false;            // --variant sensor: degraded (must be set too) + the sensor effects
  OutputFormat format = OutputFormat::kReplica;
  double fps = 30.0;              // timestamps (TUM) and nominal motion per frame
  double depth_scale = 0;         // units per metre; 0 = the format's (6553.5 Replica, 5000 TUM)
  int jpeg_quality = 95;          // Replica colour JPEGs
  // Colour rays per pixel side: n x n rays over each pixel's area, averaged (a real sensor
  // integrates its pixel; one centre ray aliases texture finer than a pixel: on office the
  // point-sampled frames differ from the area-integrated ones by 29 dB PSNR, docs/evaluation.md).
  // Depth stays the centre ray's. 1: one ray through the centre (the sequences made before).
  int pixel_samples = 3;
  double max_edge_m = 0.05;       // mesh subdivision
  PathOptions path;               // frames and seed are taken from above
  DegradeOptions degrade;
  SensorOptions sensor_options;   // the sensor variant's effects

  Status Check() const;
  double effective_depth_scale() const;
};

// Intrinsics for a width x height image: 525 px focal at 640 px wide (Kinect-like, ~62 degree
// horizontal field of view), scaled with the width; principal point at the image centre in the
// OpenCV convention, cx = (W - 1) / 2, cy = (H - 1) / 2.
PinholeCamera default_camera(int width, int height);

// Everything a sequence consists of, in memory (for tests and the writer).
struct SequencePlan {
  SequenceOptions options;
  SynthScene scene;
  std::shared_ptr<const RayCaster> caster;  // built from scene.mesh
  SynthPath path;
  PinholeCamera camera;
  std::vector<double> timestamps;  // k / fps rounded to microseconds (TUM file names match)
  // The sensor variant's world (null otherwise); its gt_mesh() replaces scene.mesh as mesh.ply.
  std::shared_ptr<const SensorWorld> sensor;
};
Result<SequencePlan> plan_sequence(const SequenceOptions& options);

// What the depth camera of a sensor-variant frame sees: the share of its pixels on each surface
// class without depth (synth.json "sensor"."frame_surfaces"; docs/synth.md).
struct SurfaceShares {
  double dark = 0, glossy = 0, backdrop = 0, mover = 0;
};

// Renders frame k of a plan (with the degradations when options.degraded, and the sensor effects
// when options.sensor), before quantisation of clean depth by the writer. `shares`, if given,
// receives the frame's SurfaceShares (all 0 outside the sensor variant).
RgbdImage render_sequence_frame(const SequencePlan& plan, int k, SurfaceShares* shares = nullptr);

struct SequenceSummary {
  int frames = 0;
  size_t triangles = 0;
  int burst_begin = -1, burst_end = -1;
  double min_clearance_m = 0;
};

// Writes the sequence into out_dir (created). `on_frame` is called once per written frame
// (serialised; from worker threads).
Result<SequenceSummary> write_sequence(const SequenceOptions& options, const std::string& out_dir,
                                       const std::function<void()>& on_frame = {});

}  // namespace unislam::synth
