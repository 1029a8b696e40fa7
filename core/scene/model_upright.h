#pragma once
// The one estimate of which way is up in a reconstruction, shared by the export (which turns the
// model), the region of interest (whose box stands on the floor) and the 3D view (whose front,
// iso and top views look along it): the registered cameras' rotations and the sparse points,
// whatever cloud is shown or meshed later (a cropped dense cloud may have lost the floor).
#include "geometry/upright.h"
#include "scene/reconstruction.h"

namespace parallax {

// Projects made from known cameras have no sparse points (fewer than kFewestSparsePoints): there
// `other_points` (a dense cloud, a mesh's vertices) stand in for them.
constexpr size_t kFewestSparsePoints = 20;
UprightEstimate uprightOfModel(const Reconstruction& sparse, const std::vector<Eigen::Vector3d>& other_points = {});

}  // namespace parallax
