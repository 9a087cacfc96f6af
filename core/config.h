// YAML configuration with `inherit_from` (child overrides parent) flattened to dotted keys.
// Each value remembers the file and line it came from, so that an unknown key (one nothing
// asked for) is reported as an error naming the key and its file (house rule 2).
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/status.h"

namespace unislam {

// The most nodes a YAML document may have once its aliases are expanded (every scalar, list and
// map counts one). A configuration has hundreds; the bound stops a document of nested aliases
// ("billion laughs") from costing hours and gigabytes: such a document is an error naming the
// file and the line of the alias that crossed it.
constexpr uint64_t kMaxYamlNodes = 100000;

class Config {
 public:
  struct Entry {
    std::string value;  // the YAML scalar text, or a flow sequence "[a, b, c]" for lists
    std::string file;   // where it was set (or "--set" / "default")
    int line = 0;
  };

  // Loads a YAML file and, recursively, the files named by its `inherit_from` (a path or a
  // list of paths, relative to the file); later parents override earlier, the child all.
  static Result<Config> load(const std::string& path);
  // Parses YAML text (for tests and embedded presets); `name` stands for the file in messages.
  static Result<Config> parse(const std::string& yaml, const std::string& name);

  // Overrides or adds `key=value` (from the command line); `source` names it in messages.
  Status set_from_string(const std::string& assignment, const std::string& source = "--set");
  void set(const std::string& key, const std::string& value, const std::string& source = "code");
  // Merges `other` on top of this config (other wins).
  void merge(const Config& other);

  bool has(const std::string& key) const { return entries_.count(key) > 0; }
  // Typed getters: return the default when absent; record the key as known either way.
  // On a value that does not parse, return an error naming key, file and line.
  Result<double> get_double(const std::string& key, double def) const;
  Result<int64_t> get_int(const std::string& key, int64_t def) const;
  Result<bool> get_bool(const std::string& key, bool def) const;
  Result<std::string> get_string(const std::string& key, const std::string& def) const;
  Result<std::vector<double>> get_doubles(const std::string& key, const std::vector<double>& def) const;
  // Marks keys as known without reading them.
  void mark_known(const std::string& key) const { known_.insert(key); }
  // Error naming the first key no getter asked for (with its file and line), or OK.
  Status check_no_unknown_keys() const;
  // Every key under a dotted prefix (e.g. "tracking.").
  std::vector<std::string> keys_with_prefix(const std::string& prefix) const;
  const std::map<std::string, Entry>& entries() const { return entries_; }
  // The resolved config as nested YAML, with every key a getter asked for (defaults included).
  std::string to_yaml() const;

 private:
  std::map<std::string, Entry> entries_;
  mutable std::set<std::string> known_;
  mutable std::map<std::string, std::string> defaults_used_;  // key -> default text
};

}  // namespace unislam
