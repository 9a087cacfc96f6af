// bounds.json reader (datasets/replica.h): {"bounds": [[x0, x1], [y0, y1], [z0, z1]]} or the
// bare list; what it returns must be six finite values with min < max on each axis.
#include <cmath>

#include "core/log.h"
#include "datasets/replica.h"
#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace unislam;
  set_log_level(LogLevel::kQuiet);
  const auto& s = fuzz::scratch();
  s.clear();
  auto b = read_bounds_json(s.write("bounds.json", fuzz::as_string(data, size)));
  if (!b.ok()) return 0;
  if (b->size() != 6) std::abort();
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite((*b)[2 * a]) || !std::isfinite((*b)[2 * a + 1]) || !((*b)[2 * a] < (*b)[2 * a + 1]))
      std::abort();
  return 0;
}
