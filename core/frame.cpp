// RGB-D frame helpers.
#include "core/frame.h"

#include <algorithm>
#include <cmath>

namespace unislam {

size_t RgbdFrame::valid_depth_count() const {
  size_t n = 0;
  for (float d : depth_m.data) n += (std::isfinite(d) && d > 0) ? 1 : 0;
  return n;
}

ImageF to_float_rgb(const ImageU8& rgb8) {
  ImageF out(rgb8.width, rgb8.height, rgb8.channels);
  for (size_t i = 0; i < rgb8.data.size(); ++i) out.data[i] = rgb8.data[i] / 255.0f;
  return out;
}

ImageU8 to_u8_rgb(const ImageF& rgb) {
  ImageU8 out(rgb.width, rgb.height, rgb.channels);
  for (size_t i = 0; i < rgb.data.size(); ++i) {
    const float v = std::isfinite(rgb.data[i]) ? rgb.data[i] : 0.0f;
    out.data[i] = static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
  }
  return out;
}

}  // namespace unislam
