// The rule every command that writes a folder follows: it writes only into a new or empty
// folder, or into one that holds its own earlier output when told to replace it (--overwrite,
// which empties the folder first, so nothing of the earlier output mixes into the new one); it
// never writes into, or clears, a folder that holds anything else.
#pragma once

#include <string>
#include <vector>

#include "core/status.h"

namespace unislam {

// What a folder holds, as far as a writer is concerned.
enum class OutputDirState {
  kFresh,    // missing or empty
  kOwn,      // holds at least one of the writer's markers
  kForeign,  // holds something else
};

// Classifies `dir` by its `markers` (names of files or folders directly inside it that only the
// writer's own output has); an error when `dir` is a file or cannot be listed.
Result<OutputDirState> output_dir_state(const std::string& dir, const std::vector<std::string>& markers);

// Removes everything inside `dir` (not `dir` itself).
Status empty_folder(const std::string& dir);

// The output folder of one command.
struct OutputDirRule {
  std::string option = "--out";           // the option that names the folder, for the messages
  std::string holds;                      // what the own output is, e.g. "a synthetic sequence"
  std::string holds_none;                 // the same, negated: "no synthetic sequence"
  std::vector<std::string> markers;       // entries that mark the own output, e.g. {"synth.json"}
  bool keep_own = false;                  // a documented cache: the own output is kept and reused
};

// Prepares `dir` under `rule`: a new or empty folder is created; one holding the own output is
// emptied with `overwrite` (and `notice` says so), kept when the rule keeps it, else refused;
// any other non-empty folder is refused, with or without `overwrite`. A refusal names the folder,
// what it holds and the ways out (--overwrite, another folder).
Status prepare_output_dir(const std::string& dir, const OutputDirRule& rule, bool overwrite, std::string* notice);

}  // namespace unislam
