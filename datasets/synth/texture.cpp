// Procedural solid textures (see texture.h). Integer hashing only, no std distributions, so the
// colours are identical on every platform and thread count.
#include "datasets/synth/texture.h"

#include <algorithm>
#include <cmath>

namespace unislam::synth {
namespace {

// Lattice hash: coordinates times large odd constants, xor-combined, then murmur3's finaliser
// (one avalanche per corner keeps the 8-corner value noise cheap on the render's hot path).
inline uint32_t fmix32(uint32_t h) {
  h ^= h >> 16;
  h *= 0x85EBCA6Bu;
  h ^= h >> 13;
  h *= 0xC2B2AE35u;
  h ^= h >> 16;
  return h;
}

inline float smooth(float t) { return t * t * (3.0f - 2.0f * t); }

inline Vec3f mix(const Vec3f& a, const Vec3f& b, float t) { return a + (b - a) * t; }

inline float frac(float x) { return x - std::floor(x); }

}  // namespace

float value_noise(const Vec3f& p, uint32_t seed) {
  const float fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const uint32_t ix = static_cast<uint32_t>(static_cast<int32_t>(fx));
  const uint32_t iy = static_cast<uint32_t>(static_cast<int32_t>(fy));
  const uint32_t iz = static_cast<uint32_t>(static_cast<int32_t>(fz));
  const float tx = smooth(p.x() - fx), ty = smooth(p.y() - fy), tz = smooth(p.z() - fz);
  constexpr uint32_t kX = 0x8DA6B343u, kY = 0xD8163841u, kZ = 0xCB1AB31Fu;
  // The 8 corner hashes as one fixed-size loop: the compiler turns it into 8-lane SIMD.
  const uint32_t sx = seed * 0x9E3779B9u;
  alignas(32) uint32_t h[8];
  alignas(32) float c[8];
  for (int k = 0; k < 8; ++k)
    h[k] = ((ix + (k & 1)) * kX ^ sx) ^ ((iy + ((k >> 1) & 1)) * kY) ^ ((iz + (k >> 2)) * kZ);
  for (int k = 0; k < 8; ++k) c[k] = static_cast<float>(fmix32(h[k]) >> 8) * (1.0f / 16777216.0f);
  // c[k]: corner (x + (k & 1), y + (k >> 1 & 1), z + (k >> 2)), blended trilinearly.
  const float x00 = c[0] + (c[1] - c[0]) * tx, x10 = c[2] + (c[3] - c[2]) * tx;
  const float x01 = c[4] + (c[5] - c[4]) * tx, x11 = c[6] + (c[7] - c[6]) * tx;
  const float y0 = x00 + (x10 - x00) * ty, y1 = x01 + (x11 - x01) * ty;
  return y0 + (y1 - y0) * tz;
}

Vec3f shade(const Material& m, const Vec3f& p_world) {
  const Vec3f q = p_world - m.origin;
  const float inv_scale = 1.0f / m.scale_m;
  Vec3f c;
  switch (m.pattern) {
    case Pattern::kWood: {
      // Rings of spacing scale around the axis; a noise term bends them into grain.
      const Vec3f radial = q - m.axis * q.dot(m.axis);
      const float bend = value_noise(q * (2.5f * inv_scale), m.seed);
      const float ring = frac(radial.norm() * inv_scale + 1.5f * bend);
      const float t = ring * ring;
      const float grain = value_noise(q * (12.0f * inv_scale), m.seed + 1u);
      c = mix(m.color_a, m.color_b, t) * (0.85f + 0.3f * grain);
      break;
    }
    case Pattern::kChecker: {
      const float sx = std::floor(q.x() * inv_scale), sy = std::floor(q.y() * inv_scale),
                  sz = std::floor(q.z() * inv_scale);
      const int parity = static_cast<int>(static_cast<int64_t>(sx + sy + sz) & 1);
      const float n = value_noise(q * (4.0f * inv_scale), m.seed);
      c = (parity ? m.color_a : m.color_b) * (0.8f + 0.4f * n);
      break;
    }
    case Pattern::kNoise: {
      const Vec3f p1 = q * inv_scale;
      // Two octaves: blotches at the feature size and detail at a fifth of it (high frequency).
      const float n = 0.65f * value_noise(p1, m.seed) + 0.35f * value_noise(p1 * 5.03f, m.seed + 7u);
      c = mix(m.color_a, m.color_b, std::clamp((n - 0.2f) * 1.7f, 0.0f, 1.0f));
      break;
    }
    case Pattern::kStripes: {
      const float s = frac(q.dot(m.axis) * inv_scale);
      const float tri = std::abs(2.0f * s - 1.0f);  // triangle wave in [0,1]
      const float n = value_noise(q * (3.0f * inv_scale), m.seed);
      c = mix(m.color_a, m.color_b, smooth(tri)) * (0.85f + 0.3f * n);
      break;
    }
    default:
      c = m.color_a;
  }
  return c.cwiseMax(0.0f).cwiseMin(1.0f);
}

}  // namespace unislam::synth
