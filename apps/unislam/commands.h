// Subcommand registry: each cmd_*.cpp defines a static CommandRegistrar that adds its CLI11
// subcommand and the function to run when it is chosen. main.cpp only dispatches.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace unislam::app {

// Exit codes (docs/architecture.md): 0 ok, 1 bad input, 2 usage.
constexpr int kExitOk = 0;
constexpr int kExitBadInput = 1;
constexpr int kExitUsage = 2;

// A command line that cannot be run as given: a missing or bad option value, found after CLI11
// parsed it (an unknown option or subcommand is CLI11's). main.cpp prints it as every error,
// "unislam: error: MESSAGE", and exits kExitUsage; the message names the option and the value.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An option's former name, kept for one release: hidden from --help, its value goes to `current`
// (whose ->required() it therefore meets) and using it leaves a notice naming the new flag, which
// main.cpp logs as a warning once the log level is known. Both names at once are refused by
// CLI11 as two values of one option.
CLI::Option* add_deprecated_alias(CLI::App* sub, CLI::Option* current, const std::string& old_name);
// The notices of the former names the command line used, in their order, and forgets them.
std::vector<std::string> take_deprecation_notices();

// Every error the tool prints is one line: "unislam: error: MESSAGE" on stderr.
void print_error(const std::string& message);

// Runs a chosen subcommand and turns whatever it throws into its exit code and one error line:
// UsageError 2; InputError 1; any other std::exception 1 ("internal error: WHAT"); and anything
// else thrown 1 ("internal error: an exception that is not a std::exception"), so that no throw
// reaches std::terminate.
int run_reporting_errors(const std::function<int()>& run);

// The names of the regular files in `dir`, sorted: what a --json result lists as written.
std::vector<std::string> files_in(const std::string& dir);

struct Command {
  std::string name;
  // Adds the subcommand (and its options) to the app; returns the run function, called when the
  // subcommand was parsed. The run function returns the exit code; it may throw InputError.
  std::function<std::function<int()>(CLI::App& app)> setup;
  int order = 100;  // position in --help
};

std::vector<Command>& command_registry();

struct CommandRegistrar {
  explicit CommandRegistrar(Command c) { command_registry().push_back(std::move(c)); }
};

}  // namespace unislam::app
