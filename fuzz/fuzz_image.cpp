// Colour and depth image reading (core/image_io.h) through OpenCV: the same bytes as an 8-bit
// colour image (JPEG/PNG), a 16-bit single-channel PNG and a depth PNG in metres. A decoded
// image must have the size and buffer it claims.
#include "core/image_io.h"
#include "core/log.h"
#include "fuzz/fuzz_support.h"

namespace {
template <class T>
void check(const unislam::Image<T>& img, int channels) {
  if (img.width <= 0 || img.height <= 0 || img.channels != channels ||
      img.data.size() != img.pixel_count() * channels)
    std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace unislam;
  set_log_level(LogLevel::kQuiet);
  const auto& s = fuzz::scratch();
  s.clear();
  const std::string path = s.write("in.img", fuzz::as_string(data, size));
  if (auto rgb = read_rgb8(path); rgb.ok()) check(*rgb, 3);
  if (auto raw = read_u16(path); raw.ok()) check(*raw, 1);
  if (auto depth = read_depth_png(path, 5000.0); depth.ok()) check(*depth, 1);
  return 0;
}
