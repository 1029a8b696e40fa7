#pragma once
// The boundary to Open3D (screened Poisson and normal estimation). Every call into Open3D lives in
// a module, libparallax_open3d.so, opened with dlopen the first time a mesh is made: Open3D pulls
// about a hundred shared libraries, and loading them at the start of every parallax-cli call (the
// sparse commands included) cost a tenth of a second or more each time.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace parallax {

struct Open3dPoissonResult {
  std::vector<Eigen::Vector3d> vertices, colors;  // colors empty, or one per vertex in [0, 1]
  std::vector<Eigen::Vector3i> triangles;
  std::vector<double> density;                    // the solver's sample density per vertex
};

// The module's table of functions. Each returns "" on success, else what went wrong (no exception
// crosses the module boundary).
struct Open3dApi {
  int abi;
  // Unit normals of points from their neighbours; mst_neighbours > 0 also orients them consistently
  // (minimum spanning tree over tangent planes), 0 leaves the sign as it comes.
  std::string (*estimate_normals)(const std::vector<Eigen::Vector3d>& points, int neighbours, int mst_neighbours,
                                  std::vector<Eigen::Vector3d>& normals);
  // Screened Poisson reconstruction (Kazhdan & Hoppe 2013) of an oriented cloud; colors may be empty.
  std::string (*poisson)(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                         const std::vector<Eigen::Vector3d>& colors, int depth, float scale, bool linear_fit, int threads,
                         Open3dPoissonResult& out);
};

constexpr int kOpen3dApiAbi = 1;
constexpr const char* kOpen3dModuleName = "libparallax_open3d.so";

// The module's table, loaded on first use (thread-safe). Throws Error naming the file and dlopen's
// reason when the module is missing or from another build. Looked for in $PARALLAX_MODULE_DIR, then
// in ../lib/parallax beside the running executable (the build tree and the installed layout).
const Open3dApi& open3dApi();

}  // namespace parallax
