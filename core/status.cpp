// Error formatting and contract exceptions.
#include "core/status.h"

namespace unislam {

std::string format_error(const std::string& path, int line, const std::string& what) {
  std::string s = path;
  if (line > 0) s += ":" + std::to_string(line);
  if (!s.empty()) s += ": ";
  return s + what;
}

ContractError::ContractError(const char* file, int line, const std::string& what)
    : std::logic_error(std::string(file) + ":" + std::to_string(line) + ": contract broken: " + what) {}

void throw_contract(const char* file, int line, const std::string& what) {
  throw ContractError(file, line, what);
}

}  // namespace unislam
