#pragma once
// For each reference view: the source views to match against and the depth range to search.
// Sources are scored by the sparse points both views see, weighted by the triangulation angle and
// the similarity of their resolution on the surface; without sparse points, by the overlap of the
// frustums at the depth where the cameras' optical axes converge. The depth range comes from the
// sparse points the view sees, else from that convergence depth.
#include <string>
#include <vector>

#include "mvs/dense_view.h"
#include "scene/reconstruction.h"

namespace parallax {

struct ViewSelectionOptions {
  int max_sources = 5;
  double min_angle_deg = 2.0;   // pairs under a smaller angle add little depth information
  double good_angle_deg = 10.0; // angles from here up score fully
  double max_angle_deg = 60.0;  // wider pairs see the surface too differently
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct ViewPlan {
  std::vector<int> sources;  // indices into the views
  double depth_min = 0, depth_max = 0;
  int sparse_points = 0;     // sparse points seen by the view
  std::string problem;       // non-empty: the view cannot be processed, and why
};

std::vector<ViewPlan> planViews(const Reconstruction& model, const std::vector<DenseView>& views,
                                const ViewSelectionOptions& options);

}  // namespace parallax
