// The space the camera looked at (docs/method.md, "Mesh"): the union, over a run's keyframes, of
// each keyframe's view frustum up to its measured depth plus a margin. Marching cubes is limited
// to it (mesh.observed_only), so the mesh holds no surface that the field extrapolated into
// space no frame measured: behind the walls, outside every view, where the depth was invalid.
//
// Each view keeps a coarse depth map: the image in square cells of `cell_px` pixels, each holding
// the largest depth measured in it (and, where no measured pixel fell in a cell, the largest of its
// eight neighbours'). A point is observed by a view when it is in front of the camera, projects
// inside the image, and is at most the cell's depth plus `margin_m` away along the optical axis;
// a cell without a depth (no valid pixel in it or around it) observes nothing.
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/se3.h"

namespace unislam {

// A measured pixel: its image coordinates and depth (metres along the optical axis).
struct PixelDepth {
  float x = 0, y = 0, depth_m = 0;
};

class ObservedSpace {
 public:
  ObservedSpace(const PinholeCamera& cam, double margin_m, int cell_px = 8);

  // A view from `world_from_cam` that measured `pixels` (invalid depths, <= 0 or not finite, and
  // pixels outside the image are ignored).
  void add_view(const SE3d& world_from_cam, const std::vector<PixelDepth>& pixels);
  size_t views() const { return views_.size(); }

  // observed[k] = 1 when world point k (xyz interleaved, metres) is observed by some view, else 0.
  void contains(const float* xyz, size_t n, uint8_t* observed) const;
  bool contains(const Vec3d& p_world) const;

 private:
  struct View {
    float r[9], t[3];              // cam_from_world, row-major rotation
    std::vector<float> max_depth;  // cells_x * cells_y, 0 = observes nothing
    float lo[3], hi[3];            // world box around what the view can observe (a quick reject)
  };
  bool view_sees(const View& v, float x, float y, float z) const;

  PinholeCamera cam_;
  float margin_m_;
  int cell_px_, cells_x_, cells_y_;
  std::vector<View> views_;
};

}  // namespace unislam
