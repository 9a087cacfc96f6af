// PLY reader (core/mesh.h): ASCII and binary headers, vertex and face elements, skipped
// properties. A mesh that reads must pass or fail Check() cleanly, and one that passes must
// write and read back.
#include "core/log.h"
#include "core/mesh.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace unislam;
  set_log_level(LogLevel::kQuiet);
  const auto& s = fuzz::scratch();
  s.clear();
  auto mesh = read_ply(s.write("in.ply", fuzz::as_string(data, size)));
  if (!mesh.ok() || !mesh->Check().ok()) return 0;
  Vec3f lo, hi;
  mesh->bounds(&lo, &hi);
  (void)mesh->area();
  if (!write_ply(s.file("out.ply"), *mesh).ok()) std::abort();  // a checked mesh always writes
  auto back = read_ply(s.file("out.ply"));
  if (!back.ok() || back->vertices.size() != mesh->vertices.size() || back->faces != mesh->faces) std::abort();
  return 0;
}
