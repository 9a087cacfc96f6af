// Dataset type names and option validation (messages name the field and the accepted range).
#include "datasets/dataset_options.h"

#include <cmath>

namespace unislam {

bool parse_dataset_type(const std::string& name, DatasetType* out) {
  if (name == "replica") *out = DatasetType::kReplica;
  else if (name == "tum") *out = DatasetType::kTum;
  else if (name == "scannet") *out = DatasetType::kScanNet;
  else if (name == "synthetic") *out = DatasetType::kSynthetic;
  else return false;
  return true;
}

std::string to_string(DatasetType type) {
  switch (type) {
    case DatasetType::kReplica: return "replica";
    case DatasetType::kTum: return "tum";
    case DatasetType::kScanNet: return "scannet";
    case DatasetType::kSynthetic: return "synthetic";
  }
  return "?";
}

Status DatasetOptions::Check() const {
  auto bad = [](const std::string& field, const std::string& what) {
    return Status::Error("dataset option " + field + ": " + what);
  };
  if (depth_scale && !(std::isfinite(*depth_scale) && *depth_scale > 0))
    return bad("depth_scale", "expected a positive number of raw units per metre, got " +
                                  std::to_string(*depth_scale));
  if (intrinsics) {
    const std::string e = intrinsics->Check().message();
    if (!e.empty()) return bad("intrinsics", e);
  }
  if (resize_width < 0 || resize_height < 0 || (resize_width == 0) != (resize_height == 0))
    return bad("resize", "expected both width and height > 0 (or both 0 = native size), got " +
                             std::to_string(resize_width) + "x" + std::to_string(resize_height));
  if (crop_edge < 0) return bad("crop_edge", "expected >= 0, got " + std::to_string(crop_edge));
  if (!(std::isfinite(tum_max_time_diff_s) && tum_max_time_diff_s > 0))
    return bad("tum_max_time_diff_s", "expected a positive number of seconds, got " +
                                          std::to_string(tum_max_time_diff_s));
  if (stride < 1) return bad("stride", "expected >= 1 (1 = every frame), got " + std::to_string(stride));
  if (max_frames < 0) return bad("max_frames", "expected >= 0 (0 = all), got " + std::to_string(max_frames));
  if (prefetch_frames < 0 || prefetch_frames > 64)
    return bad("prefetch_frames", "expected 0 (off) to 64, got " + std::to_string(prefetch_frames));
  return Status::Ok();
}

}  // namespace unislam
