#pragma once
// Screened Poisson surface reconstruction from an oriented cloud (Kazhdan & Hoppe 2013, through
// Debian's Open3D 0.16, which wraps the authors' PoissonRecon), with two trims so that regions no
// camera saw do not come back as bubbles: by the solver's sample density, and by distance to the
// nearest input point. Clouds without normals get them estimated and oriented: toward the nearest
// camera centre that sees the point in front of it when cameras are given, else by a minimum spanning
// tree over neighbouring tangent planes.
#include <Eigen/Core>
#include <vector>

#include "base/progress.h"
#include "mesh/triangle_mesh.h"
#include "scene/point_cloud.h"

namespace parallax {

struct PoissonOptions {
  int depth = 10;                // octree depth (cell = box / 2^depth)
  double scale = 1.1;            // box = cloud bounding cube times this
  bool linear_fit = false;       // place iso-vertices by linear interpolation (else as PoissonRecon does)
  double trim_density = 0.02;    // drop vertices whose density is under this quantile of all densities
  // Drop faces farther than this many cells (point spacings, where the points lie farther apart
  // than a cell) from every input point (0: off).
  double trim_distance = 2.0;
  int normal_neighbours = 24;    // for estimating normals when the cloud has none
  // The solver's threads (0: all cores). One by default: PoissonRecon's threads add their sums in
  // whatever order they finish, so two runs on the same cloud differ by a few faces, and a rerun
  // would renumber the holes that fills by hand name. On 2 cores the solve takes as long either way.
  int threads = 1;
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct PoissonReport {
  bool normals_estimated = false;
  std::string normals_oriented_by;  // "cloud", "cameras" or "tangent-plane MST"
  double cell_size = 0;
  double point_spacing = 0;  // the cloud's median nearest-neighbour distance (when trimming by distance)
  size_t raw_faces = 0, trimmed_faces = 0;
};

// Estimates and orients normals in place (no-op when the cloud has them). camera_centres may be empty.
void ensureNormals(PointCloud& cloud, const std::vector<Eigen::Vector3d>& camera_centres,
                   const std::vector<Eigen::Vector3d>& camera_axes, int neighbours, PoissonReport& report);

// Throws Error for an empty cloud or one without normals; Cancelled when progress is cancelled.
TriangleMesh poissonReconstruct(const PointCloud& oriented, const PoissonOptions& options, const Progress& progress,
                                PoissonReport& report);

}  // namespace parallax
