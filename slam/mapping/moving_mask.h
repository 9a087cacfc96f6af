// The pixels of a frame that show something in front of the mapped scene (a moving object), found
// before mapping takes the frame (mapping.moving_margin_m; beyond the paper, docs/method.md,
// "Mapping without the moving object").
#pragma once

#include <cstdint>
#include <vector>

#include "core/camera.h"
#include "core/frame.h"
#include "core/se3.h"
#include "slam/field/scene_field.h"
#include "slam/render/renderer.h"

namespace unislam {

struct MovingMask {
  // Per pixel of the frame (row-major), 1: left out of mapping and of the keyframe's pixels.
  std::vector<uint8_t> excluded;
  // The pixels not excluded, in ascending order: the pool the current frame's mapping rays draw from.
  std::vector<uint32_t> kept;
  // Of the frame's valid-depth pixels, the share excluded.
  double valid_fraction = 0;
};

// The map is rendered at the frame's pose without the depth guide, so its samples reach the
// mapped surface behind whatever the frame measures: one ray through the centre pixel of each
// block of moving_mask_block_px(width) x as many pixels. A block is
// moving where that pixel has valid depth D, the rendered ray is opaque (accumulated weight
// p >= 0.5) and its rendered depth exceeds D + margin_m, and the map's SDF at the measured point is
// at least empty_sdf_m: the frame sees something in space the map holds as empty. Moving blocks and their 8 neighbours (the object's edges fall between block
// centres) exclude all their pixels.
MovingMask moving_object_mask(const field::SceneField<float>& field, render::Renderer<float>& renderer,
                              const PinholeCamera& cam, const RgbdFrame& frame, const SE3d& world_from_cam,
                              double margin_m, double empty_sdf_m);

// The block size moving_object_mask uses for an image `width` pixels wide.
int moving_mask_block_px(int width);

}  // namespace unislam
