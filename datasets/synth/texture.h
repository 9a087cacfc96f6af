// Procedural solid textures: deterministic colour as a function of world position, so that the
// rendered colour at a ray hit and the mesh's vertex colours sample one exact ground truth.
#pragma once

#include <cstdint>

#include "core/se3.h"

namespace unislam::synth {

enum class Pattern : uint8_t {
  kWood,     // concentric rings around an axis, perturbed by noise (wood grain)
  kChecker,  // 3-D checkerboard of cubes of side `scale` with noise-modulated brightness
  kNoise,    // value-noise fBm (2 octaves) between two colours, feature size `scale`
  kStripes,  // soft parallel stripes of period `scale` across `axis`, plus noise
};

struct Material {
  Pattern pattern = Pattern::kNoise;
  Vec3f color_a = Vec3f(0.8f, 0.8f, 0.8f);  // RGB in [0,1]
  Vec3f color_b = Vec3f(0.2f, 0.2f, 0.2f);
  float scale_m = 0.1f;                     // feature size in metres
  Vec3f axis = Vec3f::UnitZ();              // unit axis (wood rings, stripes)
  Vec3f origin = Vec3f::Zero();             // pattern origin in world (m)
  uint32_t seed = 0;                        // noise lattice seed
};

// Colour of `material` at world point `p_world` (RGB, each in [0,1]).
Vec3f shade(const Material& material, const Vec3f& p_world);

// Value noise in [0,1): trilinear interpolation of hashed lattice values with smoothstep weights.
float value_noise(const Vec3f& p, uint32_t seed);

}  // namespace unislam::synth
