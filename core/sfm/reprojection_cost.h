#pragma once
// The bundle adjustment's residual: a 3D point X seen by a camera at pose (angle-axis w, translation
// t) with RADIAL intrinsics cam = [f, cx, cy, k1, k2], minus the observed pixel (u, v). Derivatives
// written out by hand: with automatic differentiation (14-wide jets) their evaluation took half of
// every Ceres iteration.
namespace parallax {

// res[2]; each Jacobian is row-major 2xN (N = 6, 3, 5) and skipped when its pointer is null.
void reprojectionResidual(const double* pose, const double* X, const double* cam, double u, double v, double* res,
                          double* J_pose, double* J_point, double* J_cam);

}  // namespace parallax
