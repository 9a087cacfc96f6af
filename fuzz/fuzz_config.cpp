// Config loader (core/config.h): $SCRATCH/main.yaml and the files it may inherit from, a.yaml and
// b.yaml (input parts 0-2), then `key=value` overrides, one per line (part 3), as --set applies
// them; every key read back with each typed getter, the unknown-key check and the resolved
// YAML. Inputs naming a path outside the scratch folder ('/', '\' or "..") are skipped so that
// `inherit_from` can only reach the three files.
#include "core/config.h"
#include "core/log.h"
#include "fuzz/fuzz_support.h"

#include <sstream>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace unislam;
  set_log_level(LogLevel::kQuiet);
  const std::string input = fuzz::as_string(data, size);
  if (input.find_first_of("/\\") != std::string::npos || input.find("..") != std::string::npos) return 0;
  const auto& s = fuzz::scratch();
  s.clear();
  const auto parts = fuzz::split_files(input);
  const char* names[] = {"main.yaml", "a.yaml", "b.yaml"};
  for (size_t i = 0; i < parts.size() && i < 3; ++i) s.write(names[i], parts[i]);
  auto config = Config::load(s.file("main.yaml"));
  if (!config.ok()) return 0;
  if (parts.size() > 3) {
    std::istringstream lines(parts[3]);
    for (std::string line; std::getline(lines, line);) (void)config->set_from_string(line);
  }
  for (const auto& [key, entry] : config->entries()) {
    (void)config->get_double(key, 0.0);
    (void)config->get_int(key, 0);
    (void)config->get_bool(key, false);
    (void)config->get_doubles(key, {});
    (void)config->get_string(key, "");
  }
  (void)config->check_no_unknown_keys();
  // The resolved YAML must load again.
  if (!Config::parse(config->to_yaml(), "resolved").ok()) std::abort();
  return 0;
}
