// Run directory rules and the run fingerprint (see run_dir.h).
#include "slam/system/run_dir.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "core/fileutil.h"
#include "core/log.h"
#include "core/output_dir.h"
#include "slam/system/checkpoint.h"

namespace unislam {
namespace fs = std::filesystem;

const std::vector<std::string>& fingerprint_excluded_keys() {
  static const std::vector<std::string> keys = {"system.threads", "system.checkpoint_every", "system.max_frames"};
  return keys;
}

namespace {

std::string number_text(double x) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}

// The frame's files as bytes (colour, then depth); a source without files: the decoded pixels.
std::string frame_digest(const FrameSource& source, size_t i) {
  auto f = source.frame(i);
  if (!f) return "unreadable: " + f.status().message();
  if (!f->color_path.empty() && !f->depth_path.empty()) {
    auto c = sha256_file(f->color_path);
    auto d = sha256_file(f->depth_path);
    if (!c) return "unreadable: " + c.status().message();
    if (!d) return "unreadable: " + d.status().message();
    return sha256_hex(*c + " " + *d);
  }
  std::string bytes = std::to_string(f->color.width) + "x" + std::to_string(f->color.height) + ";";
  bytes.append(reinterpret_cast<const char*>(f->color.data.data()), f->color.data.size() * sizeof(float));
  bytes.append(reinterpret_cast<const char*>(f->depth_m.data.data()), f->depth_m.data.size() * sizeof(float));
  return sha256_hex(bytes);
}

std::string absolute_path(const std::string& p) {
  std::error_code ec;
  fs::path a = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? p : a.string();
}

}  // namespace

RunFingerprint run_fingerprint(const SlamOptions& opt, const FrameSource& source) {
  RunFingerprint f;
  const auto& excluded = fingerprint_excluded_keys();
  for (const auto& [k, v] : option_values(opt))
    if (std::find(excluded.begin(), excluded.end(), k) == excluded.end()) f[k] = v;
  f["unislam.version"] = UNISLAM_VERSION;
  f["data.path"] = absolute_path(source.summary().root);
  f["data.type"] = source.type_name();
  f["data.frames"] = std::to_string(source.size());
  const PinholeCamera& c = source.camera();
  f["data.camera"] = std::to_string(c.width) + "x" + std::to_string(c.height) + " fx " + number_text(c.fx) + " fy " +
                     number_text(c.fy) + " cx " + number_text(c.cx) + " cy " + number_text(c.cy);
  if (source.size() > 0) {
    f["data.first_frame"] = frame_digest(source, 0);
    f["data.last_frame"] = frame_digest(source, source.size() - 1);
  }
  return f;
}

std::vector<std::string> fingerprint_differences(const RunFingerprint& checkpoint, const RunFingerprint& now) {
  std::vector<std::string> out;
  auto value = [](const RunFingerprint& f, const std::string& k) {
    auto it = f.find(k);
    return it == f.end() ? std::string("(absent)") : it->second;
  };
  RunFingerprint keys = checkpoint;
  keys.insert(now.begin(), now.end());
  for (const auto& kv : keys) {
    const std::string a = value(checkpoint, kv.first), b = value(now, kv.first);
    if (a != b) out.push_back(kv.first + ": checkpoint " + a + ", now " + b);
  }
  return out;
}

namespace detail {
namespace {

// The files a finished run writes, which a resumed run writes again.
constexpr const char* kFinalOutputs[] = {"traj.txt", "traj_kitti.txt", "traj_tum.txt", "mesh.ply", "stats.json"};

}  // namespace

Result<bool> prepare_run_dir(const std::string& dir, bool resume, bool overwrite, std::string* notice) {
  notice->clear();
  if (resume && overwrite) return Status::Error("--resume and --overwrite exclude each other");
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    return error_at(dir, "the run directory is a file, expected a folder");
  if (!fs::exists(dir, ec) || fs::is_empty(dir, ec)) {
    Status s = ensure_dir(dir);
    if (!s) return s;
    if (resume) *notice = dir + " holds no checkpoint to resume: starting from the first frame";
    return false;
  }
  // The generic rule (core/output_dir.h): a run's own output is marked by these entries.
  auto state = output_dir_state(dir, {"config.resolved.yaml", "checkpoint"});
  if (!state) return state.status();
  const bool has_ckpt = has_checkpoint(dir + "/checkpoint");
  if (*state != OutputDirState::kOwn && !has_ckpt)
    return error_at(dir, "the folder is not empty and holds no unislam run (no config.resolved.yaml or "
                         "checkpoint/ in it): choose an empty or new --out");
  if (resume && has_ckpt) return true;  // cleaned once the checkpoint is known to match
  if (resume || overwrite) {
    *notice = resume ? dir + " holds no checkpoint to resume: starting from the first frame (its files are removed)"
                     : "clearing " + dir + " (--overwrite)";
    Status s = empty_folder(dir);
    if (!s) return s;
    return false;
  }
  return error_at(dir, std::string("the folder already holds a run (") +
                           (has_ckpt ? "with a checkpoint" : "with no checkpoint") +
                           "): pass --resume to continue it, --overwrite to clear it first, or choose another --out");
}

Status clean_resumed_run_dir(const std::string& dir) {
  auto removed = remove_temp_files(dir);
  if (!removed) return removed.status();
  if (*removed > 0)
    log_info("removed " + std::to_string(*removed) + " temporary file(s) an interrupted run left in " + dir);
  std::error_code ec;
  for (const char* name : kFinalOutputs) {
    fs::remove(dir + "/" + name, ec);
    if (ec) return error_at(dir + "/" + name, "cannot remove the previous output: " + ec.message());
  }
  return Status::Ok();
}

}  // namespace detail
}  // namespace unislam
