// Output folder rules (see output_dir.h).
#include "core/output_dir.h"

#include <filesystem>

#include "core/fileutil.h"

namespace unislam {
namespace fs = std::filesystem;

Result<OutputDirState> output_dir_state(const std::string& dir, const std::vector<std::string>& markers) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return OutputDirState::kFresh;
  if (!fs::is_directory(dir, ec)) return error_at(dir, "the output is a file, expected a folder");
  const bool empty = fs::is_empty(dir, ec);
  if (ec) return error_at(dir, "cannot list folder: " + ec.message());
  if (empty) return OutputDirState::kFresh;
  for (const std::string& m : markers)
    if (fs::exists(fs::path(dir) / m, ec)) return OutputDirState::kOwn;
  return OutputDirState::kForeign;
}

Status empty_folder(const std::string& dir) {
  std::error_code ec;
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(dir, ec)) entries.push_back(e.path());
  if (ec) return error_at(dir, "cannot list folder: " + ec.message());
  for (const fs::path& p : entries) {
    fs::remove_all(p, ec);
    if (ec) return error_at(p.string(), "cannot remove: " + ec.message());
  }
  return Status::Ok();
}

Status prepare_output_dir(const std::string& dir, const OutputDirRule& rule, bool overwrite, std::string* notice) {
  notice->clear();
  auto state = output_dir_state(dir, rule.markers);
  if (!state) return state.status();
  std::string marks;
  for (const std::string& m : rule.markers) marks += (marks.empty() ? "" : ", ") + m;
  switch (*state) {
    case OutputDirState::kFresh:
      return ensure_dir(dir);
    case OutputDirState::kOwn:
      if (overwrite || rule.replace_own) {
        *notice = overwrite ? "clearing " + dir + " (--overwrite)" : "replacing " + rule.holds + " in " + dir;
        return empty_folder(dir);
      }
      if (rule.keep_own) return Status::Ok();
      return error_at(dir, "the folder already holds " + rule.holds + " (" + marks +
                               "): pass --overwrite to replace it, or choose another " + rule.option);
    case OutputDirState::kForeign:
      break;
  }
  return error_at(dir, "the folder is not empty and holds " + rule.holds_none + " (no " + marks +
                           " in it): choose an empty or new " + rule.option +
                           (rule.replace_own ? std::string()
                                             : " (--overwrite empties only a folder that holds " + rule.holds + ")"));
}

}  // namespace unislam
