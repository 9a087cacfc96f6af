// Test-only pause and fault points (see test_hook.h).
#include "core/test_hook.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace unislam {
namespace {

// A pause or fault point: NAME or NAME@K from its environment variable.
struct PausePoint {
  bool enabled = false;
  std::string name;
  long hit = 1;  // pause on this call of the point (1-based)
};

PausePoint read_point(const char* variable) {
  PausePoint q;
  const char* v = std::getenv(variable);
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
}

const PausePoint& configured_point() {
  static const PausePoint p = read_point("UNISLAM_TEST_PAUSE_AT");
  return p;
}

const PausePoint& configured_fault() {
  static const PausePoint p = read_point("UNISLAM_TEST_FAULT_AT");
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

bool test_fault_points_enabled() { return configured_fault().enabled; }

void test_fault_point(const std::string& name) {
  const PausePoint& p = configured_fault();
  if (!p.enabled || name != p.name) return;
  static std::atomic<long> calls{0};
  if (++calls != p.hit) return;
  throw std::runtime_error("test hook: fault at " + name);
}

}  // namespace unislam
