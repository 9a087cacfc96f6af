// Mesh culling before reconstruction metrics (docs/evaluation.md, Culling), applied identically to
// the ground-truth and the reconstructed mesh:
//   frustum      (NICE-SLAM)  vertex seen if z >= 1e-5, 0 < u < W, 0 < v < H in any camera;
//                             a face is dropped only if none of its vertices is seen.
//   occlusion    (Neural-RGBD / Co-SLAM) per camera (every `frame_stride`-th) the mesh's own
//                depth D is rendered; in-frustum: 0 <= u <= W-1, 0 <= v <= H-1, z > 0; observed:
//                in-frustum and z < D[floor v, floor u] + eps. A face is kept if some vertex was
//                in-frustum in a real camera and some vertex was observed in any camera.
//   virtual-cams as occlusion, with extra cameras that count for "observed" only.
//   sensor-depth (ESLAM / Uni-SLAM) frustum test plus z <= D_sensor(u, v) + margin (bilinear,
//                align_corners, zero outside), face rule of frustum.
// Unreferenced vertices are removed. Only the rays the rules need are cast: one per distinct
// pixel that a not-yet-observed in-frustum vertex projects to (or a full packet render when
// that is most of the image), which gives the same D values as rendering the whole image.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/mesh.h"
#include "core/se3.h"
#include "core/status.h"

namespace unislam::eval {

enum class CullingMode { kNone, kFrustum, kOcclusion, kVirtualCams, kSensorDepth };
bool parse_culling_mode(const std::string& name, CullingMode* out);  // none|frustum|occlusion|virtual-cams|sensor-depth
std::string to_string(CullingMode m);

struct CullingOptions {
  CullingMode mode = CullingMode::kFrustum;
  int frame_stride = 1;                // use every n-th real pose (Co-SLAM: 2)
  double frustum_min_z_m = 1e-5;       // frustum / sensor-depth: z >= this
  double occlusion_eps_m = 0.03;       // occlusion: z < D + eps
  double sensor_depth_margin_m = 0.06; // sensor-depth: z <= D_sensor + margin
  float pixel_offset = 0.5f;           // occlusion depth rays: 0.5 = pyrender, 0 = OpenCV
  float near_m = 0.01f, far_m = 10.0f; // occlusion depth rendering range
  double subdivide_max_edge_m = 0.0;   // > 0: subdivide to this max edge first (Neural-RGBD)
  // Use a full packet render instead of single rays when more than this fraction of the pixels
  // is needed (equivalent results, packets are faster per ray).
  double full_render_fraction = 0.3;
};

struct CullingCameras {
  PinholeCamera camera;                   // intrinsics (distortion ignored, as the scripts do)
  std::vector<SE3d> world_from_cam;       // real cameras (ground-truth poses)
  std::vector<SE3d> virtual_world_from_cam;  // virtual-cams mode: observation-only cameras
  // sensor-depth mode: the depth image (metres, 0 invalid) of real frame k.
  std::function<Result<DepthImage>(size_t k)> sensor_depth;
};

struct CullingResult {
  TriangleMesh mesh;                  // culled (unreferenced vertices removed)
  std::vector<uint8_t> face_kept;     // per face of the (subdivided) input
  size_t faces_in = 0, faces_kept = 0;
  size_t cameras_used = 0;
  uint64_t rays_cast = 0;             // occlusion modes: depth rays actually cast
  uint64_t projections = 0;           // vertex projections evaluated
};

// Error when the mesh is invalid, no camera is given, or a sensor depth is missing / mis-sized.
Result<CullingResult> cull_mesh(const TriangleMesh& mesh, const CullingCameras& cams, const CullingOptions& opt);

// Per-vertex flags of the rules above, exposed for tests: seen (frustum / sensor-depth) or
// in_frustum + observed (occlusion modes), each one byte per vertex.
struct VertexVisibility {
  std::vector<uint8_t> in_frustum, observed;
  uint64_t rays_cast = 0, projections = 0;
};
Result<VertexVisibility> vertex_visibility(const TriangleMesh& mesh, const CullingCameras& cams,
                                           const CullingOptions& opt);

}  // namespace unislam::eval
