// Sequence planning and writing (see sequence.h).
#include "datasets/synth/sequence.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>

#include "core/fileutil.h"
#include "core/frame.h"
#include "core/image_io.h"
#include "core/parallel.h"
#include "core/trajectory.h"

namespace unislam::synth {
namespace {
constexpr uint64_t kNoiseStream = 0xD3A7F00Dull;

std::string frame_name(const char* fmt, int k) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, k);
  return buf;
}

std::string stamp_name(double t) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.6f", t);
  return buf;
}

nlohmann::json range(double lo, double hi) { return nlohmann::json::array({lo, hi}); }
}  // namespace

Status SequenceOptions::Check() const {
  if (scene_description(scene).empty()) {
    std::string known;
    for (const auto& n : scene_names()) known += (known.empty() ? "" : ", ") + n;
    return Status::Error("unknown scene '" + scene + "' (expected one of: " + known + ")");
  }
  if (frames < 2 || frames > 100000) return Status::Error("frames must be in [2, 100000], got " + std::to_string(frames));
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    return Status::Error("size must be between 16x16 and 8192x8192, got " + std::to_string(width) + "x" + std::to_string(height));
  if (!(fps > 0 && fps <= 1000)) return Status::Error("fps must be in (0, 1000]");
  if (!(depth_scale >= 0 && depth_scale <= 1e5)) return Status::Error("depth_scale must be 0 (format default) or in (0, 1e5]");
  if (jpeg_quality < 1 || jpeg_quality > 100) return Status::Error("jpeg_quality must be in [1, 100]");
  if (!(max_edge_m >= 0.01 && max_edge_m <= 0.5)) return Status::Error("max_edge_m must be in [0.01, 0.5]");
  PathOptions p = path;
  p.frames = frames;
  std::string bad = p.Check().message();
  if (!bad.empty()) return Status::Error("path: " + bad);
  bad = degrade.Check().message();
  if (!bad.empty()) return Status::Error("degradation: " + bad);
  return Status::Ok();
}

double SequenceOptions::effective_depth_scale() const {
  if (depth_scale > 0) return depth_scale;
  return format == OutputFormat::kTum ? 5000.0 : 6553.5;
}

PinholeCamera default_camera(int width, int height) {
  PinholeCamera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = 525.0 * width / 640.0;
  cam.cx = (width - 1) / 2.0;
  cam.cy = (height - 1) / 2.0;
  return cam;
}

Result<SequencePlan> plan_sequence(const SequenceOptions& options) {
  const std::string bad = options.Check().message();
  if (!bad.empty()) return Status::Error("synth options: " + bad);
  SequencePlan plan;
  plan.options = options;
  SceneOptions so;
  so.name = options.scene;
  so.seed = options.seed;
  so.max_edge_m = options.max_edge_m;
  auto scene = make_scene(so);
  if (!scene) return scene.status();
  plan.scene = std::move(scene).value();
  plan.caster = std::make_shared<const RayCaster>(plan.scene.mesh);
  PathOptions po = options.path;
  po.frames = options.frames;
  po.seed = options.seed;
  po.burst = options.degraded;
  auto path = make_path(plan.scene, *plan.caster, po);
  if (!path) return path.status();
  plan.path = std::move(path).value();
  plan.camera = default_camera(options.width, options.height);
  for (int k = 0; k < options.frames; ++k)
    plan.timestamps.push_back(std::round(k / options.fps * 1e6) / 1e6);
  return plan;
}

RgbdImage render_sequence_frame(const SequencePlan& plan, int k) {
  const SequenceOptions& o = plan.options;
  const auto& poses = plan.path.world_from_cam;
  if (!o.degraded) return render_rgbd(plan.scene, *plan.caster, plan.camera, poses[k]);
  // The step into frame k is fast when step k-1 lies in the burst: blur its colour.
  const bool fast = k > 0 && k - 1 >= plan.path.burst_begin && k - 1 < plan.path.burst_end;
  RgbdImage img = fast && o.degrade.blur_samples > 1
                      ? render_rgbd_blurred(plan.scene, *plan.caster, plan.camera, poses[k - 1], poses[k],
                                            o.degrade.blur_samples, o.degrade.blur_exposure)
                      : render_rgbd(plan.scene, *plan.caster, plan.camera, poses[k]);
  Rng rng = Rng(o.seed ^ kNoiseStream).fork(static_cast<uint64_t>(k));
  degrade_depth(&img.depth_m, o.degrade, o.effective_depth_scale(), &rng);
  return img;
}

Result<SequenceSummary> write_sequence(const SequenceOptions& options, const std::string& out_dir,
                                       const std::function<void()>& on_frame) {
  auto planned = plan_sequence(options);
  if (!planned) return planned.status();
  const SequencePlan& plan = *planned;
  const bool tum = options.format == OutputFormat::kTum;
  const double scale = options.effective_depth_scale();
  namespace fs = std::filesystem;
  const fs::path root(out_dir);
  for (const char* sub : tum ? std::vector<const char*>{"rgb", "depth"} : std::vector<const char*>{"results"}) {
    Status s = ensure_dir((root / sub).string());
    if (!s) return s;
  }

  // Frames in parallel: each frame's bytes depend only on (options, k), never on scheduling.
  const int n = options.frames;
  std::vector<Status> status(n);
  std::mutex progress_mutex;
  parallel_for(0, n, 1, [&](int64_t lo, int64_t hi, int64_t) {
    for (int64_t k64 = lo; k64 < hi; ++k64) {
      const int k = static_cast<int>(k64);
      const RgbdImage img = render_sequence_frame(plan, k);
      std::string color_path, depth_path;
      if (tum) {
        color_path = (root / "rgb" / (stamp_name(plan.timestamps[k]) + ".png")).string();
        depth_path = (root / "depth" / (stamp_name(plan.timestamps[k]) + ".png")).string();
      } else {
        color_path = (root / "results" / frame_name("frame%06d.jpg", k)).string();
        depth_path = (root / "results" / frame_name("depth%06d.png", k)).string();
      }
      Status s = write_rgb8(color_path, to_u8_rgb(img.color), options.jpeg_quality);
      if (s) s = write_depth_png(depth_path, img.depth_m, scale);
      status[k] = s;
      if (on_frame) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        on_frame();
      }
    }
  });
  for (const Status& s : status)
    if (!s) return s;

  Trajectory traj;
  for (int k = 0; k < n; ++k) traj.push_back(plan.timestamps[k], plan.path.world_from_cam[k]);
  if (tum) {
    std::string rgb = "# color images\n# synthetic sequence (unislam synth)\n# timestamp filename\n";
    std::string depth = "# depth maps\n# synthetic sequence (unislam synth)\n# timestamp filename\n";
    for (int k = 0; k < n; ++k) {
      const std::string t = stamp_name(plan.timestamps[k]);
      rgb += t + " rgb/" + t + ".png\n";
      depth += t + " depth/" + t + ".png\n";
    }
    Status s = write_file_atomic((root / "rgb.txt").string(), rgb);
    if (s) s = write_file_atomic((root / "depth.txt").string(), depth);
    if (s) s = write_trajectory((root / "groundtruth.txt").string(), traj, TrajectoryFormat::kTum);
    if (!s) return s;
  } else {
    Status s = write_trajectory((root / "traj.txt").string(), traj, TrajectoryFormat::kReplica);
    if (!s) return s;
  }

  const PinholeCamera& cam = plan.camera;
  nlohmann::ordered_json cj;
  cj["width"] = cam.width;
  cj["height"] = cam.height;
  cj["fx"] = cam.fx;
  cj["fy"] = cam.fy;
  cj["cx"] = cam.cx;
  cj["cy"] = cam.cy;
  cj["depth_scale"] = scale;
  Status s = write_file_atomic((root / "cam.json").string(), cj.dump(2) + "\n");
  if (!s) return s;

  s = write_ply((root / "mesh.ply").string(), plan.scene.mesh);
  if (!s) return s;

  Vec3f lo, hi;
  plan.scene.mesh.bounds(&lo, &hi);
  const double margin = 0.1;
  nlohmann::ordered_json bj;
  bj["bounds"] = nlohmann::json::array({range(lo.x() - margin, hi.x() + margin), range(lo.y() - margin, hi.y() + margin),
                                        range(lo.z() - margin, hi.z() + margin)});
  bj["margin_m"] = margin;
  const Vec3d& rl = plan.scene.room_lo;
  const Vec3d& rh = plan.scene.room_hi;
  bj["room"] = nlohmann::json::array({range(rl.x(), rh.x()), range(rl.y(), rh.y()), range(rl.z(), rh.z())});
  s = write_file_atomic((root / "bounds.json").string(), bj.dump(2) + "\n");
  if (!s) return s;

  // Provenance: every option that shaped the bytes.
  nlohmann::ordered_json sj;
  sj["generator"] = "unislam synth";
  sj["scene"] = options.scene;
  sj["seed"] = options.seed;
  sj["variant"] = options.degraded ? "degraded" : "clean";
  sj["format"] = tum ? "tum" : "replica";
  sj["frames"] = n;
  sj["width"] = options.width;
  sj["height"] = options.height;
  sj["fps"] = options.fps;
  sj["depth_scale"] = scale;
  sj["jpeg_quality"] = options.jpeg_quality;
  sj["max_edge_m"] = options.max_edge_m;
  sj["triangles"] = plan.scene.mesh.faces.size();
  sj["path"] = {{"step_m", options.path.step_m},
                {"deg_per_frame", options.path.deg_per_frame},
                {"clearance_m", options.path.clearance_m},
                {"height_m", options.path.height_m},
                {"laps", plan.path.laps},
                {"min_clearance_m", plan.path.min_clearance_m},
                {"burst_frames", options.path.burst_frames},
                {"burst_speed", options.path.burst_speed},
                {"burst_start", options.path.burst_start},
                {"burst_begin", plan.path.burst_begin},
                {"burst_end", plan.path.burst_end}};
  if (options.degraded) {
    const DegradeOptions& d = options.degrade;
    sj["degrade"] = {{"noise_coeff", d.noise_coeff},       {"hole_fraction", d.hole_fraction},
                     {"hole_radius_min", d.hole_radius_min}, {"hole_radius_max", d.hole_radius_max},
                     {"border_px", d.border_px >= 0 ? d.border_px : static_cast<int>(std::lround(options.width / 80.0))},
                     {"dropout", d.dropout},               {"blur_samples", d.blur_samples},
                     {"blur_exposure", d.blur_exposure}};
  }
  nlohmann::ordered_json parts = nlohmann::json::array();
  for (const auto& p : plan.scene.thin_parts)
    parts.push_back({{"name", p.name}, {"a", {p.a.x(), p.a.y(), p.a.z()}}, {"b", {p.b.x(), p.b.y(), p.b.z()}},
                     {"radius_m", p.radius_m}});
  sj["thin_parts"] = parts;
  s = write_file_atomic((root / "synth.json").string(), sj.dump(2) + "\n");
  if (!s) return s;

  SequenceSummary sum;
  sum.frames = n;
  sum.triangles = plan.scene.mesh.faces.size();
  sum.burst_begin = plan.path.burst_begin;
  sum.burst_end = plan.path.burst_end;
  sum.min_clearance_m = plan.path.min_clearance_m;
  return sum;
}

}  // namespace unislam::synth
