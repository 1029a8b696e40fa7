#include "scene/model_upright.h"

namespace parallax {

UprightEstimate uprightOfModel(const Reconstruction& sparse, const std::vector<Eigen::Vector3d>& other_points) {
  std::vector<Eigen::Matrix3d> rotations;
  for (const auto& [id, img] : sparse.images)
    if (img.registered) rotations.push_back(img.R());
  std::vector<Eigen::Vector3d> points;
  points.reserve(sparse.points.size());
  for (const auto& [id, p] : sparse.points) points.push_back(p.xyz);
  return estimateUpright(rotations, points.size() >= kFewestSparsePoints ? points : other_points);
}

}  // namespace parallax
