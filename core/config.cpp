// Config loading on yaml-cpp.
#include "core/config.h"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "core/fileutil.h"

namespace unislam {
namespace fs = std::filesystem;

namespace {

// Counts the nodes of a YAML document as they would be once its aliases are expanded, from the
// parser's events (no tree is built). yaml-cpp shares an aliased node instead of copying it, but
// reading the tree (flattening maps, emitting lists) visits every expansion, so a few lines of
// nested aliases ("billion laughs") cost exponential time and memory. An alias inside the node
// it names makes a cycle, which no reader could finish: refused too.
class ExpandedSize final : public YAML::EventHandler {
 public:
  struct Refused {
    int line;
    std::string what;
  };
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t a) override { leaf(m, a); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t a, const std::string&) override {
    leaf(m, a);
  }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t a) override {
    for (const Open& o : open_)
      if (o.anchor == a)
        throw Refused{m.line + 1, "a YAML alias inside the node its anchor names (a cycle); expected an alias to "
                                  "a finished node"};
    const auto it = size_.find(a);
    add(m, it == size_.end() ? 1 : it->second);
  }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t a, YAML::EmitterStyle::value) override {
    open(m, a);
  }
  void OnSequenceEnd() override { close(); }
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t a, YAML::EmitterStyle::value) override {
    open(m, a);
  }
  void OnMapEnd() override { close(); }

 private:
  void add(const YAML::Mark& m, uint64_t n) {
    total_ += n;  // n <= kMaxYamlNodes + 1 (sizes are only recorded below the bound): no overflow
    if (total_ > kMaxYamlNodes)
      throw Refused{m.line + 1, "YAML aliases expand the document beyond " + std::to_string(kMaxYamlNodes) +
                                    " nodes (expected a configuration of keys and values; nested aliases that "
                                    "multiply?)"};
  }
  void leaf(const YAML::Mark& m, YAML::anchor_t a) {
    add(m, 1);
    if (a) size_[a] = 1;
  }
  void open(const YAML::Mark& m, YAML::anchor_t a) {
    add(m, 1);
    open_.push_back({a, total_ - 1});
  }
  void close() {
    if (open_.empty()) return;
    if (open_.back().anchor) size_[open_.back().anchor] = total_ - open_.back().total_before;
    open_.pop_back();
  }
  struct Open {
    YAML::anchor_t anchor;
    uint64_t total_before;
  };
  std::vector<Open> open_;
  std::map<YAML::anchor_t, uint64_t> size_;
  uint64_t total_ = 0;
};

// YAML::Load with the expansion bound checked first; errors name `name` and the line.
// The first byte of `text` that YAML cannot take, and why: one that does not belong to a
// well-formed UTF-8 sequence (no overlong forms, no surrogates, nothing above U+10FFFF), or a
// character outside YAML's printable set (control characters other than tab and line breaks,
// DEL, C1 controls other than NEL, U+FFFE and U+FFFF). yaml-cpp checks neither, and its emitter
// wrote such bytes back raw or unquoted, so the resolved YAML no longer loaded (a quoted key
// "\xfe\xff..." came back as a UTF-16 byte-order mark, a NUL as a stray byte; found by fuzz_config).
struct BadText {
  size_t at = std::string::npos;
  std::string why;
};

BadText first_bad_yaml_char(const std::string& text) {
  const auto* b = reinterpret_cast<const unsigned char*>(text.data());
  const size_t n = text.size();
  for (size_t i = 0; i < n;) {
    const unsigned c = b[i];
    size_t len = 0;
    unsigned lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c < 0x80) len = 1;
    else if (c >= 0xC2 && c <= 0xDF) len = 2;
    else if (c == 0xE0) len = 3, lo = 0xA0;
    else if (c == 0xED) len = 3, hi = 0x9F;
    else if (c >= 0xE1 && c <= 0xEF) len = 3;
    else if (c == 0xF0) len = 4, lo = 0x90;
    else if (c >= 0xF1 && c <= 0xF3) len = 4;
    else if (c == 0xF4) len = 4, hi = 0x8F;
    const BadText not_utf8{i, "is not valid UTF-8 (expected UTF-8 text)"};
    if (len == 0 || i + len > n) return not_utf8;
    uint32_t cp = len == 1 ? c : c & (0xFFu >> (len + 1));
    for (size_t k = 1; k < len; ++k) {
      const unsigned lo_k = k == 1 ? lo : 0x80, hi_k = k == 1 ? hi : 0xBF;
      if (b[i + k] < lo_k || b[i + k] > hi_k) return not_utf8;
      cp = cp << 6 | (b[i + k] & 0x3Fu);
    }
    const bool printable = cp == 0x09 || cp == 0x0A || cp == 0x0D || (cp >= 0x20 && cp <= 0x7E) || cp == 0x85 ||
                           (cp >= 0xA0 && cp != 0xFFFE && cp != 0xFFFF);
    if (!printable) {
      char hex[16];
      std::snprintf(hex, sizeof hex, "U+%04X", cp);
      return {i, std::string("is the control character ") + hex + ", which YAML does not allow"};
    }
    i += len;
  }
  return {};
}

Result<YAML::Node> load_yaml(const std::string& text, const std::string& name) {
  if (const BadText bad = first_bad_yaml_char(text); bad.at != std::string::npos) {
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(bad.at), '\n'));
    return error_at(name, line, "byte " + std::to_string(bad.at) + " " + bad.why);
  }
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    ExpandedSize counter;
    parser.HandleNextDocument(counter);
    return YAML::Load(text);
  } catch (const ExpandedSize::Refused& e) {
    return error_at(name, e.line, e.what);
  } catch (const YAML::Exception& e) {
    return error_at(name, e.mark.line + 1, "YAML parse error: " + e.msg);
  }
}

std::string node_to_text(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  if (n.IsNull()) return "";
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

// True when every dot-separated part of `key` is non-empty ("a.b", not "", "a.", ".b", "a..b"):
// to_yaml nests by those parts, and an empty one has no YAML form (found by fuzz_config).
struct UnnamedKeyPart {
  int line;
  std::string key;
};

bool key_parts_are_named(const std::string& key) {
  return !key.empty() && key.front() != '.' && key.back() != '.' && key.find("..") == std::string::npos;
}

void flatten(const YAML::Node& node, const std::string& prefix, const std::string& file,
             std::map<std::string, Config::Entry>* out) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    // Copies, not references: yaml-cpp's iterator -> returns a temporary proxy, so a reference
    // to it->second dangles after the statement (found by ASan).
    const YAML::Node key_node = it->first;
    const YAML::Node v = it->second;
    const std::string name = key_node.as<std::string>();
    const std::string key = prefix.empty() ? name : prefix + "." + name;
    if (prefix.empty() && key == "inherit_from") continue;
    if (!key_parts_are_named(key))
      throw UnnamedKeyPart{key_node.Mark().line + 1, key};
    if (v.IsMap()) {
      flatten(v, key, file, out);
    } else {
      // The key's line: a null value's own mark points past it, at the next token.
      (*out)[key] = {node_to_text(v), file, key_node.Mark().line + 1};
    }
  }
}

Result<Config> load_recursive(const std::string& path, int depth, std::vector<std::string>* chain) {
  if (depth > 16) return error_at(path, "inherit_from nests deeper than 16 files (a cycle?)");
  const std::string canon = fs::weakly_canonical(path).string();
  for (const auto& c : *chain)
    if (c == canon) return error_at(path, "inherit_from cycle");
  chain->push_back(canon);
  auto text = read_file(path);
  if (!text) return text.status();
  auto loaded = load_yaml(*text, path);
  if (!loaded) return loaded.status();
  const YAML::Node root = *loaded;
  if (!root.IsNull() && !root.IsMap()) return error_at(path, 1, "expected a YAML mapping at the top level");
  Config merged;
  if (root["inherit_from"]) {
    std::vector<std::string> parents;
    const YAML::Node p = root["inherit_from"];
    if (p.IsScalar()) {
      parents.push_back(p.Scalar());
    } else if (p.IsSequence()) {
      for (const auto& e : p) {
        if (!e.IsScalar()) return error_at(path, e.Mark().line + 1, "inherit_from must be a path or a list of paths");
        parents.push_back(e.Scalar());
      }
    } else {
      return error_at(path, p.Mark().line + 1, "inherit_from must be a path or a list of paths");
    }
    for (const auto& parent : parents) {
      fs::path pp(parent);
      if (pp.is_relative()) pp = fs::path(path).parent_path() / pp;
      auto pc = load_recursive(pp.string(), depth + 1, chain);
      if (!pc) return Status::Error(pc.status().message() + " (inherited by " + path + ")");
      merged.merge(*pc);
    }
  }
  auto own = Config::parse(*text, path);
  if (!own) return own.status();
  merged.merge(*own);
  chain->pop_back();
  return merged;
}

}  // namespace

Result<Config> Config::parse(const std::string& yaml, const std::string& name) {
  auto loaded = load_yaml(yaml, name);
  if (!loaded) return loaded.status();
  const YAML::Node root = *loaded;
  Config c;
  if (root.IsNull()) return c;
  if (!root.IsMap()) return error_at(name, 1, "expected a YAML mapping at the top level");
  try {
    flatten(root, "", name, &c.entries_);
  } catch (const YAML::Exception& e) {
    // e.g. a key that is itself a sequence or map ("? [a, b]").
    return error_at(name, e.mark.line + 1, "expected plain scalar keys: " + e.msg);
  } catch (const UnnamedKeyPart& k) {
    return error_at(name, k.line, "key '" + k.key + "' has an empty name part (expected names such as a.b)");
  }
  return c;
}

Result<Config> Config::load(const std::string& path) {
  std::vector<std::string> chain;
  return load_recursive(path, 0, &chain);
}

Status Config::set_from_string(const std::string& assignment, const std::string& source) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0 || !key_parts_are_named(assignment.substr(0, eq)))
    return Status::Error(source + ": expected key=value with a key such as a.b, got '" + assignment + "'");
  if (const BadText bad = first_bad_yaml_char(assignment); bad.at != std::string::npos)
    return Status::Error(source + ": byte " + std::to_string(bad.at) + " of the assignment " + bad.why);
  set(assignment.substr(0, eq), assignment.substr(eq + 1), source);
  return Status::Ok();
}

void Config::set(const std::string& key, const std::string& value, const std::string& source) {
  entries_[key] = {value, source, 0};
}

void Config::merge(const Config& other) {
  for (const auto& [k, e] : other.entries_) entries_[k] = e;
}

namespace {
Status bad_value(const std::string& key, const Config::Entry& e, const std::string& expected) {
  return error_at(e.file, e.line, "key '" + key + "': expected " + expected + ", got '" + e.value + "'");
}
}  // namespace

Result<double> Config::get_double(const std::string& key, double def) const {
  known_.insert(key);
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    std::ostringstream s;
    s << def;
    defaults_used_[key] = s.str();
    return def;
  }
  try {
    size_t used = 0;
    const double v = std::stod(it->second.value, &used);
    if (used != it->second.value.size() || !std::isfinite(v)) return bad_value(key, it->second, "a finite number");
    return v;
  } catch (...) {
    return bad_value(key, it->second, "a number");
  }
}

Result<int64_t> Config::get_int(const std::string& key, int64_t def) const {
  known_.insert(key);
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    defaults_used_[key] = std::to_string(def);
    return def;
  }
  try {
    size_t used = 0;
    const long long v = std::stoll(it->second.value, &used);
    if (used != it->second.value.size()) return bad_value(key, it->second, "an integer");
    return static_cast<int64_t>(v);
  } catch (...) {
    return bad_value(key, it->second, "an integer");
  }
}

Result<bool> Config::get_bool(const std::string& key, bool def) const {
  known_.insert(key);
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    defaults_used_[key] = def ? "true" : "false";
    return def;
  }
  const std::string& v = it->second.value;
  if (v == "true" || v == "True" || v == "on" || v == "yes" || v == "1") return true;
  if (v == "false" || v == "False" || v == "off" || v == "no" || v == "0") return false;
  return bad_value(key, it->second, "true or false");
}

Result<std::string> Config::get_string(const std::string& key, const std::string& def) const {
  known_.insert(key);
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    defaults_used_[key] = def;
    return def;
  }
  return it->second.value;
}

Result<std::vector<double>> Config::get_doubles(const std::string& key, const std::vector<double>& def) const {
  known_.insert(key);
  auto it = entries_.find(key);
  if (it == entries_.end()) {
    std::ostringstream s;
    s << "[";
    for (size_t i = 0; i < def.size(); ++i) s << (i ? ", " : "") << def[i];
    s << "]";
    defaults_used_[key] = s.str();
    return def;
  }
  try {
    const YAML::Node n = YAML::Load(it->second.value);
    std::vector<double> out;
    if (n.IsSequence()) {
      for (const auto& e : n) out.push_back(e.as<double>());
    } else if (n.IsScalar()) {
      out.push_back(n.as<double>());
    } else {
      return bad_value(key, it->second, "a list of numbers");
    }
    for (double v : out)
      if (!std::isfinite(v)) return bad_value(key, it->second, "finite numbers");
    return out;
  } catch (...) {
    return bad_value(key, it->second, "a list of numbers");
  }
}

Status Config::check_no_unknown_keys() const {
  for (const auto& [k, e] : entries_)
    if (!known_.count(k)) return error_at(e.file, e.line, "unknown config key '" + k + "'");
  return Status::Ok();
}

std::vector<std::string> Config::keys_with_prefix(const std::string& prefix) const {
  std::vector<std::string> out;
  for (const auto& [k, e] : entries_)
    if (k.compare(0, prefix.size(), prefix) == 0) out.push_back(k);
  return out;
}

namespace {
// True when every map inside `n` has scalar keys: only then can the resolved YAML hold `n` as a
// node and load again (flatten reads scalar keys only). A --set value such as '[0, 1]: x' loads as
// a map with a sequence key and is kept as a string instead (found by fuzz_config).
bool map_keys_are_scalars(const YAML::Node& n);

// The YAML node to_yaml writes for an entry's text: the sequence or map that flow text such as
// node_to_text makes loads to (when every key in it is a scalar), else the text as a string
// scalar (the emitter quotes it where needed), so text such as 'a: b # c' is not re-read as a map.
YAML::Node value_node(const std::string& v) {
  if (!v.empty() && (v.front() == '[' || v.front() == '{')) {
    try {
      const YAML::Node parsed = YAML::Load(v);
      if (((v.front() == '[' && parsed.IsSequence()) || (v.front() == '{' && parsed.IsMap())) && map_keys_are_scalars(parsed))
        return parsed;
    } catch (...) {
    }
  }
  return YAML::Node(v);
}

// A value as to_yaml writes it and the loader reads it back: the flow text of a sequence or map,
// else the text itself.
std::string canonical_value(const std::string& v) {
  const YAML::Node n = value_node(v);
  return n.IsScalar() ? v : node_to_text(n);
}

// True when `entries` hold exactly the keys of `values` and the same values as to_yaml writes them.
bool same_values(const std::map<std::string, Config::Entry>& entries, const std::map<std::string, std::string>& values) {
  if (entries.size() != values.size()) return false;
  for (const auto& [k, v] : values) {
    const auto it = entries.find(k);
    if (it == entries.end() || it->second.value != canonical_value(v)) return false;
  }
  return true;
}

bool map_keys_are_scalars(const YAML::Node& n) {
  if (n.IsSequence()) {
    for (const auto& e : n)
      if (!map_keys_are_scalars(e)) return false;
  } else if (n.IsMap()) {
    for (auto it = n.begin(); it != n.end(); ++it)
      if (!it->first.IsScalar() || !map_keys_are_scalars(it->second)) return false;
  }
  return true;
}
}  // namespace

std::string Config::to_yaml() const {
  // Build a nested YAML node from the dotted keys: explicit values and the defaults used.
  std::map<std::string, std::string> all = defaults_used_;
  for (const auto& [k, e] : entries_) all[k] = e.value;
  YAML::Node root(YAML::NodeType::Map);
  for (const auto& [k, v] : all) {
    std::vector<std::string> parts;
    std::stringstream ss(k);
    std::string part;
    while (std::getline(ss, part, '.')) parts.push_back(part);
    // yaml-cpp nodes are handles; walk with a chain of copies (they refer to the same data).
    std::vector<YAML::Node> chain{root};
    for (size_t i = 0; i + 1 < parts.size(); ++i) {
      YAML::Node child = chain.back()[parts[i]];
      if (!child.IsMap()) child = YAML::Node(YAML::NodeType::Map);
      chain.back()[parts[i]] = child;
      chain.push_back(child);
    }
    chain.back()[parts.back()] = value_node(v);
  }
  // yaml-cpp's plain style does not quote every scalar that needs it (a value 'a:\r' came back
  // as a map; found by fuzz_config): if the plain text does not load back to the same entries,
  // write every string double-quoted, which escapes what it must.
  YAML::Emitter plain;
  plain << root;
  const std::string text = std::string(plain.c_str()) + "\n";
  auto back = Config::parse(text, "resolved");
  if (back.ok() && same_values(back->entries(), all)) return text;
  YAML::Emitter quoted;
  quoted << YAML::DoubleQuoted << root;
  return std::string(quoted.c_str()) + "\n";
}

}  // namespace unislam
