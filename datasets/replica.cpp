// Replica / synthetic loader. Poses in traj.txt are camera-to-world with OpenCV camera axes
// already (NICE-SLAM flips y and z only for its own OpenGL-style renderer), so no flip here.
#include "datasets/replica.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/fileutil.h"
#include "core/log.h"
#include "core/trajectory.h"
#include "datasets/sequence_source.h"

namespace unislam {
using namespace dataset_files;

PinholeCamera replica_default_camera() {
  PinholeCamera cam;
  cam.width = 1200;
  cam.height = 680;
  cam.fx = cam.fy = 600.0;
  cam.cx = 599.5;
  cam.cy = 339.5;
  return cam;
}

Result<CamJson> read_cam_json(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.status();
  nlohmann::json j;
  // The last top-level key read, so that a value JSON cannot hold (1e400) is reported by key.
  std::string last_key;
  auto track_key = [&](int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    if (event == nlohmann::json::parse_event_t::key && depth == 1 && parsed.is_string())
      last_key = parsed.get<std::string>();
    return true;
  };
  try {
    j = nlohmann::json::parse(*text, track_key);
  } catch (const nlohmann::json::out_of_range& e) {  // 1e400 (fuzz_cam_json)
    return error_at(path, (last_key.empty() ? std::string() : "key '" + last_key + "': ") +
                              "number out of range (expected a finite number): " + e.what());
  } catch (const nlohmann::json::exception& e) {
    return error_at(path, std::string("invalid JSON (expected an object with width, height, fx, fy, "
                                      "cx, cy): ") + e.what());
  }
  if (!j.is_object()) return error_at(path, "expected a JSON object with width, height, fx, fy, cx, cy");
  CamJson out;
  auto number = [&](const char* key, bool required, double* value) -> Status {
    auto it = j.find(key);
    if (it == j.end()) {
      if (required) return error_at(path, std::string("missing key '") + key + "' (expected a number)");
      return Status::Ok();
    }
    if (!it->is_number()) return error_at(path, std::string("key '") + key + "' must be a number");
    *value = it->get<double>();
    if (!std::isfinite(*value)) return error_at(path, std::string("key '") + key + "' must be finite");
    return Status::Ok();
  };
  double w = 0, h = 0;
  PinholeCamera& c = out.camera;
  for (auto [key, dst] : {std::pair<const char*, double*>{"width", &w}, {"height", &h}, {"fx", &c.fx},
                          {"fy", &c.fy}, {"cx", &c.cx}, {"cy", &c.cy}}) {
    Status s = number(key, true, dst);
    if (!s) return s;
  }
  if (w != std::floor(w) || h != std::floor(h))
    return error_at(path, "width and height must be integers");
  // Checked before the cast to int (out of range is undefined behaviour; found by fuzz_cam_json).
  constexpr double kMaxSide = 100000;
  if (w < 1 || h < 1 || w > kMaxSide || h > kMaxSide) {
    std::ostringstream got;
    got << w << " x " << h;
    return error_at(path, "width and height must be in [1, 100000] pixels, got " + got.str());
  }
  c.width = static_cast<int>(w);
  c.height = static_cast<int>(h);
  for (auto [key, dst] : {std::pair<const char*, double*>{"k1", &c.distortion.k1}, {"k2", &c.distortion.k2},
                          {"p1", &c.distortion.p1}, {"p2", &c.distortion.p2}, {"k3", &c.distortion.k3}}) {
    Status s = number(key, false, dst);
    if (!s) return s;
  }
  if (j.contains("depth_scale")) {
    double scale = 0;
    Status s = number("depth_scale", true, &scale);
    if (!s) return s;
    if (!(scale > 0)) return error_at(path, "depth_scale must be positive (raw units per metre)");
    out.depth_scale = scale;
  }
  const std::string bad = c.Check().message();
  if (!bad.empty()) return error_at(path, "invalid intrinsics: " + bad);
  static const char* known[] = {"width", "height", "fx", "fy", "cx", "cy", "depth_scale",
                                "k1", "k2", "p1", "p2", "k3"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool is_known = false;
    for (const char* k : known) is_known = is_known || it.key() == k;
    if (!is_known) out.unknown_keys.push_back(it.key());
  }
  return out;
}

Result<std::vector<double>> read_bounds_json(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.status();
  try {
    nlohmann::json j = nlohmann::json::parse(*text);
    const nlohmann::json& b = j.is_object() ? j.at("bounds") : j;
    if (!b.is_array() || b.size() != 3) return error_at(path, "expected \"bounds\": [[xmin, xmax], [ymin, ymax], [zmin, zmax]]");
    std::vector<double> out;
    for (const auto& axis : b) {
      if (!axis.is_array() || axis.size() != 2) return error_at(path, "each bounds axis must be [min, max]");
      out.push_back(axis[0].get<double>());
      out.push_back(axis[1].get<double>());
    }
    for (int a = 0; a < 3; ++a)
      if (!(out[2 * a] < out[2 * a + 1]) || !std::isfinite(out[2 * a]) || !std::isfinite(out[2 * a + 1]))
        return error_at(path, "bounds must be finite with min < max");
    return out;
  } catch (const std::exception& e) {
    return error_at(path, std::string("invalid JSON: ") + e.what());
  }
}

Status apply_cam_json(const std::string& root, bool synthetic, SequenceSpec* spec) {
  const std::string cam_path = join_path(root, "cam.json");
  if (is_file(cam_path)) {
    auto cam = read_cam_json(cam_path);
    if (!cam) return cam.status();
    spec->native_camera = cam->camera;
    spec->intrinsics_source = cam_path;
    if (cam->depth_scale) spec->depth_scale = *cam->depth_scale;
    for (const auto& k : cam->unknown_keys) {
      const std::string w = cam_path + ": unknown key '" + k + "' ignored";
      spec->summary.warnings.push_back(w);
      log_warning(w);
    }
  } else if (synthetic) {
    return error_at(cam_path, "file not found (a synthetic dataset needs its cam.json: width, height, "
                              "fx, fy, cx, cy, depth_scale)");
  }
  return Status::Ok();
}

Result<std::unique_ptr<FrameSource>> open_replica(const std::string& root, const DatasetOptions& options,
                                                  bool synthetic) {
  const std::string type = synthetic ? "synthetic" : "replica";
  if (!is_dir(root)) return error_at(root, "dataset folder not found (expected a " + type + " folder)");
  const std::string results = join_path(root, "results");
  if (!is_dir(results))
    return error_at(results, "folder not found (expected results/frame%06d.jpg and results/depth%06d.png)");
  auto colors = index_numbered_files(results, "frame", {".jpg", ".png"});
  if (!colors) return colors.status();
  auto depths = index_numbered_files(results, "depth", {".png"});
  if (!depths) return depths.status();
  if (colors->empty()) return error_at(results, "no colour images (expected frame%06d.jpg)");
  if (depths->empty()) return error_at(results, "no depth images (expected depth%06d.png)");
  const long n = std::max(colors->rbegin()->first, depths->rbegin()->first) + 1;

  SequenceSpec spec;
  spec.summary.type = type;
  spec.summary.root = root;
  spec.has_ground_truth = true;

  const std::string traj_path = join_path(root, "traj.txt");
  if (!is_file(traj_path))
    return error_at(traj_path, "file not found (expected one row-major 4x4 camera-to-world matrix per frame)");
  auto traj = read_trajectory(traj_path, TrajectoryFormat::kReplica);
  if (!traj) return traj.status();
  if (static_cast<long>(traj->size()) != n)
    return error_at(traj_path, "has " + std::to_string(traj->size()) + " poses but results/ holds " +
                                   std::to_string(n) + " frames (" + std::to_string(colors->size()) +
                                   " colour, " + std::to_string(depths->size()) +
                                   " depth images); expected one pose per frame");

  // Intrinsics: options override cam.json, which overrides the NICE-SLAM defaults.
  spec.native_camera = replica_default_camera();
  spec.intrinsics_source = "the built-in Replica intrinsics";
  spec.depth_scale = kReplicaDepthScale;
  if (Status st = apply_cam_json(root, synthetic, &spec); !st) return st;
  if (options.intrinsics) {
    spec.native_camera = *options.intrinsics;
    spec.intrinsics_source = "the intrinsics option";
  }
  if (options.depth_scale) spec.depth_scale = *options.depth_scale;
  if (synthetic) {
    const std::string mesh = join_path(root, "mesh.ply"), bounds = join_path(root, "bounds.json");
    if (is_file(mesh)) spec.summary.mesh_path = mesh;
    if (is_file(bounds)) spec.summary.bounds_path = bounds;
  }

  char name[64];
  spec.frames.resize(n);
  for (long i = 0; i < n; ++i) {
    FrameRecord& rec = spec.frames[i];
    auto c = colors->find(i);
    if (c != colors->end()) {
      rec.color_path = c->second;
    } else {
      std::snprintf(name, sizeof(name), "frame%06ld.jpg", i);
      rec.color_path = join_path(results, name);
    }
    auto d = depths->find(i);
    if (d != depths->end()) {
      rec.depth_path = d->second;
    } else {
      std::snprintf(name, sizeof(name), "depth%06ld.png", i);
      rec.depth_path = join_path(results, name);
    }
    rec.timestamp = static_cast<double>(i) / 30.0;
    rec.gt.present = true;
    rec.gt.world_from_cam = traj->world_from_cam[i];
    rec.gt.valid = is_finite(rec.gt.world_from_cam);
  }
  return make_sequence_source(std::move(spec), options);
}

}  // namespace unislam
