#pragma once
// View clustering for large photo sets, in the spirit of CMVS: clusters of at most max_views photos
// that together still cover the sparse points. The views are split in two, again and again, along
// the Fiedler vector of their co-visibility graph (a normalised cut: photos that see many points in
// common stay together) until each part is small enough; then, while some sparse point has fewer
// than min_views of its photos together in one cluster and some photo has less than `coverage` of
// its points covered, the photo that completes the most such points is added to a cluster with
// room, or a new cluster is opened for them.
// Each cluster is densified on its own (a task), and the patch sets are merged without duplicates.
#include <vector>

namespace parallax {

struct ViewClusterOptions {
  int max_views = 6;  // at least min_views
  int min_views = 3;  // photos of a point that must lie in one cluster for it to count as covered
  double coverage = 0.9;  // share of each photo's points that must end up covered
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct ViewClusters {
  std::vector<std::vector<int>> clusters;  // view indices, ascending; clusters in a fixed order
  int points = 0;   // sparse points seen by at least 2 views
  int covered = 0;  // of which covered by some cluster
};

// point_views: for each sparse point, the indices of the views that see it.
ViewClusters clusterViews(const std::vector<std::vector<int>>& point_views, int num_views, const ViewClusterOptions& options);

}  // namespace parallax
