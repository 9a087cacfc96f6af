// Dataset factory and layout detection.
#include "datasets/dataset.h"

#include "datasets/replica.h"
#include "datasets/scannet.h"
#include "datasets/sequence_source.h"
#include "datasets/tum.h"

namespace unislam {
using namespace dataset_files;

Result<DatasetType> detect_dataset_type(const std::string& root) {
  if (!is_dir(root)) return error_at(root, "dataset folder not found");
  const bool results = is_dir(join_path(root, "results"));
  const bool rgb_txt = is_file(join_path(root, "rgb.txt"));
  // Our generator's output (Replica or TUM layout) carries its camera and mesh.
  if ((results || rgb_txt) && is_file(join_path(root, "cam.json")) && is_file(join_path(root, "mesh.ply")))
    return DatasetType::kSynthetic;
  if (rgb_txt) return DatasetType::kTum;
  for (const std::string& data : {root, join_path(root, "frames")})
    if (is_dir(join_path(data, "color")) && is_dir(join_path(data, "pose"))) return DatasetType::kScanNet;
  if (results && is_file(join_path(root, "traj.txt"))) return DatasetType::kReplica;
  return error_at(root, "cannot detect the dataset type (expected results/ or rgb.txt with cam.json + mesh.ply "
                        "for synthetic, rgb.txt for tum, color/ + pose/ (or frames/color/ + frames/pose/) "
                        "for scannet, results/ + traj.txt for replica); pass the type explicitly");
}

Result<std::unique_ptr<FrameSource>> open_dataset(const std::string& root, DatasetType type,
                                                  const DatasetOptions& options) {
  Status s = options.Check();
  if (!s) return s;
  switch (type) {
    case DatasetType::kReplica: return open_replica(root, options, /*synthetic=*/false);
    case DatasetType::kSynthetic:
      // The generator writes either layout; rgb.txt marks the TUM one.
      if (is_file(join_path(root, "rgb.txt"))) return open_tum(root, options, /*synthetic=*/true);
      return open_replica(root, options, /*synthetic=*/true);
    case DatasetType::kTum: return open_tum(root, options);
    case DatasetType::kScanNet: return open_scannet(root, options);
  }
  return Status::Error("unknown dataset type");
}

Result<std::unique_ptr<FrameSource>> open_dataset(const std::string& root, const std::string& type,
                                                  const DatasetOptions& options) {
  DatasetType t;
  if (type.empty() || type == "auto") {
    auto detected = detect_dataset_type(root);
    if (!detected) return detected.status();
    t = *detected;
  } else if (!parse_dataset_type(type, &t)) {
    return Status::Error("unknown dataset type '" + type + "' (expected replica, tum, scannet, synthetic or auto)");
  }
  return open_dataset(root, t, options);
}

}  // namespace unislam
