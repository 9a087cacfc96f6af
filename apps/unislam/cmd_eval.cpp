// `unislam eval traj|mesh|depth-l1|render`: scores trajectories, meshes and renderings on disk
// under the named protocols of docs/evaluation.md. Text tables by default, one JSON object with
// --json (protocol, every parameter, seed, input sizes and SHA-256 hashes, version).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "apps/unislam/commands.h"
#include "core/fileutil.h"
#include "core/frame.h"
#include "core/image_io.h"
#include "core/log.h"
#include "core/mesh.h"
#include "core/status.h"
#include "core/trajectory.h"
#include "datasets/dataset.h"
#include "datasets/replica.h"
#include "eval/culling.h"
#include "eval/depth_l1.h"
#include "eval/icp.h"
#include "eval/image_metrics.h"
#include "eval/mesh_ops.h"
#include "eval/protocol.h"
#include "eval/recon_metrics.h"
#include "eval/result_json.h"
#include "eval/surface_sampling.h"
#include "eval/trajectory_metrics.h"

namespace unislam::app {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using namespace unislam::eval;

// ---------------------------------------------------------------------------------------------
// Small helpers

// Numbers for tables: never "nan" (non-finite values print as n/a).
std::string num(double v, int decimals = 3) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string pad(const std::string& s, size_t w) { return s.size() >= w ? s : s + std::string(w - s.size(), ' '); }

InputFile input_or_throw(const std::string& role, const std::string& path) {
  return value_or_throw(describe_input(role, path));
}

// tum (8 numbers a line), kitti (12) or replica (16), from the first data line.
TrajectoryFormat detect_trajectory_format(const std::string& path) {
  auto text = read_file(path);
  if (!text.ok()) throw InputError(text.status());
  std::istringstream in(*text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ss(line);
    std::string tok;
    int n = 0;
    while (ss >> tok) ++n;
    if (n == 8) return TrajectoryFormat::kTum;
    if (n == 12) return TrajectoryFormat::kKitti;
    if (n == 16) return TrajectoryFormat::kReplica;
    throw InputError(format_error(path, line_no,
                                  "cannot tell the trajectory format from " + std::to_string(n) +
                                      " values (tum has 8, kitti 12, replica 16); pass --gt-format/--est-format"));
  }
  throw InputError(format_error(path, 0, "trajectory file has no poses"));
}

Trajectory load_trajectory(const std::string& path, const std::string& format_name) {
  TrajectoryFormat f;
  if (format_name == "auto") {
    f = detect_trajectory_format(path);
  } else if (!parse_trajectory_format(format_name, &f)) {
    throw InputError("unknown trajectory format '" + format_name + "' (expected tum|replica|kitti|auto)");
  }
  return value_or_throw(read_trajectory(path, f));
}

EvalProtocol make_protocol(const std::string& name, const std::vector<std::string>& overrides) {
  EvalProtocol p = value_or_throw(protocol_preset(name));
  for (const auto& o : overrides) ok_or_throw(override_protocol(&p, o));
  return p;
}

void print_json(const json& j) { std::cout << j.dump(2) << "\n"; }

// ---------------------------------------------------------------------------------------------
// eval traj

struct TrajOptions {
  std::string gt, est, gt_format = "auto", est_format = "auto", align = "se3", assoc = "auto";
  int rpe_delta = 1;
  double max_dt = -1;
  bool json = false;
};

int run_traj(const TrajOptions& o) {
  const Trajectory gt = load_trajectory(o.gt, o.gt_format);
  const Trajectory est = load_trajectory(o.est, o.est_format);
  TrajectoryEvalOptions opt;
  if (!parse_alignment(o.align, &opt.alignment)) throw InputError("--align: expected se3|sim3|none, got " + o.align);
  if (o.assoc == "auto") {
    opt.association.method =
        gt.has_timestamps && est.has_timestamps ? AssociationMethod::kTumGreedy : AssociationMethod::kIndex;
  } else if (!parse_association_method(o.assoc, &opt.association.method)) {
    throw InputError("--assoc: expected index|tum|nearest|auto, got " + o.assoc);
  }
  opt.association.max_difference_s = o.max_dt;
  opt.rpe_delta = o.rpe_delta;
  auto ev = evaluate_trajectory(gt, est, opt);
  if (!ev.ok()) throw InputError(o.est + " vs " + o.gt + ": " + ev.status().message());
  const Association& a = ev->association;
  if (o.json) {
    json j = result_header("trajectory", nullptr, {input_or_throw("gt", o.gt), input_or_throw("est", o.est)});
    j["options"] = {{"association", to_string(opt.association.method)},
                    {"max_difference_s", opt.association.effective_max_difference()},
                    {"alignment", to_string(opt.alignment)},
                    {"rpe_delta", opt.rpe_delta}};
    j["result"] = to_json(*ev);
    print_json(j);
    return kExitOk;
  }
  std::printf("Trajectory: %s vs ground truth %s\n", o.est.c_str(), o.gt.c_str());
  std::printf("association %s: %zu pairs (ground truth %zu poses, estimate %zu poses, %zu non-finite GT skipped, "
              "%zu non-finite estimates skipped)\n",
              to_string(opt.association.method).c_str(), a.pairs.size(), a.gt_count, a.est_count,
              a.skipped_non_finite_gt, a.skipped_non_finite_est);
  if (a.gt_count != a.est_count || a.pairs.size() < std::min(a.gt_count, a.est_count))
    std::printf("note: partial result, only the associated pairs are scored\n");
  std::printf("alignment %s (scale %s), RPE delta %d\n\n", to_string(opt.alignment).c_str(),
              num(ev->gt_from_est.scale, 4).c_str(), opt.rpe_delta);
  std::printf("%s%9s%9s%9s%9s%9s%9s%8s\n", pad("metric", 16).c_str(), "rmse", "mean", "median", "std", "min", "max",
              "count");
  auto row = [](const char* name, const ErrorStats& s, double scale) {
    std::printf("%s%9s%9s%9s%9s%9s%9s%8zu\n", pad(name, 16).c_str(), num(s.rmse * scale).c_str(),
                num(s.mean * scale).c_str(), num(s.median * scale).c_str(), num(s.std * scale).c_str(),
                num(s.min * scale).c_str(), num(s.max * scale).c_str(), s.count);
  };
  row("ATE [cm]", ev->ate_m, 100.0);
  row("RPE trans [cm]", ev->rpe_translation_m, 100.0);
  row("RPE rot [deg]", ev->rpe_rotation_deg, 1.0);
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// eval mesh

struct MeshOptions {
  std::string gt, rec, protocol = "nice-slam", data, dataset_type = "auto", traj, traj_format = "auto", cam,
                       virtual_cams, save_culled, culling;
  std::vector<std::string> overrides;
  long long samples = -1;
  long long seed = -1;
  bool no_icp = false, json = false;
};

// The datasets' cam.json reader (the same file the loaders and `unislam synth` use).
PinholeCamera read_cam_json_file(const std::string& path, double* depth_scale) {
  CamJson c = value_or_throw(read_cam_json(path));
  if (depth_scale && c.depth_scale) *depth_scale = *c.depth_scale;
  return c.camera;
}

std::vector<SE3d> read_pose_list(const std::string& path) {
  return value_or_throw(read_trajectory(path, TrajectoryFormat::kReplica)).world_from_cam;
}

int run_mesh(const MeshOptions& o) {
  EvalProtocol p = make_protocol(o.protocol, o.overrides);
  if (o.samples >= 0) {
    if (o.samples == 0) throw InputError("--samples must be > 0");
    p.samples = static_cast<size_t>(o.samples);
  }
  if (o.seed >= 0) p.seed = static_cast<uint64_t>(o.seed);
  if (o.no_icp) p.icp = false;
  if (!o.culling.empty() && !parse_culling_mode(o.culling, &p.culling.mode))
    throw InputError("--culling: expected none|frustum|occlusion|virtual-cams|sensor-depth, got " + o.culling);
  std::vector<InputFile> inputs{input_or_throw("gt", o.gt), input_or_throw("rec", o.rec)};
  const TriangleMesh gt = value_or_throw(read_eval_mesh(o.gt));
  const TriangleMesh rec = value_or_throw(read_eval_mesh(o.rec));

  // Culling cameras: the dataset's ground-truth poses (and depth), or --traj + --cam.
  CullingCameras cams;
  std::unique_ptr<FrameSource> source;
  std::vector<size_t> frame_of_pose;
  std::string cameras_from = "none";
  if (!o.data.empty()) {
    DatasetOptions dopt;
    dopt.tum_first_pose_identity = false;  // the ground-truth mesh lives in groundtruth.txt's frame
    source = value_or_throw(open_dataset(o.data, o.dataset_type, dopt));
    cams.camera = source->camera();
    for (size_t i = 0; i < source->size(); ++i) {
      const GtPose g = source->gt_pose(i);
      if (g.present && g.valid) {
        cams.world_from_cam.push_back(g.world_from_cam);
        frame_of_pose.push_back(i);
      }
    }
    if (cams.world_from_cam.empty()) throw InputError(o.data + ": the dataset has no valid ground-truth poses");
    const FrameSource* src = source.get();
    cams.sensor_depth = [src, &frame_of_pose](size_t k) -> Result<DepthImage> {
      auto f = src->frame(frame_of_pose[k]);
      if (!f.ok()) return f.status();
      return std::move(f->depth_m);
    };
    cameras_from = "dataset " + o.data;
  } else if (!o.traj.empty()) {
    if (o.cam.empty()) throw InputError("--traj needs --cam cam.json (width height fx fy cx cy)");
    inputs.push_back(input_or_throw("traj", o.traj));
    inputs.push_back(input_or_throw("cam", o.cam));
    cams.camera = read_cam_json_file(o.cam, nullptr);
    const Trajectory t = load_trajectory(o.traj, o.traj_format);
    size_t skipped = 0;
    for (const SE3d& pose : t.world_from_cam) {
      if (is_finite(pose)) cams.world_from_cam.push_back(pose);
      else ++skipped;
    }
    if (skipped) log_warning("culling: skipped " + std::to_string(skipped) + " non-finite poses of " + o.traj);
    if (cams.world_from_cam.empty()) throw InputError(o.traj + ": no finite poses for culling");
    cameras_from = "trajectory " + o.traj;
  }
  if (!o.virtual_cams.empty()) {
    inputs.push_back(input_or_throw("virtual_cams", o.virtual_cams));
    cams.virtual_world_from_cam = read_pose_list(o.virtual_cams);
    if (p.culling.mode == CullingMode::kOcclusion) p.culling.mode = CullingMode::kVirtualCams;
  }
  std::string culling_note;
  if (p.culling.mode != CullingMode::kNone && cams.world_from_cam.empty()) {
    culling_note = "no cameras given (--data or --traj/--cam): culling '" + to_string(p.culling.mode) + "' skipped";
    log_warning(culling_note);
    p.culling.mode = CullingMode::kNone;
  }
  if (p.culling.mode == CullingMode::kSensorDepth && !source)
    throw InputError("sensor-depth culling (protocol " + p.name +
                     ") needs the dataset's depth images: pass --data DIR, or --culling frustum");
  if (p.culling.mode == CullingMode::kVirtualCams && cams.virtual_world_from_cam.empty())
    throw InputError("virtual-cams culling needs --virtual-cams FILE (one 4x4 pose per line)");

  auto cull = [&](const TriangleMesh& m, const std::string& what) {
    auto r = cull_mesh(m, cams, p.culling);
    if (!r.ok()) throw InputError(what + ": " + r.status().message());
    if (r->mesh.faces.empty())
      throw InputError(what + ": culling '" + to_string(p.culling.mode) +
                       "' removed every face (do the cameras look at this mesh?)");
    return std::move(r).value();
  };
  CullingResult gt_c = cull(gt, o.gt);
  CullingResult rec_c = cull(rec, o.rec);
  if (!o.save_culled.empty()) {
    ok_or_throw(ensure_dir(o.save_culled));
    ok_or_throw(write_ply((fs::path(o.save_culled) / "gt_culled.ply").string(), gt_c.mesh));
    ok_or_throw(write_ply((fs::path(o.save_culled) / "rec_culled.ply").string(), rec_c.mesh));
  }
  IcpResult icp;
  if (p.icp) {
    icp = icp_point_to_point(rec_c.mesh.vertices, gt_c.mesh.vertices, p.icp_options);
    rec_c.mesh.transform(icp.target_from_source);
  }
  const auto gt_samples = sample_surface(gt_c.mesh, p.samples, p.seed);
  if (!gt_samples.ok()) throw InputError(o.gt + " (culled): " + gt_samples.status().message());
  const auto rec_samples = sample_surface(rec_c.mesh, p.samples, p.seed);
  if (!rec_samples.ok()) throw InputError(o.rec + " (culled): " + rec_samples.status().message());
  const ReconMetrics s2s = sample_to_sample_metrics(*rec_samples, *gt_samples, p.metrics);
  const ReconMetrics p2m = point_to_mesh_metrics(*rec_samples, rec_c.mesh, *gt_samples, gt_c.mesh, p.metrics);

  if (o.json) {
    json j = result_header("mesh", &p, inputs);
    j["cameras"] = {{"from", cameras_from}, {"count", cams.world_from_cam.size()},
                    {"virtual", cams.virtual_world_from_cam.size()}};
    if (!culling_note.empty()) j["note"] = culling_note;
    j["culling"] = {{"gt", culling_summary_json(gt_c, p.culling)}, {"rec", culling_summary_json(rec_c, p.culling)}};
    j["icp"] = p.icp ? to_json(icp) : json(nullptr);
    j["result"] = {{"sample_to_sample", to_json(s2s)}, {"point_to_mesh", to_json(p2m)}};
    print_json(j);
    return kExitOk;
  }
  std::printf("Reconstruction: %s vs ground truth %s\n", o.rec.c_str(), o.gt.c_str());
  std::printf("protocol %s: culling %s (%zu cameras from %s), %zu samples per mesh, seed %llu, ICP %s\n",
              p.name.c_str(), to_string(p.culling.mode).c_str(), gt_c.cameras_used, cameras_from.c_str(), p.samples,
              static_cast<unsigned long long>(p.seed), p.icp ? "on" : "off");
  if (!culling_note.empty()) std::printf("note: %s\n", culling_note.c_str());
  std::printf("faces kept: ground truth %zu of %zu, reconstruction %zu of %zu\n", gt_c.faces_kept, gt_c.faces_in,
              rec_c.faces_kept, rec_c.faces_in);
  if (p.icp)
    std::printf("ICP: %d iterations, fitness %s, inlier RMSE %s cm\n", icp.iterations, num(icp.fitness, 4).c_str(),
                num(icp.inlier_rmse_m * 100).c_str());
  std::printf("\n%s", pad("variant", 18).c_str());
  std::printf("%10s%10s%10s", "acc[cm]", "comp[cm]", "chamf[cm]");
  for (double thr : p.metrics.completion_ratio_thresholds_m) std::printf("%10s", ("CR<" + num(thr * 100, 0) + "cm%").c_str());
  std::printf("%8s%8s%8s\n", "P%", "R%", "F%");
  for (const ReconMetrics* m : {&s2s, &p2m}) {
    std::printf("%s%10s%10s%10s", pad(m->variant, 18).c_str(), num(m->accuracy_m * 100).c_str(),
                num(m->completion_m * 100).c_str(), num(m->chamfer_l1_m * 100).c_str());
    for (auto [thr, frac] : m->completion_ratio) std::printf("%10s", num(frac * 100, 2).c_str());
    std::printf("%8s%8s%8s\n", num(m->precision * 100, 2).c_str(), num(m->recall * 100, 2).c_str(),
                num(m->fscore * 100, 2).c_str());
  }
  std::printf("(sample-to-sample: the published definition; point-to-mesh: exact distance to the surface)\n");
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// eval depth-l1

struct DepthOptions {
  std::string gt, rec, protocol = "nice-slam", poses_in, poses_out, variant, unseen;
  std::vector<std::string> overrides;
  int views = -1;
  long long seed = -1;
  bool no_icp = false, json = false;
};

int run_depth(const DepthOptions& o) {
  EvalProtocol p = make_protocol(o.protocol, o.overrides);
  if (o.views >= 0) {
    if (o.views == 0) throw InputError("--views must be > 0");
    p.depth_l1.views = o.views;
  }
  if (o.seed >= 0) p.seed = static_cast<uint64_t>(o.seed);
  if (o.no_icp) p.icp = false;
  if (!o.variant.empty() && !parse_depth_l1_variant(o.variant, &p.depth_l1.variant))
    throw InputError("--variant: expected all-pixels|gt-valid, got " + o.variant);
  std::vector<InputFile> inputs{input_or_throw("gt", o.gt), input_or_throw("rec", o.rec)};
  const TriangleMesh gt = value_or_throw(read_eval_mesh(o.gt));
  TriangleMesh rec = value_or_throw(read_eval_mesh(o.rec));
  IcpResult icp;
  if (p.icp) {
    icp = icp_point_to_point(rec.vertices, gt.vertices, p.icp_options);
    rec.transform(icp.target_from_source);
  }
  std::vector<SE3d> views;
  std::string views_from;
  if (!o.poses_in.empty()) {
    inputs.push_back(input_or_throw("poses_in", o.poses_in));
    views = read_pose_list(o.poses_in);
    if (views.empty()) throw InputError(o.poses_in + ": no poses");
    views_from = o.poses_in;
  } else {
    std::vector<Vec3f> unseen;
    if (!o.unseen.empty()) {
      inputs.push_back(input_or_throw("unseen_points", o.unseen));
      unseen = value_or_throw(read_points(o.unseen));
    }
    views = value_or_throw(sample_depth_l1_views(gt, p.depth_l1, p.seed, unseen));
    views_from = "sampled (seed " + std::to_string(p.seed) + ")";
  }
  if (!o.poses_out.empty()) {
    Trajectory t;
    for (size_t i = 0; i < views.size(); ++i) t.push_back(static_cast<double>(i), views[i]);
    ok_or_throw(write_trajectory(o.poses_out, t, TrajectoryFormat::kReplica));
  }
  auto r = depth_l1(gt, rec, views, p.depth_l1);
  if (!r.ok()) throw InputError(o.rec + " vs " + o.gt + ": " + r.status().message());
  if (o.json) {
    json j = result_header("depth-l1", &p, inputs);
    j["views_from"] = views_from;
    j["icp"] = p.icp ? to_json(icp) : json(nullptr);
    j["result"] = to_json(*r);
    print_json(j);
    return kExitOk;
  }
  std::printf("Depth L1: %s vs ground truth %s\n", o.rec.c_str(), o.gt.c_str());
  std::printf("protocol %s: variant %s, %zu views %s (%dx%d, f %s), ICP %s\n", p.name.c_str(), r->variant.c_str(),
              views.size(), views_from.c_str(), p.depth_l1.width, p.depth_l1.height, num(p.depth_l1.focal_px, 1).c_str(),
              p.icp ? "on" : "off");
  std::printf("\n%s%12s%12s%12s%8s%9s\n", pad("metric", 16).c_str(), "mean", "median", "max", "views", "skipped");
  std::printf("%s%12s%12s%12s%8zu%9zu\n", pad("Depth L1 [cm]", 16).c_str(), num(r->depth_l1_m * 100).c_str(),
              num(r->per_view_m.median * 100).c_str(), num(r->per_view_m.max * 100).c_str(), r->views_used,
              r->views_skipped);
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// eval render

struct RenderOptions {
  std::string gt_dir, est_dir;
  int every = 1;
  bool json = false;
};

struct FrameFiles {
  std::string color, depth;
};

bool is_image(const fs::path& p) {
  std::string ext = p.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

// frame number = the last run of digits in the file name; names containing "depth" are depth.
std::map<long long, FrameFiles> list_frames(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": not a folder");
  std::map<long long, FrameFiles> out;
  static const std::regex digits("([0-9]+)[^0-9]*$");
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file() || !is_image(e.path())) continue;
    const std::string stem = e.path().stem().string();
    std::smatch m;
    if (!std::regex_search(stem, m, digits)) continue;
    const long long frame = std::stoll(m[1].str());
    std::string lower = stem;
    for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    auto& f = out[frame];
    std::string& slot = lower.find("depth") != std::string::npos ? f.depth : f.color;
    if (!slot.empty())
      throw InputError(dir + ": two images for frame " + std::to_string(frame) + " (" + slot + ", " +
                       e.path().string() + ")");
    slot = e.path().string();
  }
  if (ec) throw InputError(dir + ": cannot list the folder (" + ec.message() + ")");
  return out;
}

int run_render(const RenderOptions& o) {
  if (o.every < 1) throw InputError("--every must be >= 1");
  const auto gt = list_frames(o.gt_dir), est = list_frames(o.est_dir);
  struct Row {
    long long frame;
    double psnr, psnr_valid, ssim, ms_ssim;
    bool has_valid, has_ms;
  };
  std::vector<Row> rows;
  std::vector<InputFile> inputs;
  for (const auto& [frame, g] : gt) {
    if (frame % o.every != 0 || g.color.empty()) continue;
    auto it = est.find(frame);
    if (it == est.end() || it->second.color.empty()) continue;
    const ImageF a = to_float_rgb(value_or_throw(read_rgb8(g.color)));
    const ImageF b = to_float_rgb(value_or_throw(read_rgb8(it->second.color)));
    if (a.width != b.width || a.height != b.height)
      throw InputError("frame " + std::to_string(frame) + ": " + g.color + " is " + std::to_string(a.width) + "x" +
                       std::to_string(a.height) + " but " + it->second.color + " is " + std::to_string(b.width) + "x" +
                       std::to_string(b.height));
    inputs.push_back(input_or_throw("gt", g.color));
    inputs.push_back(input_or_throw("est", it->second.color));
    Row r{frame, 0, 0, 0, 0, false, false};
    r.psnr = value_or_throw(psnr(a, b));
    r.ssim = value_or_throw(ssim(a, b));
    auto ms = ms_ssim(a, b);
    if (ms.ok()) {
      r.ms_ssim = *ms;
      r.has_ms = true;
    }
    if (!g.depth.empty()) {
      const ImageU16 d = value_or_throw(read_u16(g.depth));
      if (d.width != a.width || d.height != a.height)
        throw InputError(g.depth + ": depth is " + std::to_string(d.width) + "x" + std::to_string(d.height) +
                         ", colour " + std::to_string(a.width) + "x" + std::to_string(a.height));
      std::vector<uint8_t> mask(d.pixel_count());
      for (size_t i = 0; i < mask.size(); ++i) mask[i] = d.data[i] > 0;
      auto pv = psnr(a, b, &mask);
      if (pv.ok()) {
        r.psnr_valid = *pv;
        r.has_valid = true;
      }
      inputs.push_back(input_or_throw("gt_depth", g.depth));
    }
    rows.push_back(r);
  }
  if (rows.empty())
    throw InputError("no image pairs: no frame number (every " + std::to_string(o.every) + ") has a colour image in both " +
                     o.gt_dir + " (" + std::to_string(gt.size()) + " frames) and " + o.est_dir + " (" +
                     std::to_string(est.size()) + " frames)");
  double sp = 0, sv = 0, ss = 0, sm = 0;
  size_t nv = 0, nm = 0;
  for (const Row& r : rows) {
    sp += r.psnr;
    ss += r.ssim;
    if (r.has_valid) {
      sv += r.psnr_valid;
      ++nv;
    }
    if (r.has_ms) {
      sm += r.ms_ssim;
      ++nm;
    }
  }
  const double n = static_cast<double>(rows.size());
  const std::string lpips = "unavailable (needs pretrained network weights, not shipped)";
  if (o.json) {
    json j = result_header("render", nullptr, inputs);
    j["options"] = {{"every", o.every}, {"psnr_mse_floor", kPsnrMseFloor}, {"ssim", "skimage gaussian 11, sigma 1.5"},
                    {"ms_ssim", "pytorch_msssim 5 scales"}};
    json frames = json::array();
    for (const Row& r : rows)
      frames.push_back({{"frame", r.frame},
                        {"psnr_db", r.psnr},
                        {"psnr_valid_depth_db", r.has_valid ? json(r.psnr_valid) : json(nullptr)},
                        {"ssim", r.ssim},
                        {"ms_ssim", r.has_ms ? json(r.ms_ssim) : json(nullptr)}});
    j["result"] = {{"frames", rows.size()},
                   {"psnr_db", sp / n},
                   {"psnr_valid_depth_db", nv ? json(sv / nv) : json(nullptr)},
                   {"psnr_valid_depth_frames", nv},
                   {"ssim", ss / n},
                   {"ms_ssim", nm ? json(sm / nm) : json(nullptr)},
                   {"ms_ssim_frames", nm},
                   {"lpips", nullptr},
                   {"lpips_status", lpips},
                   {"per_frame", frames}};
    print_json(j);
    return kExitOk;
  }
  std::printf("Rendering: %s vs ground truth %s, %zu frames (every %d)\n\n", o.est_dir.c_str(), o.gt_dir.c_str(),
              rows.size(), o.every);
  std::printf("%s%12s%8s\n", pad("metric", 26).c_str(), "mean", "frames");
  std::printf("%s%12s%8zu\n", pad("PSNR [dB]", 26).c_str(), num(sp / n, 2).c_str(), rows.size());
  std::printf("%s%12s%8zu\n", pad("PSNR valid depth [dB]", 26).c_str(), nv ? num(sv / nv, 2).c_str() : "n/a", nv);
  std::printf("%s%12s%8zu\n", pad("SSIM", 26).c_str(), num(ss / n, 4).c_str(), rows.size());
  std::printf("%s%12s%8zu\n", pad("MS-SSIM", 26).c_str(), nm ? num(sm / nm, 4).c_str() : "n/a", nm);
  std::printf("%s%12s\n", pad("LPIPS", 26).c_str(), "n/a");
  std::printf("(LPIPS %s; PSNR capped at 100 dB; MS-SSIM needs both sides > 160 px)\n", lpips.c_str());
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------

CommandRegistrar reg({"eval", [](CLI::App& app) -> std::function<int()> {
  auto* sub = app.add_subcommand("eval", "score trajectories, meshes and renderings under named protocols");
  sub->require_subcommand(1);
  std::string protocols;
  for (const auto& n : protocol_names()) protocols += (protocols.empty() ? "" : "|") + n;

  auto traj = std::make_shared<TrajOptions>();
  auto* t = sub->add_subcommand("traj", "ATE and RPE of an estimated trajectory against ground truth");
  t->add_option("--gt", traj->gt, "ground-truth trajectory file")->required();
  t->add_option("--est", traj->est, "estimated trajectory file")->required();
  t->add_option("--gt-format", traj->gt_format, "tum|replica|kitti|auto (by values per line)")->capture_default_str();
  t->add_option("--est-format", traj->est_format, "tum|replica|kitti|auto")->capture_default_str();
  t->add_option("--align", traj->align, "se3|sim3|none")->capture_default_str();
  t->add_option("--assoc", traj->assoc, "index|tum|nearest|auto (tum when both have timestamps)")
      ->capture_default_str();
  t->add_option("--max-dt", traj->max_dt, "association tolerance in s (default tum 0.02, nearest 0.01)");
  t->add_option("--rpe-delta", traj->rpe_delta, "RPE frame distance")->capture_default_str()->check(CLI::PositiveNumber);
  t->add_flag("--json", traj->json, "print one JSON object to stdout");

  auto mesh = std::make_shared<MeshOptions>();
  auto* m = sub->add_subcommand("mesh", "accuracy, completion, completion ratio, Chamfer-L1, F-score of a mesh");
  m->add_option("--gt", mesh->gt, "ground-truth mesh (PLY)")->required();
  m->add_option("--rec", mesh->rec, "reconstructed mesh (PLY)")->required();
  m->add_option("--protocol", mesh->protocol, protocols)->capture_default_str();
  m->add_option("--data", mesh->data, "dataset folder: ground-truth poses, intrinsics and sensor depth for culling");
  m->add_option("--dataset", mesh->dataset_type, "replica|tum|scannet|synthetic|auto")->capture_default_str();
  m->add_option("--traj", mesh->traj, "ground-truth poses for culling (instead of --data)");
  m->add_option("--traj-format", mesh->traj_format, "tum|replica|kitti|auto")->capture_default_str();
  m->add_option("--cam", mesh->cam, "cam.json with width height fx fy cx cy (with --traj)");
  m->add_option("--virtual-cams", mesh->virtual_cams, "extra observation-only cameras, one 4x4 per line");
  m->add_option("--culling", mesh->culling, "override: none|frustum|occlusion|virtual-cams|sensor-depth");
  m->add_option("--samples", mesh->samples, "surface samples per mesh (protocol default)");
  m->add_option("--seed", mesh->seed, "sampling seed (default 0)");
  m->add_flag("--no-icp", mesh->no_icp, "do not ICP-align the reconstruction first");
  m->add_option("--set", mesh->overrides, "protocol override key.path=value (repeatable), see docs/evaluation.md");
  m->add_option("--save-culled", mesh->save_culled, "write gt_culled.ply and rec_culled.ply to this folder");
  m->add_flag("--json", mesh->json, "print one JSON object to stdout");

  auto depth = std::make_shared<DepthOptions>();
  auto* d = sub->add_subcommand("depth-l1", "Depth L1 between two meshes from seeded virtual views");
  d->add_option("--gt", depth->gt, "ground-truth mesh (PLY)")->required();
  d->add_option("--rec", depth->rec, "reconstructed mesh (PLY)")->required();
  d->add_option("--protocol", depth->protocol, protocols)->capture_default_str();
  d->add_option("--views", depth->views, "number of virtual views (protocol default)");
  d->add_option("--seed", depth->seed, "view sampling seed (default 0)");
  d->add_option("--poses-in", depth->poses_in, "read the views from this file (one 4x4 per line)");
  d->add_option("--poses-out", depth->poses_out, "write the views used to this file");
  d->add_option("--variant", depth->variant, "all-pixels|gt-valid (protocol default)");
  d->add_option("--unseen", depth->unseen, "points (x y z lines or PLY) no view may see");
  d->add_flag("--no-icp", depth->no_icp, "do not ICP-align the reconstruction first");
  d->add_option("--set", depth->overrides, "protocol override key.path=value (repeatable)");
  d->add_flag("--json", depth->json, "print one JSON object to stdout");

  auto render = std::make_shared<RenderOptions>();
  auto* r = sub->add_subcommand("render", "PSNR, SSIM, MS-SSIM of rendered images, paired by frame number");
  r->add_option("--gt-dir", render->gt_dir, "ground-truth images (names with 'depth' are depth maps)")->required();
  r->add_option("--est-dir", render->est_dir, "rendered images")->required();
  r->add_option("--every", render->every, "use frames whose number is a multiple of N")->capture_default_str();
  r->add_flag("--json", render->json, "print one JSON object to stdout");

  return [=]() -> int {
    if (t->parsed()) return run_traj(*traj);
    if (m->parsed()) return run_mesh(*mesh);
    if (d->parsed()) return run_depth(*depth);
    if (r->parsed()) return run_render(*render);
    return kExitUsage;
  };
}, /*order=*/40});

}  // namespace
}  // namespace unislam::app
