// OpenEXR float maps (core/image_io.h read_exr): one (Y) or three (R G B) channels.
#include "core/image_io.h"
#include "core/log.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace unislam;
  set_log_level(LogLevel::kQuiet);
  const auto& s = fuzz::scratch();
  s.clear();
  auto img = read_exr(s.write("in.exr", fuzz::as_string(data, size)));
  if (img.ok() && (img->width <= 0 || img->height <= 0 || (img->channels != 1 && img->channels != 3) ||
                   img->data.size() != img->pixel_count() * img->channels))
    std::abort();
  return 0;
}
