// The mapping.* section: BA strategy names, the mapping loss and range checks.
#include "slam/mapping/mapping_options.h"

#include <cmath>

namespace unislam {
namespace {
struct BaName {
  BaStrategy strategy;
  const char* name;
};
constexpr BaName kBaNames[] = {{BaStrategy::kNone, "none"},
                               {BaStrategy::kGlobal, "global"},
                               {BaStrategy::kLocal, "local"},
                               {BaStrategy::kGlobalLocal, "global+local"},
                               {BaStrategy::kGlobalLocalLlco, "global+local+llco"}};

Status positive(const char* key, double v) {
  if (v > 0 && std::isfinite(v)) return Status::Ok();
  return Status::Error(std::string("option '") + key + "' must be positive, got " + std::to_string(v));
}
Status non_negative(const char* key, double v) {
  if (v >= 0 && std::isfinite(v)) return Status::Ok();
  return Status::Error(std::string("option '") + key + "' must be >= 0, got " + std::to_string(v));
}
}  // namespace

const char* to_string(BaStrategy s) {
  for (const auto& n : kBaNames)
    if (n.strategy == s) return n.name;
  return "?";
}

Result<BaStrategy> parse_ba_strategy(const std::string& name) {
  for (const auto& n : kBaNames)
    if (name == n.name) return n.strategy;
  return Status::Error("option 'mapping.ba' must be one of none, global, local, global+local, global+local+llco; got '" +
                       name + "'");
}

const char* to_string(FieldOptimizerMode m) { return m == FieldOptimizerMode::kPerCall ? "per_call" : "persistent"; }

Result<FieldOptimizerMode> parse_field_optimizer_mode(const std::string& name) {
  if (name == "persistent") return FieldOptimizerMode::kPersistent;
  if (name == "per_call") return FieldOptimizerMode::kPerCall;
  return Status::Error("option 'mapping.field_optimizer' must be persistent or per_call; got '" + name + "'");
}

render::LossConfig MappingOptions::loss(const render::RenderOptions& render) const {
  render::LossConfig c = render::LossConfig::mapping();
  c.pixel_uncertainty_threshold = render.pixel_uncertainty_threshold;
  c.weights = weights;
  c.reweight = reweight;
  c.rgb_weight_without_depth = rgb_weight_without_depth;
  return c;
}

Status MappingOptions::Check() const {
  for (const Status& s :
       {positive("mapping.every", every), positive("mapping.rays", rays), non_negative("mapping.iterations", iterations),
        non_negative("mapping.first_frame_iterations", first_frame_iterations),
        non_negative("mapping.lr_grid", lr_grid), non_negative("mapping.lr_decoder", lr_decoder),
        non_negative("mapping.lr_pose", lr_pose), non_negative("mapping.moving_margin_m", moving_margin_m), positive("mapping.uncertainty_threshold", uncertainty_threshold),
        positive("mapping.local_window", local_window),
        positive("mapping.local_iteration_factor", local_iteration_factor),
        non_negative("mapping.loop_min_gap_frames", loop_min_gap_frames),
        non_negative("mapping.local_ba_cooldown_frames", local_ba_cooldown_frames),
        non_negative("mapping.llco_cooldown_frames", llco_cooldown_frames)})
    if (!s.ok()) return s;
  if (!(keyframe_pixel_fraction > 0 && keyframe_pixel_fraction <= 1))
    return Status::Error("option 'mapping.keyframe_pixel_fraction' must be in (0, 1]");
  if (!(unmapped_fraction >= 0 && unmapped_fraction <= 1))
    return Status::Error("option 'mapping.unmapped_fraction' must be in [0, 1]");
  if (!(loop_threshold > 0 && loop_threshold <= 1))
    return Status::Error("option 'mapping.loop_threshold' must be in (0, 1]");
  if (Status s = covisibility.Check(); !s.ok()) return s;
  if (Status s = loss(render::RenderOptions{}).Check(); !s.ok()) return Status::Error("mapping." + s.message());
  return Status::Ok();
}

}  // namespace unislam
