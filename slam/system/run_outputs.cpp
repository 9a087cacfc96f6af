// Trajectories, mesh and renders of a run (see run_outputs.h).
#include "slam/system/run_outputs.h"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/image_io.h"
#include "core/log.h"
#include "core/trajectory.h"
#include "slam/mesh/marching_cubes.h"

namespace unislam::detail {

Status write_trajectories(const std::string& out_dir, const FrameSource& source, const std::vector<SE3d>& poses) {
  Trajectory traj;
  for (size_t i = 0; i < poses.size(); ++i) traj.push_back(source.timestamp(i), poses[i]);
  Status s = write_trajectory(out_dir + "/traj.txt", traj, TrajectoryFormat::kReplica);
  if (!s) return s;
  if (!(s = write_trajectory(out_dir + "/traj_kitti.txt", traj, TrajectoryFormat::kKitti))) return s;
  traj.has_timestamps = true;
  return write_trajectory(out_dir + "/traj_tum.txt", traj, TrajectoryFormat::kTum);
}

Status write_mesh(const std::string& path, const field::SceneField<float>& f, const std::vector<double>& b,
                  double voxel_m, const ObservedSpace* observed, MarchingCubesStats* stats) {
  MarchingCubesOptions mo;
  mo.voxel_m = voxel_m;
  // The field takes coordinates as three planes; marching cubes hands out interleaved points.
  std::vector<float> sx, sy, sz;
  auto split = [&](const float* xyz, size_t n) {
    sx.resize(n);
    sy.resize(n);
    sz.resize(n);
    for (size_t k = 0; k < n; ++k) {
      sx[k] = xyz[3 * k];
      sy[k] = xyz[3 * k + 1];
      sz[k] = xyz[3 * k + 2];
    }
  };
  SdfBatchFn sdf = [&](const float* xyz, size_t n, float* out) {
    split(xyz, n);
    f.query_sdf(sx.data(), sy.data(), sz.data(), static_cast<int64_t>(n), out);
  };
  if (observed) mo.within = [observed](const float* xyz, size_t n, uint8_t* in) { observed->contains(xyz, n, in); };
  std::vector<float> rgb_planar;
  ColorBatchFn color = [&](const float* xyz, size_t n, float* rgb) {
    split(xyz, n);
    rgb_planar.resize(3 * n);
    f.query_color(sx.data(), sy.data(), sz.data(), static_cast<int64_t>(n), rgb_planar.data());
    for (size_t k = 0; k < n; ++k)
      for (int c = 0; c < 3; ++c) rgb[3 * k + c] = rgb_planar[c * n + k];
  };
  MarchingCubesStats ms;
  const TriangleMesh mesh = marching_cubes(Vec3d(b[0], b[2], b[4]), Vec3d(b[1], b[3], b[5]), sdf, &color, mo, &ms);
  if (stats) *stats = ms;
  if (mesh.faces.empty()) {
    log_warning("the reconstructed mesh is empty");
    return Status::Ok();
  }
  return write_ply(path, mesh);
}

// renders/color/frameNNNNNN.png is the rendered colour alone (what `unislam eval render` pairs
// with the dataset's frames by number); compare/ puts it beside the input for people, depth/
// the rendered depth beside the input depth (jet, 0 to the input's largest depth);
// uncertainty/ is the pixel uncertainty (1 - p)^2 in [0, 1]; exr/ holds the float maps.
Status write_renders(const std::string& dir, int frame, const RgbdFrame& input, const render::RenderedImage& img) {
  char name[32];
  std::snprintf(name, sizeof(name), "frame%06d", frame);
  Status s = write_rgb8(dir + "/color/" + name + ".png", to_u8_rgb(img.rgb));
  if (!s) return s;
  ImageF side(img.rgb.width * 2, img.rgb.height, 3);
  for (int y = 0; y < img.rgb.height; ++y)
    for (int x = 0; x < img.rgb.width; ++x)
      for (int c = 0; c < 3; ++c) {
        side.at(x, y, c) = img.rgb.at(x, y, c);
        side.at(x + img.rgb.width, y, c) = input.color.at(x, y, c);
      }
  if (!(s = write_rgb8(dir + "/compare/" + name + ".png", to_u8_rgb(side)))) return s;
  // Rendered depth beside the input depth, one colour scale [0, the input's largest depth].
  float max_depth = 0;
  for (float d : input.depth_m.data)
    if (std::isfinite(d)) max_depth = std::max(max_depth, d);
  ImageF depths(img.depth.width * 2, img.depth.height, 1);
  for (int y = 0; y < img.depth.height; ++y)
    for (int x = 0; x < img.depth.width; ++x) {
      depths.at(x, y) = img.depth.at(x, y);
      depths.at(x + img.depth.width, y) = input.depth_m.at(x, y);
    }
  if (!(s = write_rgb8(dir + "/depth/" + name + ".png", colorize(depths, 0.0f, max_depth > 0 ? max_depth : 1.0f))))
    return s;
  ImageF unc(img.uncertainty.width, img.uncertainty.height, 3);
  for (size_t i = 0; i < img.uncertainty.data.size(); ++i)
    for (int c = 0; c < 3; ++c) unc.data[3 * i + c] = std::clamp(img.uncertainty.data[i], 0.0f, 1.0f);
  if (!(s = write_rgb8(dir + "/uncertainty/" + name + ".png", to_u8_rgb(unc)))) return s;
  const std::string exr = dir + "/exr/" + name;
  if (!(s = write_exr(exr + "_rgb.exr", img.rgb))) return s;
  if (!(s = write_exr(exr + "_depth.exr", img.depth))) return s;
  if (!(s = write_exr(exr + "_uncertainty.exr", img.uncertainty))) return s;
  return write_exr(exr + "_depth_std.exr", img.depth_std);
}

int64_t peak_rss_bytes() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<int64_t>(ru.ru_maxrss) * 1024;
}

}  // namespace unislam::detail
