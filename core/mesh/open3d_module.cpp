// libparallax_open3d.so: the only code that includes Open3D (see mesh/open3d_api.h). Built as a
// module, not part of libparallax_core; its one exported symbol is parallaxOpen3dApi.
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>

#include <exception>

#include "mesh/open3d_api.h"

namespace {

using parallax::Open3dPoissonResult;

std::string estimateNormals(const std::vector<Eigen::Vector3d>& points, int neighbours, int mst_neighbours,
                            std::vector<Eigen::Vector3d>& normals) {
  try {
    open3d::geometry::PointCloud cloud;
    cloud.points_ = points;
    cloud.EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(neighbours), false);
    if (mst_neighbours > 0) cloud.OrientNormalsConsistentTangentPlane(static_cast<size_t>(mst_neighbours));
    normals = std::move(cloud.normals_);
    return "";
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "normal estimation failed";
  }
}

std::string poisson(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector3d>& normals,
                    const std::vector<Eigen::Vector3d>& colors, int depth, float scale, bool linear_fit, int threads,
                    Open3dPoissonResult& out) {
  try {
    open3d::geometry::PointCloud cloud;
    cloud.points_ = points;
    cloud.normals_ = normals;
    cloud.colors_ = colors;
    auto [mesh, density] = open3d::geometry::TriangleMesh::CreateFromPointCloudPoisson(cloud, static_cast<size_t>(depth), 0.0f,
                                                                                       scale, linear_fit, threads);
    if (!mesh) return "the solver returned no mesh";
    out.vertices = std::move(mesh->vertices_);
    out.colors = std::move(mesh->vertex_colors_);
    out.triangles = std::move(mesh->triangles_);
    out.density = std::move(density);
    return "";
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "the solver failed";
  }
}

const parallax::Open3dApi kApi{parallax::kOpen3dApiAbi, &estimateNormals, &poisson};

}  // namespace

extern "C" __attribute__((visibility("default"))) const parallax::Open3dApi* parallaxOpen3dApi() { return &kApi; }
