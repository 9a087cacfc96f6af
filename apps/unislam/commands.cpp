// The subcommand registry's storage.
#include "apps/unislam/commands.h"

namespace unislam::app {

std::vector<Command>& command_registry() {
  static std::vector<Command> registry;
  return registry;
}

}  // namespace unislam::app
