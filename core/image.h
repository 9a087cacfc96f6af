// Plain interleaved images (no OpenCV in public headers): row-major, `channels` values a pixel.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace unislam {

template <class T>
struct Image {
  int width = 0, height = 0, channels = 1;
  std::vector<T> data;

  Image() = default;
  Image(int w, int h, int c = 1, T fill = T()) : width(w), height(h), channels(c),
      data(static_cast<size_t>(w) * h * c, fill) {}
  bool empty() const { return data.empty(); }
  size_t pixel_count() const { return static_cast<size_t>(width) * height; }
  T& at(int x, int y, int c = 0) { return data[(static_cast<size_t>(y) * width + x) * channels + c]; }
  const T& at(int x, int y, int c = 0) const {
    return data[(static_cast<size_t>(y) * width + x) * channels + c];
  }
  T* row(int y) { return data.data() + static_cast<size_t>(y) * width * channels; }
  const T* row(int y) const { return data.data() + static_cast<size_t>(y) * width * channels; }
};

using ImageF = Image<float>;      // colour RGB in [0,1] (3 channels) or a float map (1 channel)
using ImageU8 = Image<uint8_t>;   // 8-bit RGB
using ImageU16 = Image<uint16_t>; // raw depth as stored by the datasets
using DepthImage = Image<float>;  // depth in metres, 0 = invalid

}  // namespace unislam
