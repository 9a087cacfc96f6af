// Opening a dataset folder: type detection and the factory over all loaders.
#pragma once

#include <memory>
#include <string>

#include "datasets/dataset_options.h"
#include "datasets/frame_source.h"

namespace unislam {

// Detects the layout, checked in this order: synthetic (results/ or rgb.txt, with cam.json and
// mesh.ply: our generator's output), tum (rgb.txt), scannet (color/ + pose/, or both under
// frames/ as NICE-SLAM keeps them), replica (results/ + traj.txt). An error naming the folder
// and what was looked for otherwise.
Result<DatasetType> detect_dataset_type(const std::string& root);

// type: replica|tum|scannet|synthetic|auto. Options are validated first.
Result<std::unique_ptr<FrameSource>> open_dataset(const std::string& root, const std::string& type,
                                                  const DatasetOptions& options = {});
Result<std::unique_ptr<FrameSource>> open_dataset(const std::string& root, DatasetType type,
                                                  const DatasetOptions& options = {});

}  // namespace unislam
