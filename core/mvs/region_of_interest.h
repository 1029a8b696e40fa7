#pragma once
// The region of interest of a model photographed from around it: a box, upright
// (geometry/upright.h), around what the cameras converge on. Its floor (where one is found) is the
// box's bottom and only what stands on it counts, so the box holds the object and not the desk.
// Where the cameras do not converge (a facade walked along, a street), there is none.
#include <string>

#include "scene/oriented_box.h"
#include "scene/reconstruction.h"

namespace parallax {

struct RegionEstimate {
  bool found = false;
  std::string why;        // how it was found, or why there is none
  OrientedBox box;
  Eigen::Vector3d focus = Eigen::Vector3d::Zero();  // the point the optical axes pass nearest
  size_t points_inside = 0;  // of the sparse points
};

RegionEstimate estimateRegionOfInterest(const Reconstruction& rec);

}  // namespace parallax
