// Keyframe database (docs/slam.md, "Per frame"): every mapped frame becomes a keyframe storing a
// random fraction (10%) of its valid-depth pixels compactly, plus its current pose, which bundle
// adjustment refines. Memory: 12 bytes a stored pixel, so a 640x480 frame with all depth valid
// costs 0.1 * 307200 * 12 B = 369 KB.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/frame.h"
#include "core/rng.h"
#include "core/se3.h"
#include "core/status.h"

namespace unislam {

// One stored pixel: pixel coordinates, metric depth and 8-bit colour (the datasets' colour is
// 8-bit, so nothing is lost). 12 bytes.
struct KeyframePixel {
  uint16_t x, y;
  float depth_m;
  uint8_t rgb[3];
  uint8_t pad = 0;
};
static_assert(sizeof(KeyframePixel) == 12, "KeyframePixel must stay compact");

struct Keyframe {
  int frame_index = 0;
  SE3d world_from_cam = SE3d::Identity();
  std::vector<KeyframePixel> pixels;
};

class KeyframeDatabase {
 public:
  explicit KeyframeDatabase(double pixel_fraction = 0.1) : pixel_fraction_(pixel_fraction) {}

  // Stores round(fraction * valid) distinct valid-depth pixels drawn uniformly without
  // replacement (a partial Fisher-Yates shuffle). Frames without valid depth store nothing
  // but still become keyframes (their pose is kept). Pixels marked in `excluded` (per pixel,
  // row-major; null: none) are not candidates. Returns the keyframe's index.
  int add(const RgbdFrame& frame, const SE3d& world_from_cam, Rng& rng,
          const std::vector<uint8_t>* excluded = nullptr);

  size_t size() const { return keyframes_.size(); }
  bool empty() const { return keyframes_.empty(); }
  Keyframe& operator[](size_t i) { return keyframes_[i]; }
  const Keyframe& operator[](size_t i) const { return keyframes_[i]; }
  const std::vector<Keyframe>& all() const { return keyframes_; }
  std::vector<Keyframe>& all() { return keyframes_; }
  // Index of the keyframe made from frame `frame_index`, or -1.
  int find_frame(int frame_index) const;
  size_t memory_bytes() const;
  double pixel_fraction() const { return pixel_fraction_; }

  // The keyframes as bytes (a run's checkpoint): "UKF1", the keyframe count (uint64), then per
  // keyframe its frame index (int32), pose (16 doubles, column-major), pixel count (uint64) and
  // pixels (KeyframePixel as in memory); native byte order.
  std::string serialize() const;
  // Replaces the keyframes with those in `data` (from serialize); errors name `source`.
  Status deserialize(const std::string& data, const std::string& source);

 private:
  double pixel_fraction_;
  std::vector<Keyframe> keyframes_;
};

}  // namespace unislam
