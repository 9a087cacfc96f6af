// cam.json reader (datasets/replica.h): intrinsics, depth scale, distortion, unknown keys.
#include "core/log.h"
#include "datasets/replica.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace unislam;
  set_log_level(LogLevel::kQuiet);
  const auto& s = fuzz::scratch();
  s.clear();
  auto cam = read_cam_json(s.write("cam.json", fuzz::as_string(data, size)));
  if (cam.ok() && !cam->camera.Check().ok()) std::abort();  // the reader validates the camera
  return 0;
}
