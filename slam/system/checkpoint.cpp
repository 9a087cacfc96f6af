// The checkpoint protocol (see checkpoint.h).
#include "slam/system/checkpoint.h"

#include <charconv>
#include <filesystem>

#include "core/fileutil.h"
#include "slam/system/json_reader.h"

namespace unislam::detail {
namespace fs = std::filesystem;
using namespace json_reader;  // NOLINT: the reader's vocabulary throughout this file

namespace {

json pose_json(const SE3d& p) {
  json a = json::array();
  const Mat4d m = p.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(m(r, c));
  return a;
}

SE3d read_pose(const json& a, const std::string& path) {
  as_array(a, path);
  if (a.size() != 16) fail(path, "expected 16 numbers (a row-major 4x4 matrix)");
  Mat4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = as_double(a[r * 4 + c], element(path, r * 4 + c));
  return SE3d(m);
}

// The 64-bit words are strings: JSON readers elsewhere may hold numbers as doubles.
json rng_json(const Rng::State& rs) {
  json j;
  j["s"] = json::array();
  for (int k = 0; k < 4; ++k) j["s"].push_back(std::to_string(rs.s[k]));
  j["has_spare"] = rs.has_spare;
  j["spare"] = rs.spare;
  return j;
}

void read_rng_words(const json& words, const std::string& path, Rng::State* rs) {
  as_array(words, path);
  if (words.size() != 4) fail(path, "expected 4 words");
  for (int k = 0; k < 4; ++k) {
    const std::string p = element(path, k);
    const std::string w = as_string(words[k], p);
    const auto [end, ec] = std::from_chars(w.data(), w.data() + w.size(), rs->s[k]);
    if (ec != std::errc() || end != w.data() + w.size() || w.empty()) fail(p, "expected a 64-bit unsigned integer");
  }
}

Rng::State read_rng(const json& j, const std::string& path) {
  ObjectReader r(j, path);
  Rng::State rs{};
  read_rng_words(r.at("s"), r.path("s"), &rs);
  rs.has_spare = r.boolean("has_spare");
  rs.spare = r.num("spare");
  r.done();
  return rs;
}

// state.json's text: `state` with the keyframes file's checksum, then its own over that text.
std::string state_text(json state, const std::string& keyframes_bytes) {
  state["keyframes_sha256"] = sha256_hex(keyframes_bytes);
  state["state_sha256"] = sha256_hex(state.dump(1) + "\n");
  return state.dump(1) + "\n";
}

// Whether state.json's text is what its state_sha256 says: the text without that key, as
// state_text wrote it (nlohmann's dump of a parsed dump is the same text).
bool state_text_intact(const json& parsed) {
  const json* sum = parsed.contains("state_sha256") ? &parsed.at("state_sha256") : nullptr;
  if (!sum || !sum->is_string()) return false;
  json rest = parsed;
  rest.erase("state_sha256");
  return sha256_hex(rest.dump(1) + "\n") == sum->get<std::string>();
}

}  // namespace

bool has_checkpoint(const std::string& dir) { return fs::exists(dir + "/state.json"); }

CheckpointSnapshot snapshot_checkpoint(const Checkpoint& c, const field::SceneField<float>& field,
                                       const field::FieldOptimizer<float>* optimizer, const KeyframeDatabase& kfs) {
  CheckpointSnapshot snap;
  snap.next_frame = c.next_frame;
  char tag[32];
  std::snprintf(tag, sizeof(tag), "%06zu", c.next_frame);
  snap.field_file = std::string("field_") + tag + ".bin";
  snap.keyframes_file = std::string("keyframes_") + tag + ".bin";
  snap.field_payload = field::field_state_payload(field, optimizer);
  snap.keyframes = kfs.serialize();
  json j;
  j["version"] = kCheckpointVersion;
  j["next_frame"] = c.next_frame;
  j["bounds"] = c.bounds;
  j["rng"] = rng_json(c.rng);
  if (c.rng_mapper) j["rng_mapper"] = rng_json(*c.rng_mapper);
  j["last_uncertainty"] = c.last_uncertainty;
  j["last_local_ba_frame"] = c.schedule.last_local_ba_frame;
  j["last_llco_frame"] = c.schedule.last_llco_frame;
  j["poses"] = json::array();
  for (const SE3d& p : c.poses) j["poses"].push_back(pose_json(p));
  j["frames"] = to_json(c.frames);
  j["totals"] = to_json(c.totals);
  j["field_file"] = snap.field_file;
  j["keyframes_file"] = snap.keyframes_file;
  j["fingerprint"] = c.fingerprint;
  snap.state = std::make_shared<json>(std::move(j));
  return snap;
}

Status write_checkpoint_snapshot(const std::string& dir, const CheckpointSnapshot& snap) {
  Status st = ensure_dir_durable(dir);
  if (!st) return st;
  // Each data file is written atomically and durably (write_file_atomic), before the manifest.
  if (!(st = field::write_field_state_payload(dir + "/" + snap.field_file, snap.field_payload, sizeof(float))))
    return st;
  if (!(st = write_file_atomic(dir + "/" + snap.keyframes_file, snap.keyframes))) return st;
  // The manifest is the commit point: written last, atomically; older files removed after.
  if (!(st = write_file_atomic(dir + "/state.json", state_text(*snap.state, snap.keyframes)))) return st;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if ((name.rfind("field_", 0) == 0 || name.rfind("keyframes_", 0) == 0) && name != snap.field_file &&
        name != snap.keyframes_file)
      fs::remove(e.path());
  }
  return Status::Ok();
}

Status write_checkpoint(const std::string& dir, const Checkpoint& c, const field::SceneField<float>& field,
                        const field::FieldOptimizer<float>* optimizer, const KeyframeDatabase& kfs) {
  return write_checkpoint_snapshot(dir, snapshot_checkpoint(c, field, optimizer, kfs));
}

Result<Checkpoint> read_checkpoint(const std::string& dir, bool strategy_has_global_ba) {
  const std::string path = dir + "/state.json";
  auto text = read_file(path);
  if (!text) return text.status();
  auto parsed = parse_json(path, *text);
  if (!parsed) return parsed.status();
  Checkpoint c;
  const Status s = decode([&] {
    ObjectReader r(*parsed, "");
    c.version = r.int32("version");
    if (c.version < 1 || c.version > kCheckpointVersion)
      fail("version", "version " + std::to_string(c.version) + " (this unislam reads versions 1 to " +
                          std::to_string(kCheckpointVersion) + ")");
    c.next_frame = r.uint("next_frame");
    const json& b = as_array(r.at("bounds"), "bounds");
    for (size_t k = 0; k < b.size(); ++k) c.bounds.push_back(as_double(b[k], element("bounds", k)));
    if (c.version == 1) {
      read_rng_words(r.at("rng"), "rng", &c.rng);
      c.rng.has_spare = r.boolean("rng_has_spare");
      c.rng.spare = r.num("rng_spare");
    } else {
      c.rng = read_rng(r.at("rng"), "rng");
    }
    if (const json* m = r.find("rng_mapper")) c.rng_mapper = read_rng(*m, "rng_mapper");
    c.last_uncertainty = r.num_or("last_uncertainty", 0.0);
    c.schedule.last_local_ba_frame = r.int64_or("last_local_ba_frame", -1);
    c.schedule.last_llco_frame = r.int64_or("last_llco_frame", -1);
    const json& poses = as_array(r.at("poses"), "poses");
    for (size_t k = 0; k < poses.size(); ++k) c.poses.push_back(read_pose(poses[k], element("poses", k)));
    check(from_json(r.at("frames"), &c.frames));
    check(from_json(r.at("totals"), &c.totals));
    c.field_file = r.str("field_file");
    c.keyframes_file = r.str("keyframes_file");
    if (c.version >= 4) {
      const json& f = r.at("fingerprint");
      if (!f.is_object()) fail("fingerprint", "expected an object of key: value");
      for (const auto& [k, v] : f.items()) c.fingerprint[k] = as_string(v, join("fingerprint", k));
    }
    if (c.version >= 5) {
      c.keyframes_sha256 = r.str("keyframes_sha256");
      (void)r.str("state_sha256");  // checked below, over the whole text
    }
    r.done();
  });
  if (!s) return error_at(path, "unreadable checkpoint: " + s.message());
  if (c.version >= 5 && !state_text_intact(*parsed))
    return error_at(path, "checksum mismatch: the file was changed or damaged after it was written (state_sha256)");
  if (c.version < 3 && !strategy_has_global_ba) c.totals.global_ba = 0;  // periodic mappings, none global
  return c;
}

Status read_checkpoint_data(const std::string& dir, const Checkpoint& c, field::SceneField<float>* field,
                            field::FieldOptimizer<float>* optimizer, KeyframeDatabase* kfs) {
  Status s = field::load_field_state(dir + "/" + c.field_file, field, optimizer);
  if (!s) return s;
  const std::string kpath = dir + "/" + c.keyframes_file;
  auto kdata = read_file(kpath);
  if (!kdata) return kdata.status();
  if (!c.keyframes_sha256.empty() && sha256_hex(*kdata) != c.keyframes_sha256)
    return error_at(kpath, "checksum mismatch: the file was changed or damaged after it was written (state.json's "
                           "keyframes_sha256)");
  return kfs->deserialize(*kdata, kpath);
}

}  // namespace unislam::detail
