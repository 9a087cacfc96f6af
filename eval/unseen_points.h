// Unseen points (docs/evaluation.md, Depth L1): samples of a ground-truth mesh that no frame of a
// sequence sees, so that Depth L1's virtual views can avoid what the sequence never observed.
// Every `frame_stride`-th ground-truth camera casts its pixels against the mesh; a pixel counts
// only where the sensor measured a valid depth that the hit is not behind (so surfaces a sensor
// cannot measure, and parts hidden by things the mesh lacks, stay unseen); a sample is unseen
// when no such hit lies closer than `seen_radius_m`. The file (unseen.ply) records the settings.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/status.h"
#include "eval/culling.h"

namespace unislam::eval {

struct UnseenOptions {
  size_t samples = 200000;        // area-weighted surface samples of the ground-truth mesh
  uint64_t seed = 0;              // their sampling seed
  int frame_stride = 5;           // k: every k-th ground-truth frame casts its pixels
  int pixel_stride = 1;           // every n-th pixel column and row of those frames
  double seen_radius_m = 0.05;    // r: a sample closer than this to a seen hit is seen
  float near_m = 0.01f, far_m = 10.0f;  // hits outside this z-depth range see nothing
  // A pixel with valid sensor depth D sees its mesh hit at z-depth t only when t <= D + margin
  // (as sensor-depth culling); pixels with D = 0 see nothing. Without sensor depth every hit counts.
  double depth_margin_m = 0.06;
  Status Check() const;  // the first out-of-range value, named as in the file's header
};

struct UnseenPoints {
  std::vector<Vec3f> points;      // the unseen samples
  // Provenance; `recorded` is false for a plain point list (x y z lines, a foreign PLY).
  bool recorded = false;
  UnseenOptions options;
  size_t frames_used = 0;         // cameras that cast (after the stride)
  size_t frames_total = 0;        // ground-truth cameras given
  uint64_t hits_seen = 0;         // pixel hits that counted as seen
};

// Error when the mesh or the options are unusable, no camera is given, or a sensor depth image
// is missing or not the camera's size. Deterministic for a seed, whatever the thread count.
Result<UnseenPoints> compute_unseen_points(const TriangleMesh& gt, const CullingCameras& cams,
                                           const UnseenOptions& opt);

// unseen.ply: binary little-endian float x y z vertices, the settings as header comments
// ("comment unislam_unseen KEY VALUE").
Status write_unseen_points(const std::string& path, const UnseenPoints& u);

// Reads unseen.ply (settings and points), a PLY's vertices, or "x y z" lines. Errors name the file
// and what was expected: unreadable, corrupt, non-finite coordinates or settings, or no points
// (a file without recorded settings must hold at least one point; one written by
// write_unseen_points may hold none, when every sample was seen).
Result<UnseenPoints> read_unseen_points(const std::string& path);

}  // namespace unislam::eval
