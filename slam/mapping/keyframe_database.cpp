// Keyframe storage.
#include "slam/mapping/keyframe_database.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace unislam {

int KeyframeDatabase::add(const RgbdFrame& frame, const SE3d& world_from_cam, Rng& rng,
                          const std::vector<uint8_t>* excluded) {
  Keyframe kf;
  kf.frame_index = frame.index;
  kf.world_from_cam = world_from_cam;
  std::vector<uint32_t> valid;
  const auto& d = frame.depth_m;
  valid.reserve(d.pixel_count());
  for (uint32_t i = 0; i < d.data.size(); ++i)
    if (std::isfinite(d.data[i]) && d.data[i] > 0 && !(excluded && (*excluded)[i])) valid.push_back(i);
  const size_t keep = std::min(valid.size(), static_cast<size_t>(std::llround(pixel_fraction_ * valid.size())));
  for (size_t k = 0; k < keep; ++k) {
    const size_t j = k + rng.uniform_int(valid.size() - k);
    std::swap(valid[k], valid[j]);
  }
  // Sorted storage keeps memory access in ray sampling sequential.
  std::sort(valid.begin(), valid.begin() + keep);
  kf.pixels.resize(keep);
  for (size_t k = 0; k < keep; ++k) {
    const uint32_t idx = valid[k];
    const int x = static_cast<int>(idx % d.width), y = static_cast<int>(idx / d.width);
    KeyframePixel& p = kf.pixels[k];
    p.x = static_cast<uint16_t>(x);
    p.y = static_cast<uint16_t>(y);
    p.depth_m = d.data[idx];
    for (int c = 0; c < 3; ++c) {
      const float v = frame.color.at(x, y, c);
      p.rgb[c] = static_cast<uint8_t>(std::lround(std::clamp(std::isfinite(v) ? v : 0.0f, 0.0f, 1.0f) * 255.0f));
    }
  }
  keyframes_.push_back(std::move(kf));
  return static_cast<int>(keyframes_.size()) - 1;
}

int KeyframeDatabase::find_frame(int frame_index) const {
  for (size_t i = 0; i < keyframes_.size(); ++i)
    if (keyframes_[i].frame_index == frame_index) return static_cast<int>(i);
  return -1;
}

size_t KeyframeDatabase::memory_bytes() const {
  size_t n = 0;
  for (const auto& kf : keyframes_) n += sizeof(Keyframe) + kf.pixels.capacity() * sizeof(KeyframePixel);
  return n;
}

std::string KeyframeDatabase::serialize() const {
  std::string out = "UKF1";
  auto put = [&](const void* p, size_t n) { out.append(static_cast<const char*>(p), n); };
  const uint64_t n = keyframes_.size();
  put(&n, 8);
  for (const auto& kf : keyframes_) {
    const int32_t idx = kf.frame_index;
    put(&idx, 4);
    const Mat4d m = kf.world_from_cam.matrix();
    put(m.data(), sizeof(double) * 16);
    const uint64_t np = kf.pixels.size();
    put(&np, 8);
    put(kf.pixels.data(), np * sizeof(KeyframePixel));
  }
  return out;
}

Status KeyframeDatabase::deserialize(const std::string& data, const std::string& source) {
  size_t pos = 0;
  auto get = [&](void* p, size_t n) {
    if (n > data.size() - pos) return false;
    // A keyframe without pixels (a frame without valid depth) has no buffer: memcpy's pointers
    // must not be null even for 0 bytes (found by fuzz_checkpoint).
    if (n == 0) return true;
    std::memcpy(p, data.data() + pos, n);
    pos += n;
    return true;
  };
  char magic[4];
  if (!get(magic, 4) || std::memcmp(magic, "UKF1", 4) != 0) return error_at(source, "not a keyframe checkpoint");
  uint64_t n = 0;
  if (!get(&n, 8)) return error_at(source, "truncated");
  keyframes_.clear();
  for (uint64_t k = 0; k < n; ++k) {
    Keyframe kf;
    int32_t idx;
    Mat4d m;
    uint64_t np;
    if (!get(&idx, 4) || !get(m.data(), sizeof(double) * 16) || !get(&np, 8) || np > data.size())
      return error_at(source, "truncated");
    kf.frame_index = idx;
    kf.world_from_cam = SE3d(m);
    kf.pixels.resize(np);
    if (!get(kf.pixels.data(), np * sizeof(KeyframePixel))) return error_at(source, "truncated");
    keyframes_.push_back(std::move(kf));
  }
  return Status::Ok();
}

}  // namespace unislam
