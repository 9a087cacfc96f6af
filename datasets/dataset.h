// Opening a dataset folder: type detection and the factory over all loaders.
#pragma once

#include <memory>
#include <string>

#include "datasets/dataset_options.h"
#include "datasets/frame_source.h"

namespace unislam {

// Detects the layout: tum (rgb.txt), scannet (color/ + pose/, or
// both under frames/ as NICE-SLAM keeps them), synthetic (results/ + cam.json +
// mesh.ply), replica (results/ + traj.txt), checked in this order. An error naming the folder
// and what was looked for otherwise.
Result<DatasetType> detect_dataset_type(const std::string& root);

// type: replica|tum|scannet|synthetic|auto. Options are validated first.
Result<std::unique_ptr<FrameSource>> open_dataset(const std::string& root, const std::string& type,
                                                  const DatasetOptions& options = {});
Result<std::unique_ptr<FrameSource>> open_dataset(const std::string& root, DatasetType type,
                                                  const DatasetOptions& options = {});

}  // namespace unislam
