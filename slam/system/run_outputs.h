// The files a run leaves besides its statistics and checkpoint (docs/slam.md, "The run
// directory"): trajectories, the mesh, and renders of frames. Internal to unislam_system.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/frame.h"
#include "core/se3.h"
#include "core/status.h"
#include "datasets/frame_source.h"
#include "slam/field/scene_field.h"
#include "slam/mesh/marching_cubes.h"
#include "slam/mesh/observed_space.h"
#include "slam/render/renderer.h"

namespace unislam::detail {

// traj.txt (Replica format), traj_kitti.txt (KITTI format: its top three rows, what evo reads)
// and traj_tum.txt (TUM format, with the dataset's timestamps) in `out_dir`: pose i is frame i's
// camera-to-world.
Status write_trajectories(const std::string& out_dir, const FrameSource& source, const std::vector<SE3d>& poses);

// `path` (PLY): marching cubes of the geometry field over `bounds` ([xmin, xmax, ymin, ymax,
// zmin, zmax]) with `voxel_m` cells, vertex colours from the appearance field. With `observed`,
// only space it contains is queried and meshed (a grid point outside is no value, so no cell
// touching it yields a vertex). An empty mesh is a warning and writes nothing.
Status write_mesh(const std::string& path, const field::SceneField<float>& field, const std::vector<double>& bounds,
                  double voxel_m, const ObservedSpace* observed = nullptr, MarchingCubesStats* stats = nullptr);

// The renders of frame `frame` under `dir` (color/, compare/, depth/, uncertainty/, exr/).
Status write_renders(const std::string& dir, int frame, const RgbdFrame& input, const render::RenderedImage& img);

// The process's peak resident memory so far.
int64_t peak_rss_bytes();

}  // namespace unislam::detail
