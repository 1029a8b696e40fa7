#pragma once
// The bundle adjustment's residual: a 3D point X seen by a camera at pose (angle-axis w, translation
// t) with RADIAL intrinsics cam = [f, cx, cy, k1, k2], minus the observed pixel (u, v). Derivatives
// written out by hand: with automatic differentiation (14-wide jets) their evaluation took half of
// every Ceres iteration.
#include <Eigen/Core>

#include <limits>

namespace parallax {

// A pose's rotation and the left Jacobian of its exponential map, kept while its angle-axis stays
// the same: every observation of a view shares them, so one evaluation pass over the residuals
// computes them once per view instead of once per observation (temple: sin and cos were 4 % of
// structure from motion). The key is the three values, not their address (Ceres evaluates from
// its own state arrays). Not thread-safe: for adjustments on one thread.
struct PoseRotationCache {
  double w[3] = {std::numeric_limits<double>::quiet_NaN(), 0, 0};
  Eigen::Matrix3d R, Jl;
  void update(const double* pose);  // recomputes R and Jl where pose[0..2] differ from w
};

// The rotation of an angle-axis vector w (3 values); near zero its first-order series, as Ceres's
// AngleAxisRotatePoint does.
Eigen::Matrix3d angleAxisRotation(const double* w);

// res[2]; each Jacobian is row-major 2xN (N = 6, 3, 5) and skipped when its pointer is null.
// With a cache (the pose's own), the rotation comes from it; the results are the same bits.
void reprojectionResidual(const double* pose, const double* X, const double* cam, double u, double v, double* res,
                          double* J_pose, double* J_point, double* J_cam, PoseRotationCache* cache = nullptr);

// The same residual and its 2x3 point Jacobian for a pose that does not move: R (row-major 3x3)
// computed once for the view instead of once per evaluation (local adjustments hold most views).
void pointResidual(const double* R, const double* t, const double* X, const double* cam, double u, double v, double* res,
                   double* J_point);

}  // namespace parallax
