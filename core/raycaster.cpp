// Embree 3 implementation of RayCaster.
#include "core/raycaster.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/parallel.h"
#include "core/status.h"

namespace unislam {

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Vec3f> vertices;
  std::vector<std::array<int32_t, 3>> faces;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

RayCaster::RayCaster(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  const std::string problem = mesh.Check().message();
  UNISLAM_CHECK(problem.empty(), "RayCaster needs a valid mesh: " + problem);
  impl_->vertices = mesh.vertices;
  impl_->faces = mesh.faces;
  impl_->device = rtcNewDevice(nullptr);
  UNISLAM_CHECK(impl_->device != nullptr, "rtcNewDevice failed");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  // Robust (watertight) triangle tests: a ray through a shared edge hits one of the two
  // triangles in both the packet and the single-ray paths, so they agree.
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  if (!mesh.faces.empty()) {
    RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree-allocated buffers are padded and aligned as it requires.
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), mesh.vertices.size()));
    for (size_t i = 0; i < mesh.vertices.size(); ++i) std::memcpy(vb + 3 * i, mesh.vertices[i].data(), 12);
    auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(uint32_t), mesh.faces.size()));
    for (size_t i = 0; i < mesh.faces.size(); ++i)
      for (int k = 0; k < 3; ++k) ib[3 * i + k] = static_cast<uint32_t>(mesh.faces[i][k]);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(impl_->scene, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(impl_->scene);
  // Embree reports failures (e.g. out of memory during the build) only through the device.
  const RTCError err = rtcGetDeviceError(impl_->device);
  UNISLAM_CHECK(err == RTC_ERROR_NONE, "Embree failed to build the scene (RTCError " + std::to_string(static_cast<int>(err)) + ")");
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

size_t RayCaster::face_count() const { return impl_->faces.size(); }

void RayCaster::cast(const Ray* rays, size_t n, RayHit* hits) const {
  RTCScene scene = impl_->scene;
  parallel_for(0, static_cast<int64_t>(n), 4096, [&](int64_t lo, int64_t hi, int64_t) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (int64_t i = lo; i < hi; ++i) {
      const Ray& r = rays[i];
      RTCRayHit rh;
      rh.ray.org_x = r.origin.x();
      rh.ray.org_y = r.origin.y();
      rh.ray.org_z = r.origin.z();
      rh.ray.dir_x = r.direction.x();
      rh.ray.dir_y = r.direction.y();
      rh.ray.dir_z = r.direction.z();
      rh.ray.tnear = r.t_near;
      rh.ray.tfar = r.t_far;
      rh.ray.mask = 0xFFFFFFFFu;  // Debian's Embree is built with ray masks (docs/architecture.md)
      rh.ray.time = 0.0f;
      rh.ray.flags = 0;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene, &ctx, &rh);
      RayHit& h = hits[i];
      if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
        h.t = rh.ray.tfar;
        h.distance = rh.ray.tfar * r.direction.norm();
        h.prim_id = static_cast<int32_t>(rh.hit.primID);
        h.u = rh.hit.u;
        h.v = rh.hit.v;
      } else {
        h = RayHit();
      }
    }
  });
}

std::vector<RayHit> RayCaster::cast(const std::vector<Ray>& rays) const {
  std::vector<RayHit> hits(rays.size());
  cast(rays.data(), rays.size(), hits.data());
  return hits;
}

CameraRender RayCaster::render(const PinholeCamera& cam, const SE3d& world_from_cam,
                               const CameraRenderOptions& opt) const {
  const std::string problem = cam.Check().message();
  UNISLAM_CHECK(problem.empty(), "RayCaster::render needs a valid camera: " + problem);
  const int w = cam.width, h = cam.height;
  CameraRender out;
  out.depth_m = DepthImage(w, h, 1, 0.0f);
  if (opt.want_prim_id) out.prim_id = Image<int32_t>(w, h, 1, -1);
  if (opt.want_barycentrics) out.barycentrics = ImageF(w, h, 2, 0.0f);
  if (opt.want_distance) out.distance_m = ImageF(w, h, 1, 0.0f);
  const Eigen::Matrix3f r = world_from_cam.linear().cast<float>();
  const Vec3f o = world_from_cam.translation().cast<float>();
  const bool distorted = !cam.distortion.is_zero();
  const int tiles_x = (w + 3) / 4, tiles_y = (h + 3) / 4;
  RTCScene scene = impl_->scene;
  parallel_for(0, tiles_y, 4, [&](int64_t ty0, int64_t ty1, int64_t) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // camera packets are coherent: 3x faster traversal
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    Vec3f dir_cam[16];
    for (int64_t ty = ty0; ty < ty1; ++ty) {
      for (int tx = 0; tx < tiles_x; ++tx) {
        for (int k = 0; k < 16; ++k) {
          const int x = tx * 4 + (k & 3), y = static_cast<int>(ty) * 4 + (k >> 2);
          valid[k] = (x < w && y < h) ? -1 : 0;
          Vec3f d(0, 0, 1);
          if (valid[k]) {
            const double u = x + opt.pixel_offset, v = y + opt.pixel_offset;
            if (distorted) {
              d = cam.ray_direction(u, v).cast<float>();
            } else {
              d = Vec3f(static_cast<float>((u - cam.cx) / cam.fx), static_cast<float>((v - cam.cy) / cam.fy), 1.0f);
            }
          }
          dir_cam[k] = d;
          const Vec3f dw = r * d;
          rh.ray.org_x[k] = o.x();
          rh.ray.org_y[k] = o.y();
          rh.ray.org_z[k] = o.z();
          rh.ray.dir_x[k] = dw.x();
          rh.ray.dir_y[k] = dw.y();
          rh.ray.dir_z[k] = dw.z();
          rh.ray.tnear[k] = opt.near_m;  // t is z-depth, so near/far bound the depth
          rh.ray.tfar[k] = opt.far_m;
          rh.ray.mask[k] = 0xFFFFFFFFu;
          rh.ray.time[k] = 0.0f;
          rh.ray.flags[k] = 0;
          rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
          rh.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(valid, scene, &ctx, &rh);
        for (int k = 0; k < 16; ++k) {
          if (!valid[k] || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
          const int x = tx * 4 + (k & 3), y = static_cast<int>(ty) * 4 + (k >> 2);
          const float t = rh.ray.tfar[k];
          out.depth_m.at(x, y) = t;
          if (opt.want_prim_id) out.prim_id.at(x, y) = static_cast<int32_t>(rh.hit.primID[k]);
          if (opt.want_barycentrics) {
            out.barycentrics.at(x, y, 0) = rh.hit.u[k];
            out.barycentrics.at(x, y, 1) = rh.hit.v[k];
          }
          if (opt.want_distance) out.distance_m.at(x, y) = t * dir_cam[k].norm();
        }
      }
    }
  });
  return out;
}

namespace {
Vec3f closest_point_on_segment(const Vec3f& p, const Vec3f& a, const Vec3f& b) {
  const Vec3f ab = b - a;
  const float l2 = ab.squaredNorm();
  const float t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0f, 1.0f) : 0.0f;
  return a + t * ab;
}

// Ericson's Voronoi-region walk; divides by zero (and returns non-finite values) on zero-area
// triangles, which the caller then handles.
Vec3f closest_point_on_triangle_ericson(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  const Vec3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const float denom = 1.0f / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}
}  // namespace

Vec3f closest_point_on_triangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  const Vec3f q = closest_point_on_triangle_ericson(p, a, b, c);
  if (q.allFinite()) return q;
  // Zero-area triangle (repeated or collinear vertices, common in marching-cubes output): it is
  // the union of its edges, so the answer is the nearest edge point.
  Vec3f best = closest_point_on_segment(p, a, b);
  for (const Vec3f& cand : {closest_point_on_segment(p, b, c), closest_point_on_segment(p, c, a)})
    if ((cand - p).squaredNorm() < (best - p).squaredNorm()) best = cand;
  return best;
}

ClosestPoint RayCaster::closest_point(const Vec3f& p, float max_distance) const {
  ClosestPoint best;
  if (impl_->faces.empty()) return best;
  best.distance = max_distance;
  struct Data {
    const std::vector<Vec3f>* v;
    const std::vector<std::array<int32_t, 3>>* f;
    ClosestPoint* best;
    Vec3f p;
  } data{&impl_->vertices, &impl_->faces, &best, p};
  RTCPointQuery q;
  q.x = p.x();
  q.y = p.y();
  q.z = p.z();
  q.time = 0.0f;
  q.radius = std::isfinite(max_distance) ? max_distance : std::numeric_limits<float>::infinity();
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  auto callback = [](RTCPointQueryFunctionArguments* args) -> bool {
    auto* d = static_cast<Data*>(args->userPtr);
    const auto& f = (*d->f)[args->primID];
    const Vec3f c = closest_point_on_triangle(d->p, (*d->v)[f[0]], (*d->v)[f[1]], (*d->v)[f[2]]);
    const float dist = (c - d->p).norm();
    if (dist < args->query->radius) {
      args->query->radius = dist;  // shrink the search ball
      d->best->point = c;
      d->best->distance = dist;
      d->best->prim_id = static_cast<int32_t>(args->primID);
      return true;
    }
    return false;
  };
  rtcPointQuery(impl_->scene, &q, &ctx, callback, &data);
  if (best.prim_id < 0) best.distance = std::numeric_limits<float>::infinity();
  return best;
}

}  // namespace unislam
