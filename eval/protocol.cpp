// Protocol presets and their JSON form (the same form is recorded in every result file).
#include "eval/protocol.h"

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <nlohmann/json.hpp>

namespace unislam::eval {

using nlohmann::json;

std::vector<std::string> protocol_names() { return {"nice-slam", "co-slam", "uni-slam"}; }

Result<EvalProtocol> protocol_preset(const std::string& name) {
  EvalProtocol p;
  p.name = name;
  if (name == "nice-slam") {
    // NICE-SLAM eval_recon.py + cull_mesh.py: frustum over all GT poses, 200k samples, 5 cm.
    p.culling.mode = CullingMode::kFrustum;
    p.culling.frame_stride = 1;
    p.samples = 200000;
    p.metrics.completion_ratio_thresholds_m = {0.05};
    p.depth_l1.views = 1000;
    p.depth_l1.variant = DepthL1Variant::kAllPixels;
  } else if (name == "co-slam") {
    // Co-SLAM neural_slam_eval (Neural-RGBD culling): occlusion, every 2nd pose, eps 3 cm,
    // pyrender's pixel convention, 200k samples, 5 cm, Depth L1 over valid GT pixels.
    p.culling.mode = CullingMode::kOcclusion;
    p.culling.frame_stride = 2;
    p.culling.occlusion_eps_m = 0.03;
    p.culling.pixel_offset = 0.5f;
    p.samples = 200000;
    p.metrics.completion_ratio_thresholds_m = {0.05};
    p.depth_l1.views = 1000;
    p.depth_l1.variant = DepthL1Variant::kGtValid;
  } else if (name == "uni-slam") {
    // Uni-SLAM (ESLAM's scripts): sensor-depth culling, 450k samples, 1/3/5 cm, 100 views.
    p.culling.mode = CullingMode::kSensorDepth;
    p.culling.frame_stride = 1;
    p.culling.sensor_depth_margin_m = 0.06;
    p.samples = 450000;
    p.metrics.completion_ratio_thresholds_m = {0.01, 0.03, 0.05};
    p.depth_l1.views = 100;
    p.depth_l1.variant = DepthL1Variant::kAllPixels;
  } else {
    std::string names;
    for (const auto& n : protocol_names()) names += (names.empty() ? "" : ", ") + n;
    return Status::Error("unknown protocol '" + name + "'; expected one of " + names);
  }
  p.icp = true;
  p.metrics.fscore_threshold_m = 0.05;
  p.trajectory.alignment = Alignment::kSE3;
  p.trajectory.association.method = AssociationMethod::kIndex;
  p.render_every = 5;
  return p;
}

namespace {
json vec3(const Vec3d& v) { return json::array({v.x(), v.y(), v.z()}); }
// The shortest decimal that reads back as the same float (0.01f prints as 0.01, not 0.0099999998).
double short_double(float f) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), f);
  return std::strtod(std::string(buf, r.ptr).c_str(), nullptr);
}
}  // namespace

json to_json(const EvalProtocol& p) {
  const auto& c = p.culling;
  const auto& d = p.depth_l1;
  const auto& t = p.trajectory;
  return json{
      {"name", p.name},
      {"seed", p.seed},
      {"culling",
       {{"mode", to_string(c.mode)},
        {"frame_stride", c.frame_stride},
        {"frustum_min_z_m", c.frustum_min_z_m},
        {"occlusion_eps_m", c.occlusion_eps_m},
        {"sensor_depth_margin_m", c.sensor_depth_margin_m},
        {"pixel_offset", short_double(c.pixel_offset)},
        {"near_m", short_double(c.near_m)},
        {"far_m", short_double(c.far_m)},
        {"subdivide_max_edge_m", c.subdivide_max_edge_m}}},
      {"samples", p.samples},
      {"completion_ratio_thresholds_m", p.metrics.completion_ratio_thresholds_m},
      {"fscore_threshold_m", p.metrics.fscore_threshold_m},
      {"icp", p.icp},
      {"icp_options",
       {{"max_correspondence_m", p.icp_options.max_correspondence_m},
        {"max_iterations", p.icp_options.max_iterations},
        {"relative_fitness", p.icp_options.relative_fitness},
        {"relative_rmse", p.icp_options.relative_rmse}}},
      {"depth_l1",
       {{"views", d.views},
        {"width", d.width},
        {"height", d.height},
        {"focal_px", d.focal_px},
        {"principal_px", d.principal_px},
        {"extent_scale", vec3(d.extent_scale)},
        {"origin_shift_m", vec3(d.origin_shift_m)},
        {"up_hint", vec3(d.up_hint)},
        {"target_range_m", d.target_range_m},
        {"variant", to_string(d.variant)},
        {"gt_valid_max_m", d.gt_valid_max_m},
        {"gt_valid_min_pixels", d.gt_valid_min_pixels},
        {"near_m", short_double(d.near_m)},
        {"far_m", short_double(d.far_m)},
        {"use_unseen", d.use_unseen},
        {"max_rejections", d.max_rejections}}},
      {"trajectory",
       {{"association", to_string(t.association.method)},
        {"max_difference_s", t.association.effective_max_difference()},
        {"est_time_offset_s", t.association.est_time_offset_s},
        {"alignment", to_string(t.alignment)},
        {"rpe_delta", t.rpe_delta},
        {"rpe_delta_unit", to_string(t.rpe_delta_unit)}}},
      {"render_every", p.render_every}};
}

namespace {
Status check_keys(const json& j, const std::vector<std::string>& known, const std::string& prefix) {
  if (!j.is_object()) return Status::Error("protocol: '" + prefix + "' must be an object");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (std::find(known.begin(), known.end(), it.key()) == known.end())
      return Status::Error("protocol: unknown key '" + prefix + it.key() + "'");
  return Status::Ok();
}

Vec3d read_vec3(const json& j) { return Vec3d(j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()); }
}  // namespace

Result<EvalProtocol> protocol_from_json(const json& j) {
  EvalProtocol p;
  try {
    Status st = check_keys(j, {"name", "seed", "culling", "samples", "completion_ratio_thresholds_m",
                               "fscore_threshold_m", "icp", "icp_options", "depth_l1", "trajectory", "render_every"},
                           "");
    if (!st.ok()) return st;
    if (j.contains("name")) p.name = j["name"].get<std::string>();
    if (j.contains("seed")) p.seed = j["seed"].get<uint64_t>();
    if (j.contains("samples")) p.samples = j["samples"].get<size_t>();
    if (j.contains("completion_ratio_thresholds_m"))
      p.metrics.completion_ratio_thresholds_m = j["completion_ratio_thresholds_m"].get<std::vector<double>>();
    if (j.contains("fscore_threshold_m")) p.metrics.fscore_threshold_m = j["fscore_threshold_m"].get<double>();
    if (j.contains("icp")) p.icp = j["icp"].get<bool>();
    if (j.contains("render_every")) p.render_every = j["render_every"].get<int>();
    if (j.contains("culling")) {
      const json& c = j["culling"];
      st = check_keys(c, {"mode", "frame_stride", "frustum_min_z_m", "occlusion_eps_m", "sensor_depth_margin_m",
                          "pixel_offset", "near_m", "far_m", "subdivide_max_edge_m"},
                      "culling.");
      if (!st.ok()) return st;
      if (c.contains("mode") && !parse_culling_mode(c["mode"].get<std::string>(), &p.culling.mode))
        return Status::Error("protocol: culling.mode '" + c["mode"].get<std::string>() +
                             "' is not none|frustum|occlusion|virtual-cams|sensor-depth");
      if (c.contains("frame_stride")) p.culling.frame_stride = c["frame_stride"].get<int>();
      if (c.contains("frustum_min_z_m")) p.culling.frustum_min_z_m = c["frustum_min_z_m"].get<double>();
      if (c.contains("occlusion_eps_m")) p.culling.occlusion_eps_m = c["occlusion_eps_m"].get<double>();
      if (c.contains("sensor_depth_margin_m")) p.culling.sensor_depth_margin_m = c["sensor_depth_margin_m"].get<double>();
      if (c.contains("pixel_offset")) p.culling.pixel_offset = c["pixel_offset"].get<float>();
      if (c.contains("near_m")) p.culling.near_m = c["near_m"].get<float>();
      if (c.contains("far_m")) p.culling.far_m = c["far_m"].get<float>();
      if (c.contains("subdivide_max_edge_m")) p.culling.subdivide_max_edge_m = c["subdivide_max_edge_m"].get<double>();
    }
    if (j.contains("icp_options")) {
      const json& c = j["icp_options"];
      st = check_keys(c, {"max_correspondence_m", "max_iterations", "relative_fitness", "relative_rmse"}, "icp_options.");
      if (!st.ok()) return st;
      if (c.contains("max_correspondence_m")) p.icp_options.max_correspondence_m = c["max_correspondence_m"].get<double>();
      if (c.contains("max_iterations")) p.icp_options.max_iterations = c["max_iterations"].get<int>();
      if (c.contains("relative_fitness")) p.icp_options.relative_fitness = c["relative_fitness"].get<double>();
      if (c.contains("relative_rmse")) p.icp_options.relative_rmse = c["relative_rmse"].get<double>();
    }
    if (j.contains("depth_l1")) {
      const json& c = j["depth_l1"];
      auto& d = p.depth_l1;
      st = check_keys(c, {"views", "width", "height", "focal_px", "principal_px", "extent_scale", "origin_shift_m",
                          "up_hint", "target_range_m", "variant", "gt_valid_max_m", "gt_valid_min_pixels", "near_m",
                          "far_m", "use_unseen", "max_rejections"},
                      "depth_l1.");
      if (!st.ok()) return st;
      if (c.contains("views")) d.views = c["views"].get<int>();
      if (c.contains("width")) d.width = c["width"].get<int>();
      if (c.contains("height")) d.height = c["height"].get<int>();
      if (c.contains("focal_px")) d.focal_px = c["focal_px"].get<double>();
      if (c.contains("principal_px")) d.principal_px = c["principal_px"].get<double>();
      if (c.contains("extent_scale")) d.extent_scale = read_vec3(c["extent_scale"]);
      if (c.contains("origin_shift_m")) d.origin_shift_m = read_vec3(c["origin_shift_m"]);
      if (c.contains("up_hint")) d.up_hint = read_vec3(c["up_hint"]);
      if (c.contains("target_range_m")) d.target_range_m = c["target_range_m"].get<double>();
      if (c.contains("variant") && !parse_depth_l1_variant(c["variant"].get<std::string>(), &d.variant))
        return Status::Error("protocol: depth_l1.variant must be all-pixels|gt-valid");
      if (c.contains("gt_valid_max_m")) d.gt_valid_max_m = c["gt_valid_max_m"].get<double>();
      if (c.contains("gt_valid_min_pixels")) d.gt_valid_min_pixels = c["gt_valid_min_pixels"].get<int>();
      if (c.contains("near_m")) d.near_m = c["near_m"].get<float>();
      if (c.contains("far_m")) d.far_m = c["far_m"].get<float>();
      if (c.contains("use_unseen")) d.use_unseen = c["use_unseen"].get<bool>();
      if (c.contains("max_rejections")) d.max_rejections = c["max_rejections"].get<int>();
    }
    if (j.contains("trajectory")) {
      const json& c = j["trajectory"];
      auto& t = p.trajectory;
      st = check_keys(c, {"association", "max_difference_s", "est_time_offset_s", "alignment", "rpe_delta", "rpe_delta_unit"},
                      "trajectory.");
      if (!st.ok()) return st;
      if (c.contains("association") && !parse_association_method(c["association"].get<std::string>(), &t.association.method))
        return Status::Error("protocol: trajectory.association must be index|tum|nearest");
      if (c.contains("max_difference_s")) t.association.max_difference_s = c["max_difference_s"].get<double>();
      if (c.contains("est_time_offset_s")) t.association.est_time_offset_s = c["est_time_offset_s"].get<double>();
      if (c.contains("alignment") && !parse_alignment(c["alignment"].get<std::string>(), &t.alignment))
        return Status::Error("protocol: trajectory.alignment must be se3|sim3|none");
      if (c.contains("rpe_delta")) t.rpe_delta = c["rpe_delta"].get<double>();
      if (c.contains("rpe_delta_unit") && !parse_rpe_delta_unit(c["rpe_delta_unit"].get<std::string>(), &t.rpe_delta_unit))
        return Status::Error("protocol: trajectory.rpe_delta_unit must be frames|metres|degrees");
    }
  } catch (const json::exception& e) {
    return Status::Error(std::string("protocol: wrong value type: ") + e.what());
  }
  if (Status c = p.Check(); !c.ok()) return Status::Error("protocol: " + c.message());
  return p;
}

Result<EvalProtocol> protocol_with_overrides(const std::string& name, const std::vector<std::string>& overrides) {
  auto p = protocol_preset(name);
  if (!p.ok()) return p.status();
  for (const auto& o : overrides) {
    const Status s = override_protocol(&*p, o);
    if (!s.ok()) return s;
  }
  return p;
}

Status override_protocol(EvalProtocol* p, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    return Status::Error("protocol override '" + assignment + "': expected key.path=value");
  const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  json j = to_json(*p);
  json* node = &j;
  size_t start = 0;
  while (true) {
    const size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!node->is_object() || !node->contains(part))
      return Status::Error("protocol override: unknown key '" + key + "'");
    node = &(*node)[part];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  json value = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) value = text;
  if (node->is_number() && !value.is_number())
    return Status::Error("protocol override: '" + key + "' needs a number, got '" + text + "'");
  if (node->is_boolean() && !value.is_boolean())
    return Status::Error("protocol override: '" + key + "' needs true|false, got '" + text + "'");
  if (node->is_array() && !value.is_array())
    return Status::Error("protocol override: '" + key + "' needs a JSON array, got '" + text + "'");
  *node = value;
  // A changed parameter makes this a variant of the named protocol; the name says so.
  auto parsed = protocol_from_json(j);
  if (!parsed.ok()) return parsed.status();
  *p = *parsed;
  return Status::Ok();
}

Status EvalProtocol::Check() const {
  if (samples == 0) return Status::Error("samples must be > 0");
  if (culling.frame_stride < 1) return Status::Error("culling.frame_stride must be >= 1");
  if (depth_l1.views < 1) return Status::Error("depth_l1.views must be >= 1");
  if (depth_l1.width < 1 || depth_l1.height < 1) return Status::Error("depth_l1 width/height must be >= 1");
  if (depth_l1.max_rejections < 0) return Status::Error("depth_l1.max_rejections must be >= 0");
  if (Status d = check_rpe_delta(trajectory.rpe_delta, trajectory.rpe_delta_unit); !d.ok())
    return Status::Error("trajectory.rpe_delta: " + d.message());
  if (render_every < 1) return Status::Error("render_every must be >= 1");
  if (icp_options.max_iterations < 0) return Status::Error("icp_options.max_iterations must be >= 0");
  for (double t : metrics.completion_ratio_thresholds_m)
    if (!(t > 0)) return Status::Error("completion_ratio_thresholds_m must be positive");
  return Status::Ok();
}

}  // namespace unislam::eval
