// Culling rules of docs/evaluation.md on the core ray caster; vertex-parallel per camera.
#include "eval/culling.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "core/parallel.h"
#include "core/raycaster.h"
#include "eval/mesh_ops.h"

namespace unislam::eval {

bool parse_culling_mode(const std::string& name, CullingMode* out) {
  if (name == "none") *out = CullingMode::kNone;
  else if (name == "frustum") *out = CullingMode::kFrustum;
  else if (name == "occlusion") *out = CullingMode::kOcclusion;
  else if (name == "virtual-cams") *out = CullingMode::kVirtualCams;
  else if (name == "sensor-depth") *out = CullingMode::kSensorDepth;
  else return false;
  return true;
}

std::string to_string(CullingMode m) {
  switch (m) {
    case CullingMode::kNone: return "none";
    case CullingMode::kFrustum: return "frustum";
    case CullingMode::kOcclusion: return "occlusion";
    case CullingMode::kVirtualCams: return "virtual-cams";
    case CullingMode::kSensorDepth: return "sensor-depth";
  }
  return "?";
}

namespace {

constexpr int64_t kVertexGrain = 8192;

struct CamFrame {
  Mat3d cam_from_world;
  Vec3d origin;
  Vec3d to_cam(const Vec3f& p) const { return cam_from_world * (p.cast<double>() - origin); }
};
CamFrame cam_frame(const SE3d& world_from_cam) {
  return {world_from_cam.linear().transpose(), world_from_cam.translation()};
}

// NICE-SLAM's frustum rule (strict bounds, z >= min_z).
inline bool frustum_seen(const PinholeCamera& k, const Vec3d& pc, double min_z, double* u, double* v) {
  if (!(pc.z() >= min_z)) return false;
  *u = k.fx * pc.x() / pc.z() + k.cx;
  *v = k.fy * pc.y() / pc.z() + k.cy;
  return *u > 0 && *u < k.width && *v > 0 && *v < k.height;
}

// torch grid_sample(align_corners=True, padding_mode='zeros') at pixel coordinates (u, v).
inline double bilinear_zero_padded(const DepthImage& d, double u, double v) {
  const double x0f = std::floor(u), y0f = std::floor(v);
  const int x0 = static_cast<int>(x0f), y0 = static_cast<int>(y0f);
  const double wx = u - x0f, wy = v - y0f;
  auto at = [&](int x, int y) -> double {
    if (x < 0 || y < 0 || x >= d.width || y >= d.height) return 0.0;
    return d.at(x, y);
  };
  return (1 - wy) * ((1 - wx) * at(x0, y0) + wx * at(x0 + 1, y0)) +
         wy * ((1 - wx) * at(x0, y0 + 1) + wx * at(x0 + 1, y0 + 1));
}

Status visibility_frustum(const TriangleMesh& mesh, const CullingCameras& cams, const CullingOptions& opt,
                          VertexVisibility* vis) {
  std::vector<CamFrame> frames;
  for (size_t k = 0; k < cams.world_from_cam.size(); k += opt.frame_stride) frames.push_back(cam_frame(cams.world_from_cam[k]));
  const size_t n = mesh.vertices.size();
  std::vector<uint64_t> proj(parallel_chunk_count(0, n, kVertexGrain), 0);
  parallel_for(0, n, kVertexGrain, [&](int64_t lo, int64_t hi, int64_t chunk) {
    uint64_t count = 0;
    for (int64_t i = lo; i < hi; ++i) {
      for (const CamFrame& f : frames) {
        ++count;
        double u, v;
        if (frustum_seen(cams.camera, f.to_cam(mesh.vertices[i]), opt.frustum_min_z_m, &u, &v)) {
          vis->in_frustum[i] = 1;
          break;
        }
      }
    }
    proj[chunk] = count;
  });
  for (uint64_t c : proj) vis->projections += c;
  vis->observed = vis->in_frustum;
  return Status::Ok();
}

Status visibility_sensor_depth(const TriangleMesh& mesh, const CullingCameras& cams, const CullingOptions& opt,
                               VertexVisibility* vis) {
  if (!cams.sensor_depth) return Status::Error("sensor-depth culling needs the dataset's depth images");
  const size_t n = mesh.vertices.size();
  const PinholeCamera& k = cams.camera;
  for (size_t f = 0; f < cams.world_from_cam.size(); f += opt.frame_stride) {
    auto depth = cams.sensor_depth(f);
    if (!depth.ok()) return depth.status();
    if (depth->width != k.width || depth->height != k.height)
      return Status::Error("sensor depth of frame " + std::to_string(f) + " is " + std::to_string(depth->width) + "x" +
                           std::to_string(depth->height) + ", expected the camera's " + std::to_string(k.width) +
                           "x" + std::to_string(k.height));
    const CamFrame cf = cam_frame(cams.world_from_cam[f]);
    const DepthImage& d = *depth;
    parallel_for(0, n, kVertexGrain, [&](int64_t lo, int64_t hi, int64_t) {
      for (int64_t i = lo; i < hi; ++i) {
        if (vis->in_frustum[i]) continue;
        const Vec3d pc = cf.to_cam(mesh.vertices[i]);
        double u, v;
        if (!frustum_seen(k, pc, opt.frustum_min_z_m, &u, &v)) continue;
        if (pc.z() <= bilinear_zero_padded(d, u, v) + opt.sensor_depth_margin_m) vis->in_frustum[i] = 1;
      }
    });
    vis->projections += n;
  }
  vis->observed = vis->in_frustum;
  return Status::Ok();
}

// One camera of the occlusion rule. Real cameras set in_frustum; every camera may set observed.
void occlusion_camera(const TriangleMesh& mesh, const RayCaster& rc, const PinholeCamera& k, const SE3d& world_from_cam,
                      bool real, const CullingOptions& opt, VertexVisibility* vis, std::vector<int32_t>& vert_pixel,
                      std::vector<float>& vert_z, std::vector<uint8_t>& need, std::vector<float>& depth) {
  const size_t n = mesh.vertices.size();
  const int w = k.width, h = k.height;
  const CamFrame cf = cam_frame(world_from_cam);
  parallel_for(0, n, kVertexGrain, [&](int64_t lo, int64_t hi, int64_t) {
    for (int64_t i = lo; i < hi; ++i) {
      vert_pixel[i] = -1;
      // Nothing left to learn from this vertex in this camera.
      if (vis->observed[i] && (!real || vis->in_frustum[i])) continue;
      const Vec3d pc = cf.to_cam(mesh.vertices[i]);
      if (!(pc.z() > 0)) continue;
      const double u = k.fx * pc.x() / pc.z() + k.cx, v = k.fy * pc.y() / pc.z() + k.cy;
      if (!(u >= 0 && u <= w - 1 && v >= 0 && v <= h - 1)) continue;
      if (real) vis->in_frustum[i] = 1;
      if (vis->observed[i]) continue;
      const int32_t pix = static_cast<int32_t>(std::floor(v)) * w + static_cast<int32_t>(std::floor(u));
      vert_pixel[i] = pix;
      vert_z[i] = static_cast<float>(pc.z());
      std::atomic_ref<uint8_t>(need[pix]).store(1, std::memory_order_relaxed);
    }
  });
  vis->projections += n;
  std::vector<int32_t> pixels;
  for (int32_t p = 0; p < w * h; ++p)
    if (need[p]) pixels.push_back(p);
  if (pixels.empty()) return;
  CameraRenderOptions ro;
  ro.near_m = opt.near_m;
  ro.far_m = opt.far_m;
  ro.pixel_offset = opt.pixel_offset;
  if (pixels.size() > opt.full_render_fraction * w * h) {
    const CameraRender r = rc.render(k, world_from_cam, ro);
    for (int32_t p : pixels) depth[p] = r.depth_m.data[p];
    vis->rays_cast += static_cast<uint64_t>(w) * h;
  } else {
    // The same rays RayCaster::render builds for these pixels (float direction, z = 1).
    const Eigen::Matrix3f r = world_from_cam.linear().cast<float>();
    const Vec3f o = world_from_cam.translation().cast<float>();
    std::vector<Ray> rays(pixels.size());
    for (size_t q = 0; q < pixels.size(); ++q) {
      const double u = pixels[q] % w + ro.pixel_offset, v = pixels[q] / w + ro.pixel_offset;
      const Vec3f d(static_cast<float>((u - k.cx) / k.fx), static_cast<float>((v - k.cy) / k.fy), 1.0f);
      rays[q].origin = o;
      rays[q].direction = r * d;
      rays[q].t_near = ro.near_m;
      rays[q].t_far = ro.far_m;
    }
    std::vector<RayHit> hits(rays.size());
    rc.cast(rays.data(), rays.size(), hits.data());
    for (size_t q = 0; q < pixels.size(); ++q) depth[pixels[q]] = hits[q].hit() ? hits[q].t : 0.0f;
    vis->rays_cast += rays.size();
  }
  parallel_for(0, n, kVertexGrain, [&](int64_t lo, int64_t hi, int64_t) {
    for (int64_t i = lo; i < hi; ++i) {
      const int32_t pix = vert_pixel[i];
      if (pix < 0) continue;
      if (static_cast<double>(vert_z[i]) < static_cast<double>(depth[pix]) + opt.occlusion_eps_m) vis->observed[i] = 1;
    }
  });
  for (int32_t p : pixels) need[p] = 0;
}

Status visibility_occlusion(const TriangleMesh& mesh, const CullingCameras& cams, const CullingOptions& opt,
                            VertexVisibility* vis) {
  const RayCaster rc(mesh);
  const size_t n = mesh.vertices.size();
  const PinholeCamera& k = cams.camera;
  std::vector<int32_t> vert_pixel(n, -1);
  std::vector<float> vert_z(n, 0.0f), depth(static_cast<size_t>(k.width) * k.height, 0.0f);
  std::vector<uint8_t> need(static_cast<size_t>(k.width) * k.height, 0);
  for (size_t f = 0; f < cams.world_from_cam.size(); f += opt.frame_stride)
    occlusion_camera(mesh, rc, k, cams.world_from_cam[f], true, opt, vis, vert_pixel, vert_z, need, depth);
  if (opt.mode == CullingMode::kVirtualCams)
    for (const SE3d& pose : cams.virtual_world_from_cam)
      occlusion_camera(mesh, rc, k, pose, false, opt, vis, vert_pixel, vert_z, need, depth);
  return Status::Ok();
}

}  // namespace

Result<VertexVisibility> vertex_visibility(const TriangleMesh& mesh, const CullingCameras& cams,
                                           const CullingOptions& opt) {
  const std::string problem = mesh.Check().message();
  if (!problem.empty()) return Status::Error("cannot cull the mesh: " + problem);
  if (opt.frame_stride < 1) return Status::Error("culling frame stride must be >= 1");
  if (opt.mode != CullingMode::kNone) {
    PinholeCamera k = cams.camera;
    k.distortion = Distortion();
    const std::string cam_problem = k.Check().message();
    if (!cam_problem.empty()) return Status::Error("culling camera: " + cam_problem);
    if (cams.world_from_cam.empty()) return Status::Error("culling needs at least one camera pose");
    for (size_t f = 0; f < cams.world_from_cam.size(); ++f)
      if (!is_finite(cams.world_from_cam[f]))
        return Status::Error("culling pose " + std::to_string(f) + " is not finite (drop invalid frames first)");
  }
  // The protocols project without distortion (the reference scripts use K only).
  CullingCameras undistorted = cams;
  undistorted.camera.distortion = Distortion();
  VertexVisibility vis;
  vis.in_frustum.assign(mesh.vertices.size(), 0);
  vis.observed.assign(mesh.vertices.size(), 0);
  Status st;
  switch (opt.mode) {
    case CullingMode::kNone:
      std::fill(vis.in_frustum.begin(), vis.in_frustum.end(), 1);
      vis.observed = vis.in_frustum;
      break;
    case CullingMode::kFrustum: st = visibility_frustum(mesh, undistorted, opt, &vis); break;
    case CullingMode::kSensorDepth: st = visibility_sensor_depth(mesh, undistorted, opt, &vis); break;
    case CullingMode::kOcclusion:
    case CullingMode::kVirtualCams: st = visibility_occlusion(mesh, undistorted, opt, &vis); break;
  }
  if (!st.ok()) return st;
  return vis;
}

Result<CullingResult> cull_mesh(const TriangleMesh& input, const CullingCameras& cams, const CullingOptions& opt) {
  const std::string problem = input.Check().message();
  if (!problem.empty()) return Status::Error("cannot cull the mesh: " + problem);
  TriangleMesh subdivided;
  const TriangleMesh* mesh = &input;
  if (opt.subdivide_max_edge_m > 0) {
    subdivided = subdivide_to_size(input, opt.subdivide_max_edge_m);
    mesh = &subdivided;
  }
  auto vis = vertex_visibility(*mesh, cams, opt);
  if (!vis.ok()) return vis.status();
  CullingResult r;
  r.faces_in = mesh->faces.size();
  r.face_kept.assign(mesh->faces.size(), 0);
  std::vector<bool> keep(mesh->faces.size(), false);
  for (size_t f = 0; f < mesh->faces.size(); ++f) {
    const auto& t = mesh->faces[f];
    const bool any_frustum = vis->in_frustum[t[0]] || vis->in_frustum[t[1]] || vis->in_frustum[t[2]];
    const bool any_observed = vis->observed[t[0]] || vis->observed[t[1]] || vis->observed[t[2]];
    keep[f] = any_frustum && any_observed;
    r.face_kept[f] = keep[f] ? 1 : 0;
    r.faces_kept += keep[f] ? 1 : 0;
  }
  r.mesh = mesh->filter_faces(keep);
  if (opt.mode != CullingMode::kNone) {
    r.cameras_used = (cams.world_from_cam.size() + opt.frame_stride - 1) / opt.frame_stride;
    if (opt.mode == CullingMode::kVirtualCams) r.cameras_used += cams.virtual_world_from_cam.size();
  }
  r.rays_cast = vis->rays_cast;
  r.projections = vis->projections;
  return r;
}

}  // namespace unislam::eval
