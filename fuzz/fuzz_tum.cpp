// TUM RGB-D sequence lists (datasets/tum.h): rgb.txt, depth.txt, groundtruth.txt and cam.json
// (input parts 0-3, cut at fuzz_support.h's separator; missing parts are missing files),
// opened as the loader does: list parsing, sorting, nearest-time association, the first-pose
// re-expression and the sequence source over the associated frames. Listed images are only
// checked for existence (allow_missing_files), never read. The folder's name says freiburg1,
// so that the built-in calibration applies without cam.json.
#include "core/log.h"
#include "datasets/tum.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace unislam;
  set_log_level(LogLevel::kQuiet);
  const auto& s = fuzz::scratch();
  s.clear();
  const auto parts = fuzz::split_files(fuzz::as_string(data, size));
  const std::string root = "rgbd_dataset_freiburg1_fuzz";
  const char* names[] = {"rgb.txt", "depth.txt", "groundtruth.txt", "cam.json"};
  for (size_t i = 0; i < parts.size() && i < 4; ++i) s.write(root + "/" + names[i], parts[i]);
  DatasetOptions options;
  options.allow_missing_files = true;
  auto source = open_tum(s.file(root), options);
  if (source.ok()) (void)(*source)->summary();
  return 0;
}
