#pragma once
// The bundle adjustment's residual: a 3D point X seen by a camera at pose (angle-axis w, translation
// t) with RADIAL intrinsics cam = [f, cx, cy, k1, k2], minus the observed pixel (u, v). Derivatives
// written out by hand: with automatic differentiation (14-wide jets) their evaluation took half of
// every Ceres iteration.
#include <Eigen/Core>

namespace parallax {

// The rotation of an angle-axis vector w (3 values); near zero its first-order series, as Ceres's
// AngleAxisRotatePoint does.
Eigen::Matrix3d angleAxisRotation(const double* w);

// res[2]; each Jacobian is row-major 2xN (N = 6, 3, 5) and skipped when its pointer is null.
void reprojectionResidual(const double* pose, const double* X, const double* cam, double u, double v, double* res,
                          double* J_pose, double* J_point, double* J_cam);

// The same residual and its 2x3 point Jacobian for a pose that does not move: R (row-major 3x3)
// computed once for the view instead of once per evaluation (local adjustments hold most views).
void pointResidual(const double* R, const double* t, const double* X, const double* cam, double u, double v, double* res,
                   double* J_point);

}  // namespace parallax
