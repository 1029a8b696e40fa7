#pragma once
// The global mapper's two averaging steps. Rotations: a maximum spanning tree of the pair graph
// (weights: verified matches) chains the relative rotations, then iteratively reweighted least
// squares on the rotations' tangent spaces (Chatterjee & Govindu 2013) with a robust weight that
// gives wrong pairs no say. Positions: with the rotations fixed, each observation of a track says
// that the track's point lies on the photo's viewing ray; all rays at once are one sparse linear
// least-squares problem in the camera centres and the points ("positions from points": unlike
// pairwise directions it stays determined when the cameras move along a line, as a car does).
#include <Eigen/Core>
#include <map>
#include <vector>

namespace parallax {

struct RelativeRotation {
  int a, b;            // image indices
  Eigen::Matrix3d R;   // R_b = R * R_a (world-to-camera rotations)
  double weight = 1;   // e.g. verified matches
};

struct RotationAveragingResult {
  std::map<int, Eigen::Matrix3d> rotations;  // world-to-camera, for the images of the largest connected part
  int iterations = 0;
  int outlier_pairs = 0;                     // residual above outlier_deg at the end
};

RotationAveragingResult averageRotations(const std::vector<RelativeRotation>& pairs, double outlier_deg = 5.0, int max_iterations = 30);

struct RayObservation {
  int image;               // image index (a key of rotations)
  int track;               // track index
  Eigen::Vector3d ray;     // viewing direction in world coordinates (unit)
  double weight = 1;       // 1 / depth^2 makes the residual the sine of the angle error
};

// Camera centres (and track points) from the rays; fixed_image sits at the origin and
// scale_image at scale_direction (unit: the gauge and the scale). Images without rays are left out.
// The residual |(X - c) x v| grows with the depth, which pulls the solution towards small
// distances: callers reweight by 1 / depth^2 of a previous solution and solve again.
struct PositionsResult {
  std::map<int, Eigen::Vector3d> centres;
  std::vector<Eigen::Vector3d> points;
};
PositionsResult positionsFromPoints(const std::vector<RayObservation>& rays, int num_tracks, int fixed_image, int scale_image,
                                    const Eigen::Vector3d& scale_direction);

}  // namespace parallax
