// Test-only pause points (see test_hook.h).
#include "core/test_hook.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>

namespace unislam {
namespace {

struct PausePoint {
  bool enabled = false;
  std::string name;
  long hit = 1;  // pause on this call of the point (1-based)
};

const PausePoint& configured_point() {
  static const PausePoint p = [] {
    PausePoint q;
    const char* v = std::getenv("UNISLAM_TEST_PAUSE_AT");
    if (v == nullptr || *v == '\0') return q;
    q.enabled = true;
    q.name = v;
    const size_t at = q.name.rfind('@');
    if (at != std::string::npos) {
      char* end = nullptr;
      const long k = std::strtol(q.name.c_str() + at + 1, &end, 10);
      if (end != nullptr && *end == '\0' && k >= 1) {
        q.hit = k;
        q.name.resize(at);
      }
    }
    return q;
  }();
  return p;
}

}  // namespace

bool test_pause_points_enabled() { return configured_point().enabled; }

bool test_pause_point_starts_with(const std::string& prefix) {
  const PausePoint& p = configured_point();
  return p.enabled && p.name.rfind(prefix, 0) == 0;
}

void test_pause_point(const std::string& name) {
  const PausePoint& p = configured_point();
  if (!p.enabled || name != p.name) return;
  static std::atomic<long> calls{0};
  if (++calls != p.hit) return;
  std::fprintf(stderr, "unislam: test hook: paused at %s\n", name.c_str());
  std::fflush(stderr);
  for (;;) ::pause();  // until the test's SIGKILL
}

}  // namespace unislam
