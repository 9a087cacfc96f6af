// The subcommand registry's storage, and the former option names kept as aliases.
#include "apps/unislam/commands.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "core/status.h"

namespace unislam::app {

std::vector<Command>& command_registry() {
  static std::vector<Command> registry;
  return registry;
}

void print_error(const std::string& message) { std::fprintf(stderr, "unislam: error: %s\n", message.c_str()); }

int run_reporting_errors(const std::function<int()>& run) {
  try {
    return run();
  } catch (const UsageError& e) {
    print_error(e.what());
    return kExitUsage;
  } catch (const InputError& e) {
    print_error(e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    print_error(std::string("internal error: ") + e.what());
    return kExitBadInput;
  } catch (...) {
    print_error("internal error: an exception that is not a std::exception");
    return kExitBadInput;
  }
}

std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file()) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

namespace {
std::vector<std::string>& notices() {
  static std::vector<std::string> n;
  return n;
}
}  // namespace

CLI::Option* add_deprecated_alias(CLI::App* sub, CLI::Option* current, const std::string& old_name) {
  const std::string new_name = current->get_name();
  // Triggered while parsing, so the value is current's before CLI11 checks required options.
  return sub
      ->add_option_function<std::string>(
          old_name,
          [current, old_name, new_name](const std::string& v) {
            current->add_result(v);
            notices().push_back(old_name + " is deprecated and will be removed in the next release: use " +
                                new_name);
          },
          "former name of " + new_name)
      ->group("")
      ->trigger_on_parse();
}

std::vector<std::string> take_deprecation_notices() {
  std::vector<std::string> out;
  out.swap(notices());
  return out;
}

}  // namespace unislam::app
