// Point-to-point ICP (docs/evaluation.md: reconstruction vertices to ground-truth vertices, max
// correspondence 0.1 m, identity start, 30 iterations), following Open3D's registration_icp with
// TransformationEstimationPointToPoint and its default convergence test (relative fitness and
// inlier RMSE changes < 1e-6), which the reference scripts call.
#pragma once

#include <vector>

#include "core/se3.h"

namespace unislam {
struct TriangleMesh;
}

namespace unislam::eval {

struct IcpOptions {
  double max_correspondence_m = 0.1;
  int max_iterations = 30;
  double relative_fitness = 1e-6;
  double relative_rmse = 1e-6;
};

struct IcpResult {
  SE3d target_from_source = SE3d::Identity();
  int iterations = 0;
  double fitness = 0;       // fraction of source points with a correspondence
  double inlier_rmse_m = 0; // RMSE of the corresponding distances
};

IcpResult icp_point_to_point(const std::vector<Vec3f>& source, const std::vector<Vec3f>& target,
                             const IcpOptions& opt);

// The protocols' alignment step before mesh metrics and Depth L1: ICP of the reconstruction's
// vertices onto the ground truth's, then the reconstruction moved by the transform found.
IcpResult align_mesh_icp(TriangleMesh* rec, const TriangleMesh& gt, const IcpOptions& opt);

}  // namespace unislam::eval
