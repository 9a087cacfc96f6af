// Unseen points of a ground-truth mesh: surface samples (eval/surface_sampling.h) flagged seen by
// the mesh hits of the sequence's pixels (core/raycaster.h) through a k-d tree radius query
// (eval/knn.h), and their PLY file with the settings in its header.
#include "eval/unseen_points.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "core/fileutil.h"
#include "core/progress.h"
#include "core/raycaster.h"
#include "eval/depth_l1.h"
#include "eval/knn.h"
#include "eval/mesh_ops.h"
#include "eval/surface_sampling.h"

namespace unislam::eval {

namespace {
constexpr const char* kTag = "unislam_unseen";
constexpr int kFileVersion = 1;

// The shortest text that reads back as the same value (a float as a float: 0.01f is "0.01").
template <class T>
std::string exact(T v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}
}  // namespace

Status UnseenOptions::Check() const {
  if (samples == 0) return Status::Error("samples must be > 0");
  if (frame_stride < 1) return Status::Error("frame_stride must be >= 1, got " + std::to_string(frame_stride));
  if (pixel_stride < 1) return Status::Error("pixel_stride must be >= 1, got " + std::to_string(pixel_stride));
  if (!(seen_radius_m > 0) || !std::isfinite(seen_radius_m))
    return Status::Error("seen_radius_m must be a finite number > 0, got " + exact(seen_radius_m));
  if (!(near_m >= 0) || !(far_m > near_m) || !std::isfinite(far_m))
    return Status::Error("near_m and far_m must be finite with 0 <= near_m < far_m");
  if (!(depth_margin_m >= 0) || !std::isfinite(depth_margin_m))
    return Status::Error("depth_margin_m must be a finite number >= 0, got " + exact(depth_margin_m));
  return Status::Ok();
}

Result<UnseenPoints> compute_unseen_points(const TriangleMesh& gt, const CullingCameras& cams,
                                           const UnseenOptions& opt) {
  if (Status s = opt.Check(); !s.ok()) return Status::Error("unseen points: " + s.message());
  if (Status s = check_eval_mesh(gt, "unseen points: the ground-truth mesh"); !s.ok()) return s;
  if (cams.world_from_cam.empty()) return Status::Error("unseen points: no ground-truth cameras");
  const PinholeCamera& k = cams.camera;
  if (const std::string bad = k.Check().message(); !bad.empty())
    return Status::Error("unseen points: camera: " + bad);
  auto sampled = sample_surface(gt, opt.samples, opt.seed);
  if (!sampled.ok()) return Status::Error("unseen points: " + sampled.status().message());
  const PointKdTree tree(std::move(sampled).value());
  const RayCaster caster(gt);

  // Pixel rays in the camera frame (z = 1, so a hit's t is its z-depth), computed once.
  std::vector<Vec3f> dir_in_cam;
  std::vector<size_t> pixel;
  for (int i = 0; i < k.height; i += opt.pixel_stride)
    for (int j = 0; j < k.width; j += opt.pixel_stride) {
      dir_in_cam.push_back(k.pixel_center_ray(j, i).cast<float>());
      pixel.push_back(static_cast<size_t>(i) * k.width + j);
    }
  std::vector<Ray> rays(dir_in_cam.size());
  std::vector<RayHit> hits(dir_in_cam.size());
  std::vector<Vec3f> seen_hits;
  seen_hits.reserve(dir_in_cam.size());
  std::vector<uint8_t> seen(tree.size(), 0);

  UnseenPoints out;
  out.recorded = true;
  out.options = opt;
  out.frames_total = cams.world_from_cam.size();
  ProgressBar bar(static_cast<int64_t>((out.frames_total + opt.frame_stride - 1) / opt.frame_stride),
                  "unseen points frames");
  for (size_t f = 0; f < cams.world_from_cam.size(); f += static_cast<size_t>(opt.frame_stride)) {
    bar.tick(f == 0 ? 0 : 1);
    const SE3d& pose = cams.world_from_cam[f];
    if (!is_finite(pose)) return Status::Error("unseen points: camera " + std::to_string(f) + " is not finite");
    DepthImage sensor;
    if (cams.sensor_depth) {
      auto d = cams.sensor_depth(f);
      if (!d.ok()) return d.status();
      sensor = std::move(d).value();
      if (sensor.width != k.width || sensor.height != k.height || sensor.channels != 1)
        return Status::Error("unseen points: the depth image of frame " + std::to_string(f) + " is " +
                             std::to_string(sensor.width) + "x" + std::to_string(sensor.height) +
                             ", expected the camera's " + std::to_string(k.width) + "x" + std::to_string(k.height));
    }
    const Eigen::Matrix3f r = pose.linear().cast<float>();
    const Vec3f o = pose.translation().cast<float>();
    for (size_t p = 0; p < rays.size(); ++p) rays[p] = Ray{o, r * dir_in_cam[p], opt.near_m, opt.far_m};
    caster.cast(rays.data(), rays.size(), hits.data());
    seen_hits.clear();
    for (size_t p = 0; p < rays.size(); ++p) {
      if (!hits[p].hit()) continue;
      const float t = hits[p].t;
      if (!sensor.empty()) {
        const float d = sensor.data[pixel[p]];
        // No measurement (invalid surface, out of range), or something the mesh lacks in front.
        if (!(d > 0) || !(t <= d + opt.depth_margin_m)) continue;
      }
      seen_hits.push_back(o + t * rays[p].direction);
    }
    tree.mark_within(seen_hits.data(), seen_hits.size(), static_cast<float>(opt.seen_radius_m), seen.data());
    out.hits_seen += seen_hits.size();
    ++out.frames_used;
  }
  bar.tick(1);
  bar.finish();
  const std::vector<Vec3f>& samples = tree.points();
  for (size_t i = 0; i < samples.size(); ++i)
    if (!seen[i]) out.points.push_back(samples[i]);
  return out;
}

Status write_unseen_points(const std::string& path, const UnseenPoints& u) {
  const UnseenOptions& o = u.options;
  std::string h = "ply\nformat binary_little_endian 1.0\n";
  auto rec = [&h](const std::string& key, const std::string& value) {
    h += std::string("comment ") + kTag + " " + key + " " + value + "\n";
  };
  rec("version", std::to_string(kFileVersion));
  rec("samples", std::to_string(o.samples));
  rec("seed", std::to_string(o.seed));
  rec("frame_stride", std::to_string(o.frame_stride));
  rec("pixel_stride", std::to_string(o.pixel_stride));
  rec("seen_radius_m", exact(o.seen_radius_m));
  rec("near_m", exact(o.near_m));
  rec("far_m", exact(o.far_m));
  rec("depth_margin_m", exact(o.depth_margin_m));
  rec("frames_used", std::to_string(u.frames_used));
  rec("frames_total", std::to_string(u.frames_total));
  rec("hits_seen", std::to_string(u.hits_seen));
  h += "element vertex " + std::to_string(u.points.size()) + "\n";
  h += "property float x\nproperty float y\nproperty float z\nend_header\n";
  const size_t head = h.size();
  h.resize(head + u.points.size() * 3 * sizeof(float));
  for (size_t i = 0; i < u.points.size(); ++i)
    std::memcpy(&h[head + i * 3 * sizeof(float)], u.points[i].data(), 3 * sizeof(float));
  return write_file_atomic(path, h);
}

namespace {
// The "comment unislam_unseen KEY VALUE" lines of a PLY header, with their line numbers.
Result<std::map<std::string, std::pair<std::string, int>>> recorded_settings(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return error_at(path, "cannot open the unseen-points file");
  std::map<std::string, std::pair<std::string, int>> out;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line == "end_header") break;
    std::istringstream ss(line);
    std::string kw, tag, key, value, extra;
    if (!(ss >> kw >> tag) || kw != "comment" || tag != kTag) continue;
    if (!(ss >> key >> value) || (ss >> extra))
      return error_at(path, line_no, std::string("expected 'comment ") + kTag + " KEY VALUE'");
    out[key] = {value, line_no};
  }
  return out;
}
}  // namespace

Result<UnseenPoints> read_unseen_points(const std::string& path) {
  UnseenPoints u;
  const bool ply = path.size() > 4 && path.substr(path.size() - 4) == ".ply";
  if (ply) {
    auto settings = recorded_settings(path);
    if (!settings.ok()) return settings.status();
    auto m = read_ply(path);
    if (!m.ok()) return m.status();
    u.points = std::move(m->vertices);
    if (!settings->empty()) {
      u.recorded = true;
      auto get = [&](const char* key, auto* v) -> Status {
        const auto it = settings->find(key);
        if (it == settings->end())
          return error_at(path, std::string("the header records no '") + key + "' (expected 'comment " + kTag +
                                    " " + key + " VALUE')");
        const std::string& text = it->second.first;
        using T = std::remove_pointer_t<decltype(v)>;
        T parsed{};
        const auto r = std::from_chars(text.data(), text.data() + text.size(), parsed);
        if (r.ec != std::errc() || r.ptr != text.data() + text.size())
          return error_at(path, it->second.second, std::string("'") + key + "': expected a number, got '" + text + "'");
        if constexpr (std::is_floating_point_v<T>) {
          if (!std::isfinite(parsed))
            return error_at(path, it->second.second, std::string("'") + key + "' is not finite");
        }
        *v = parsed;
        return Status::Ok();
      };
      int version = 0;
      UnseenOptions& o = u.options;
      double near_m = 0, far_m = 0;
      for (Status s : {get("version", &version), get("samples", &o.samples), get("seed", &o.seed),
                       get("frame_stride", &o.frame_stride), get("pixel_stride", &o.pixel_stride),
                       get("seen_radius_m", &o.seen_radius_m), get("near_m", &near_m), get("far_m", &far_m),
                       get("depth_margin_m", &o.depth_margin_m), get("frames_used", &u.frames_used),
                       get("frames_total", &u.frames_total), get("hits_seen", &u.hits_seen)})
        if (!s.ok()) return s;
      if (version != kFileVersion)
        return error_at(path, "unseen-points file version " + std::to_string(version) + ", expected " +
                                  std::to_string(kFileVersion));
      o.near_m = static_cast<float>(near_m);
      o.far_m = static_cast<float>(far_m);
      if (Status s = o.Check(); !s.ok()) return error_at(path, "recorded settings: " + s.message());
      if (u.points.size() > o.samples)
        return error_at(path, std::to_string(u.points.size()) + " points, more than the " +
                                  std::to_string(o.samples) + " samples the header records");
    }
  } else {
    auto pts = read_points(path);
    if (!pts.ok()) return pts.status();
    u.points = std::move(pts).value();
  }
  for (size_t i = 0; i < u.points.size(); ++i)
    if (!u.points[i].allFinite()) return error_at(path, "point " + std::to_string(i) + " is not finite");
  if (u.points.empty() && !u.recorded)
    return error_at(path, "no points (expected unseen points: a PLY's vertices or 'x y z' lines)");
  return u;
}

}  // namespace unislam::eval
