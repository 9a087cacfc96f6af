// The matrix spec: YAML in, checked; canonical YAML out (docs/matrix.md, "The spec").
#include "matrix/spec.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <regex>
#include <set>

#include "core/fileutil.h"
#include "datasets/synth/scene.h"
#include "eval/protocol.h"
#include "reports/ablation_report.h"

namespace unislam::matrix {
namespace fs = std::filesystem;

namespace {

// A spec error at a node: caught once in parse_spec and turned into "FILE:LINE: KEY: what".
struct SpecError {
  int line;
  std::string what;
};

[[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& what) {
  throw SpecError{at.Mark().line >= 0 ? at.Mark().line + 1 : 0, key + ": " + what};
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

// Only `allowed` keys in a map; `key` names the map in the message.
void check_keys(const YAML::Node& map, const std::string& key, const std::vector<std::string>& allowed) {
  if (!map.IsMap()) fail(map, key, "expected a map with the keys " + join(allowed, ", "));
  for (const auto& kv : map) {
    const std::string k = kv.first.as<std::string>();
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
      fail(kv.first, key.empty() ? k : key + "." + k,
           "unknown key (expected one of " + join(allowed, ", ") + ")");
  }
}

std::string scalar(const YAML::Node& n, const std::string& key, const std::string& expected) {
  if (!n.IsScalar()) fail(n, key, "expected " + expected);
  return n.Scalar();
}

long long integer(const YAML::Node& n, const std::string& key, long long lo, long long hi) {
  const std::string expected = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  const std::string s = scalar(n, key, expected);  // scalar() says "expected ..." itself
  long long v = 0;
  int used = 0;
  if (std::sscanf(s.c_str(), "%lld%n", &v, &used) != 1 || used != static_cast<int>(s.size()) || v < lo || v > hi)
    fail(n, key, "expected " + expected + ", got '" + s + "'");
  return v;
}

bool boolean(const YAML::Node& n, const std::string& key) {
  const std::string s = scalar(n, key, "true or false");
  if (s == "true") return true;
  if (s == "false") return false;
  fail(n, key, "expected true or false, got '" + s + "'");
}

std::vector<YAML::Node> sequence(const YAML::Node& n, const std::string& key, const std::string& of) {
  if (!n.IsSequence() || n.size() == 0) fail(n, key, "expected a non-empty list of " + of);
  std::vector<YAML::Node> out;
  for (const auto& e : n) out.push_back(e);
  return out;
}

std::string item(const std::string& key, size_t i) { return key + "[" + std::to_string(i) + "]"; }

// Names become folder names and table rows: letters, digits and . _ + - only.
void check_name(const YAML::Node& at, const std::string& key, const std::string& name) {
  static const std::regex ok("[A-Za-z0-9_.+-]+");
  if (!std::regex_match(name, ok) || name == "." || name == "..")
    fail(at, key, "expected a name of letters, digits and . _ + - (it names folders), got '" + name + "'");
}

std::string absolute_path(const std::string& p, const std::string& base_dir) {
  fs::path path(p);
  if (path.is_relative()) path = fs::path(base_dir) / path;
  return fs::absolute(path).lexically_normal().string();
}

// An override's value as `--set` text: a scalar as written, a list or map in YAML flow form.
std::string value_text(const YAML::Node& v, const std::string& key) {
  if (v.IsScalar()) return v.Scalar();
  if (v.IsNull()) fail(v, key, "expected a value");
  YAML::Emitter e;
  e << YAML::Flow << v;
  return e.c_str();
}

Overrides overrides(const YAML::Node& map, const std::string& key) {
  Overrides out;
  if (map.IsNull()) return out;
  if (!map.IsMap()) fail(map, key, "expected a map of config keys to values ({} for none)");
  static const std::regex key_re("[A-Za-z0-9_]+(\\.[A-Za-z0-9_]+)*");
  for (const auto& kv : map) {
    const std::string k = kv.first.as<std::string>();
    if (!std::regex_match(k, key_re)) fail(kv.first, key + "." + k, "expected a config key such as tracking.iterations");
    out.emplace_back(k, value_text(kv.second, key + "." + k));
  }
  return out;
}

SynthRecipe synth_recipe(const YAML::Node& n, const std::string& key) {
  check_keys(n, key, {"scene", "variant", "size", "frames", "seed"});
  SynthRecipe r;
  if (n["scene"]) {
    r.scene = scalar(n["scene"], key + ".scene", "a scene name");
    const auto names = synth::scene_names();
    if (std::find(names.begin(), names.end(), r.scene) == names.end())
      fail(n["scene"], key + ".scene", "expected one of " + join(names, ", ") + ", got '" + r.scene + "'");
  }
  if (n["variant"]) {
    r.variant = scalar(n["variant"], key + ".variant", "clean, degraded or sensor");
    if (r.variant != "clean" && r.variant != "degraded" && r.variant != "sensor")
      fail(n["variant"], key + ".variant", "expected clean, degraded or sensor, got '" + r.variant + "'");
  }
  if (n["size"]) {
    const std::string s = scalar(n["size"], key + ".size", "WxH");
    int used = 0;
    if (std::sscanf(s.c_str(), "%dx%d%n", &r.width, &r.height, &used) != 2 || used != static_cast<int>(s.size()) ||
        r.width < 32 || r.height < 32)
      fail(n["size"], key + ".size", "expected WxH with both >= 32, e.g. 640x480, got '" + s + "'");
  }
  if (n["frames"]) r.frames = static_cast<int>(integer(n["frames"], key + ".frames", 2, 1000000));
  if (n["seed"]) r.seed = static_cast<uint64_t>(integer(n["seed"], key + ".seed", 0, 1LL << 62));
  return r;
}

MatrixDataset dataset(const YAML::Node& n, const std::string& key, const std::string& base_dir) {
  MatrixDataset d;
  if (n.IsScalar()) {
    d.path = absolute_path(n.Scalar(), base_dir);
    d.name = fs::path(d.path).filename().string();
    return d;
  }
  check_keys(n, key, {"path", "synth", "name"});
  if (n["path"].IsDefined() == n["synth"].IsDefined())
    fail(n, key, "expected either path: (a dataset folder) or synth: (a recipe), not both or neither");
  if (n["path"]) {
    d.path = absolute_path(scalar(n["path"], key + ".path", "a dataset folder"), base_dir);
    d.name = fs::path(d.path).filename().string();
  } else {
    d.synth = synth_recipe(n["synth"], key + ".synth");
    d.name = d.synth->scene;
  }
  if (n["name"]) d.name = scalar(n["name"], key + ".name", "a name");
  check_name(n["name"] ? n["name"] : n, key + ".name", d.name);
  return d;
}

MatrixEvaluation evaluation(const YAML::Node& n, const std::string& key) {
  const std::vector<std::string> kinds = {"traj", "mesh", "depth-l1", "render"};
  std::string kind;
  YAML::Node params;
  if (n.IsScalar()) {
    kind = n.Scalar();
  } else if (n.IsMap() && n.size() == 1) {
    kind = n.begin()->first.as<std::string>();
    params = n.begin()->second;
  } else {
    fail(n, key, "expected one of " + join(kinds, ", ") + ", or a map such as {mesh: {protocol: co-slam}}");
  }
  MatrixEvaluation e;
  if (kind == "traj") {
    e.kind = eval::MetricKind::kTraj;
  } else if (kind == "mesh") {
    e.kind = eval::MetricKind::kMesh;
  } else if (kind == "depth-l1") {
    e.kind = eval::MetricKind::kDepthL1;
  } else if (kind == "render") {
    e.kind = eval::MetricKind::kRender;
  } else {
    fail(n, key, "expected one of " + join(kinds, ", ") + ", got '" + kind + "'");
  }
  const std::string at = key + "." + kind;
  std::vector<std::string> allowed;
  if (e.kind == eval::MetricKind::kMesh) allowed = {"protocol"};
  if (e.kind == eval::MetricKind::kDepthL1) allowed = {"protocol", "views", "unseen"};
  if (e.kind == eval::MetricKind::kRender) allowed = {"every"};
  // mesh: the default of `unislam eval mesh`; depth-l1: that of the mesh evaluation it reads.
  if (e.kind == eval::MetricKind::kMesh) e.protocol = "nice-slam";
  if (params && !params.IsNull() && !(params.IsMap() && params.size() == 0)) {
    if (allowed.empty()) fail(params, at, "takes no parameters");
    check_keys(params, at, allowed);
    if (params["protocol"]) {
      e.protocol = scalar(params["protocol"], at + ".protocol", "a protocol name");
      const auto names = eval::protocol_names();
      if (std::find(names.begin(), names.end(), e.protocol) == names.end())
        fail(params["protocol"], at + ".protocol", "expected one of " + join(names, ", ") + ", got '" + e.protocol + "'");
    }
    if (params["views"]) e.views = static_cast<int>(integer(params["views"], at + ".views", 1, 100000));
    if (params["unseen"]) e.unseen = boolean(params["unseen"], at + ".unseen");
    if (params["every"]) e.every = static_cast<int>(integer(params["every"], at + ".every", 1, 100000));
  }
  return e;
}

MatrixAblation ablation(const YAML::Node& n, const std::string& at) {
  check_keys(n, at, {"name", "caption", "rows", "paper"});
  MatrixAblation a;
  if (!n["name"]) fail(n, at + ".name", "missing (expected the table's name, e.g. reweighting)");
  a.name = scalar(n["name"], at + ".name", "a name");
  check_name(n["name"], at + ".name", a.name);
  if (n["caption"]) a.caption = scalar(n["caption"], at + ".caption", "the table's caption");
  if (a.caption.empty()) a.caption = a.name;
  if (!n["rows"] || !n["rows"].IsMap() || n["rows"].size() == 0)
    fail(n["rows"] ? n["rows"] : n, at + ".rows", "expected a map of variant names to row texts");
  for (const auto& kv : n["rows"]) {
    const std::string v = kv.first.as<std::string>();
    a.rows.emplace_back(v, scalar(kv.second, at + ".rows." + v, "the row's text"));
  }
  if (n["paper"]) {
    const std::vector<std::string> names = paper_ablation_names();
    const std::string expected = join(names, ", ");
    a.paper = scalar(n["paper"], at + ".paper", expected);
    if (std::find(names.begin(), names.end(), a.paper) == names.end())
      fail(n["paper"], at + ".paper", "expected one of " + expected + ", got '" + a.paper + "'");
  }
  return a;
}

MatrixReport report(const YAML::Node& n) {
  check_keys(n, "report", {"formats", "reference", "pareto", "ablations"});
  MatrixReport r;
  if (n["formats"]) {
    r.formats.clear();
    const auto list = sequence(n["formats"], "report.formats", "md, tex, csv, json, html");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string f = scalar(list[i], item("report.formats", i), "a format");
      if (f != "md" && f != "tex" && f != "csv" && f != "json" && f != "html")
        fail(list[i], item("report.formats", i), "expected md, tex, csv, json or html, got '" + f + "'");
      r.formats.push_back(f);
    }
  }
  if (n["reference"]) {
    r.reference = scalar(n["reference"], "report.reference", "replica");
    if (r.reference != "replica") fail(n["reference"], "report.reference", "expected replica, got '" + r.reference + "'");
  }
  if (n["pareto"]) r.pareto = boolean(n["pareto"], "report.pareto");
  if (n["ablations"]) {
    const auto list = sequence(n["ablations"], "report.ablations", "tables ({name, caption, rows, paper})");
    for (size_t i = 0; i < list.size(); ++i) {
      r.ablations.push_back(ablation(list[i], item("report.ablations", i)));
      for (size_t k = 0; k + 1 < r.ablations.size(); ++k)
        if (r.ablations[k].name == r.ablations.back().name)
          fail(list[i], item("report.ablations", i), "the name '" + r.ablations.back().name + "' is listed twice");
    }
  }
  return r;
}

const std::vector<std::string> kTopKeys = {"datasets", "presets", "configs",     "seeds",   "variants",
                                           "set",      "evaluations", "threads", "resume", "report"};

MatrixSpec parse_tree(const YAML::Node& root, const std::string& base_dir) {
  if (!root.IsMap()) fail(root, "(top level)", "expected a map with the keys " + join(kTopKeys, ", "));
  check_keys(root, "", kTopKeys);
  MatrixSpec s;
  if (!root["datasets"]) fail(root, "datasets", "missing (expected a list of dataset folders or synth: recipes)");
  const auto ds = sequence(root["datasets"], "datasets", "dataset folders or synth: recipes");
  std::map<std::string, size_t> names;
  for (size_t i = 0; i < ds.size(); ++i) {
    s.datasets.push_back(dataset(ds[i], item("datasets", i), base_dir));
    const auto [it, fresh] = names.emplace(s.datasets.back().name, i);
    if (!fresh)
      fail(ds[i], item("datasets", i),
           "the name '" + it->first + "' is taken by " + item("datasets", it->second) +
               " (expected unique names: give one a name:)");
  }
  std::set<std::string> run_names;
  auto add_run = [&](const YAML::Node& at, const std::string& key, MatrixRunConfig r) {
    check_name(at, key, r.name);
    if (!run_names.insert(r.name).second)
      fail(at, key, "'" + r.name + "' is listed twice (expected unique presets and config file names)");
    s.runs.push_back(std::move(r));
  };
  if (root["presets"]) {
    const auto ps = sequence(root["presets"], "presets", "preset names (paper, fast)");
    for (size_t i = 0; i < ps.size(); ++i) {
      MatrixRunConfig r;
      r.preset = r.name = scalar(ps[i], item("presets", i), "a preset name");
      add_run(ps[i], item("presets", i), r);
    }
  }
  if (root["configs"]) {
    const auto cs = sequence(root["configs"], "configs", "config files");
    for (size_t i = 0; i < cs.size(); ++i) {
      MatrixRunConfig r;
      r.config = absolute_path(scalar(cs[i], item("configs", i), "a config file"), base_dir);
      r.name = fs::path(r.config).stem().string();
      add_run(cs[i], item("configs", i), r);
    }
  }
  if (s.runs.empty()) fail(root, "presets", "missing (expected presets: [fast] or configs: [file.yaml])");
  if (!root["seeds"]) fail(root, "seeds", "missing (expected a list of seeds, e.g. [0, 1])");
  const auto seeds = sequence(root["seeds"], "seeds", "seeds");
  for (size_t i = 0; i < seeds.size(); ++i) {
    const int64_t seed = integer(seeds[i], item("seeds", i), 0, 1LL << 62);
    if (std::find(s.seeds.begin(), s.seeds.end(), seed) != s.seeds.end())
      fail(seeds[i], item("seeds", i), "seed " + std::to_string(seed) + " is listed twice");
    s.seeds.push_back(seed);
  }
  if (root["variants"]) {
    const YAML::Node v = root["variants"];
    if (!v.IsMap() || v.size() == 0) fail(v, "variants", "expected a map of names to --set overrides ({} = none)");
    for (const auto& kv : v) {
      const std::string name = kv.first.as<std::string>();
      check_name(kv.first, "variants." + name, name);
      s.variants.push_back({name, overrides(kv.second, "variants." + name)});
    }
  } else {
    s.variants.push_back({"base", {}});
  }
  if (root["set"]) s.sets = overrides(root["set"], "set");
  if (!root["evaluations"]) fail(root, "evaluations", "missing (expected a list of traj, mesh, depth-l1, render)");
  const auto evs = sequence(root["evaluations"], "evaluations", "traj, mesh, depth-l1, render");
  for (size_t i = 0; i < evs.size(); ++i) {
    const MatrixEvaluation e = evaluation(evs[i], item("evaluations", i));
    for (const auto& f : s.evaluations)
      if (f.kind == e.kind)
        fail(evs[i], item("evaluations", i), std::string(eval::metric_eval_name(e.kind)) + " is listed twice");
    if (e.kind == eval::MetricKind::kDepthL1 &&
        std::none_of(s.evaluations.begin(), s.evaluations.end(),
                     [](const MatrixEvaluation& f) { return f.kind == eval::MetricKind::kMesh; }))
      fail(evs[i], item("evaluations", i),
           "depth-l1 renders the culled meshes of the mesh evaluation: expected mesh before it in the list");
    s.evaluations.push_back(e);
    if (e.kind == eval::MetricKind::kDepthL1 && e.protocol.empty())
      for (const auto& f : s.evaluations)
        if (f.kind == eval::MetricKind::kMesh) s.evaluations.back().protocol = f.protocol;
  }
  if (root["threads"]) s.threads = static_cast<int>(integer(root["threads"], "threads", 0, 4096));
  if (root["resume"]) s.resume = boolean(root["resume"], "resume");
  if (root["report"]) {
    s.report = report(root["report"]);
    // Every row of an ablation table is a variant of this spec.
    const YAML::Node list = root["report"]["ablations"];
    for (size_t i = 0; i < s.report.ablations.size(); ++i)
      for (const auto& [v, text] : s.report.ablations[i].rows)
        if (std::none_of(s.variants.begin(), s.variants.end(), [&](const MatrixVariant& x) { return x.name == v; }))
          fail(list[i]["rows"][v], item("report.ablations", i) + ".rows." + v,
               "no such variant (expected one of the spec's variants)");
  }
  return s;
}

}  // namespace

std::string override_text(const std::pair<std::string, std::string>& kv) { return kv.first + "=" + kv.second; }

Result<MatrixSpec> parse_spec(const std::string& yaml_text, const std::string& file, const std::string& base_dir) {
  try {
    const YAML::Node root = YAML::Load(yaml_text);
    return parse_tree(root, base_dir);
  } catch (const SpecError& e) {
    return error_at(file, e.line, e.what);
  } catch (const YAML::Exception& e) {
    return error_at(file, e.mark.line >= 0 ? e.mark.line + 1 : 0, "not valid YAML: " + e.msg);
  }
}

Result<MatrixSpec> load_spec(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.status();
  return parse_spec(*text, path, fs::current_path().string());
}

namespace {
// After variants.only: the report's ablation tables keep the rows of the kept variants, and a
// table left without rows goes (so a partial matrix keeps its tables of what it runs).
void prune_ablation_rows(YAML::Node& root) {
  YAML::Node report = root["report"];
  if (!report || !report.IsMap() || !report["ablations"] || !report["ablations"].IsSequence()) return;
  const YAML::Node variants = root["variants"];
  YAML::Node kept_tables(YAML::NodeType::Sequence);
  for (const auto& table : report["ablations"]) {
    if (!table.IsMap() || !table["rows"] || !table["rows"].IsMap()) {
      kept_tables.push_back(table);  // malformed: parse_spec names it
      continue;
    }
    YAML::Node rows(YAML::NodeType::Map);
    for (const auto& kv : table["rows"])
      if (variants[kv.first.as<std::string>()]) rows[kv.first] = kv.second;
    if (rows.size() == 0) continue;
    YAML::Node t = YAML::Clone(table);
    t["rows"] = rows;
    kept_tables.push_back(t);
  }
  if (kept_tables.size() == 0)
    report.remove("ablations");
  else
    report["ablations"] = kept_tables;
}
}  // namespace

Result<std::string> apply_spec_overrides(const std::string& yaml_text, const std::string& file,
                                         const std::vector<std::string>& assignments) {
  if (assignments.empty()) return yaml_text;
  try {
    YAML::Node root = YAML::Load(yaml_text);
    if (!root.IsMap()) return error_at(file, "expected a map at the top level");
    for (const auto& a : assignments) {
      const size_t eq = a.find('=');
      if (eq == std::string::npos || eq == 0)
        return Status::Error("--set '" + a + "': expected KEY=VALUE, e.g. seeds=[0] or synth.size=64x48");
      const std::string key = a.substr(0, eq);
      const YAML::Node value = YAML::Load(a.substr(eq + 1));
      if (key.rfind("synth.", 0) == 0) {
        const std::string sub = key.substr(6);
        bool any = false;
        if (root["datasets"] && root["datasets"].IsSequence())
          for (auto d : root["datasets"])
            if (d.IsMap() && d["synth"] && d["synth"].IsMap()) {
              d["synth"][sub] = value;
              any = true;
            }
        if (!any) return Status::Error("--set " + a + ": " + file + " has no synth: recipe in datasets");
      } else if (key == "variants.only") {
        if (!value.IsSequence() || value.size() == 0)
          return Status::Error("--set " + a + ": expected a list of variant names, e.g. variants.only=[full]");
        YAML::Node kept(YAML::NodeType::Map);
        const YAML::Node all = root["variants"];
        for (const auto& n : value) {
          const std::string name = n.as<std::string>();
          if (!all || !all.IsMap() || !all[name])
            return Status::Error("--set " + a + ": " + file + " has no variant '" + name + "'");
          kept[name] = all[name];
        }
        root["variants"] = kept;
        prune_ablation_rows(root);
      } else if (std::find(kTopKeys.begin(), kTopKeys.end(), key) != kTopKeys.end()) {
        root[key] = value;
      } else {
        return Status::Error("--set " + a + ": unknown key '" + key + "' (expected one of " + join(kTopKeys, ", ") +
                             ", synth.KEY or variants.only)");
      }
    }
    YAML::Emitter e;
    e << root;
    return std::string(e.c_str()) + "\n";
  } catch (const YAML::Exception& e) {
    return Status::Error("--set: not valid YAML: " + e.msg);
  }
}

std::string resolved_spec_yaml(const MatrixSpec& s) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "datasets" << YAML::Value << YAML::BeginSeq;
  for (const auto& d : s.datasets) {
    e << YAML::BeginMap << YAML::Key << "name" << YAML::Value << d.name;
    if (d.synth) {
      const SynthRecipe& r = *d.synth;
      e << YAML::Key << "synth" << YAML::Value << YAML::Flow << YAML::BeginMap;
      e << YAML::Key << "scene" << YAML::Value << r.scene << YAML::Key << "variant" << YAML::Value << r.variant;
      e << YAML::Key << "size" << YAML::Value << std::to_string(r.width) + "x" + std::to_string(r.height);
      e << YAML::Key << "frames" << YAML::Value << r.frames << YAML::Key << "seed" << YAML::Value << r.seed;
      e << YAML::EndMap;
    } else {
      e << YAML::Key << "path" << YAML::Value << d.path;
    }
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  std::vector<std::string> presets, configs;
  for (const auto& r : s.runs) (r.config.empty() ? presets : configs).push_back(r.config.empty() ? r.preset : r.config);
  if (!presets.empty()) e << YAML::Key << "presets" << YAML::Value << YAML::Flow << presets;
  if (!configs.empty()) e << YAML::Key << "configs" << YAML::Value << configs;
  e << YAML::Key << "seeds" << YAML::Value << YAML::Flow << s.seeds;
  auto emit_overrides = [&](const Overrides& o) {
    e << YAML::Flow << YAML::BeginMap;
    for (const auto& [k, v] : o) e << YAML::Key << k << YAML::Value << v;
    e << YAML::EndMap;
  };
  e << YAML::Key << "variants" << YAML::Value << YAML::BeginMap;
  for (const auto& v : s.variants) {
    e << YAML::Key << v.name << YAML::Value;
    emit_overrides(v.sets);
  }
  e << YAML::EndMap;
  e << YAML::Key << "set" << YAML::Value;
  emit_overrides(s.sets);
  e << YAML::Key << "evaluations" << YAML::Value << YAML::BeginSeq;
  for (const auto& ev : s.evaluations) {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << eval::metric_eval_name(ev.kind) << YAML::Value << YAML::BeginMap;
    if (!ev.protocol.empty()) e << YAML::Key << "protocol" << YAML::Value << ev.protocol;
    if (ev.kind == eval::MetricKind::kDepthL1 && ev.views > 0) e << YAML::Key << "views" << YAML::Value << ev.views;
    // Only when off: the resolved form of specs written before the key stays the same.
    if (ev.kind == eval::MetricKind::kDepthL1 && !ev.unseen) e << YAML::Key << "unseen" << YAML::Value << false;
    if (ev.kind == eval::MetricKind::kRender) e << YAML::Key << "every" << YAML::Value << ev.every;
    e << YAML::EndMap << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::Key << "threads" << YAML::Value << s.threads;
  e << YAML::Key << "resume" << YAML::Value << (s.resume ? "true" : "false");
  e << YAML::Key << "report" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "formats" << YAML::Value << YAML::Flow << s.report.formats;
  if (!s.report.reference.empty()) e << YAML::Key << "reference" << YAML::Value << s.report.reference;
  e << YAML::Key << "pareto" << YAML::Value << (s.report.pareto ? "true" : "false");
  if (!s.report.ablations.empty()) {
    e << YAML::Key << "ablations" << YAML::Value << YAML::BeginSeq;
    for (const auto& a : s.report.ablations) {
      e << YAML::BeginMap << YAML::Key << "name" << YAML::Value << a.name;
      e << YAML::Key << "caption" << YAML::Value << YAML::DoubleQuoted << a.caption;
      if (!a.paper.empty()) e << YAML::Key << "paper" << YAML::Value << a.paper;
      e << YAML::Key << "rows" << YAML::Value << YAML::BeginMap;
      for (const auto& [v, text] : a.rows) e << YAML::Key << v << YAML::Value << YAML::DoubleQuoted << text;
      e << YAML::EndMap << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

std::string cells_spec_yaml(const MatrixSpec& spec) {
  MatrixSpec s = spec;
  s.report = MatrixReport{};
  return resolved_spec_yaml(s);
}

}  // namespace unislam::matrix
