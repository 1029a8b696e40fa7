#pragma once
// Holes: every boundary loop of a mesh, listed with its size and place, and filled by triangulation,
// refinement and fairing (CGAL Polygon Mesh Processing) so the patch blends into the surface. Holes are
// numbered by the smallest vertex id on their loop, so a hole keeps its id for as long as the input
// mesh is the same: the GUI's manual repair, the CLI and a rerun all name the same hole.
#include <Eigen/Core>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/progress.h"
#include "mesh/triangle_mesh.h"

namespace parallax {

struct Hole {
  int id = 0;
  std::vector<int> loop;          // vertex ids in boundary order
  std::vector<Eigen::Vector3f> rim;  // their positions (the GUI draws and picks rims from holes.json)
  double perimeter = 0;
  double area = 0;                // of a fan from the centre: an estimate of the missing surface
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  size_t edges() const { return loop.size(); }
  nlohmann::json toJson(bool with_loop = true) const;
};

// Throws Error when the mesh is not manifold (repair it first: mesh_cleanup's repairManifold).
std::vector<Hole> findHoles(const TriangleMesh& mesh);

struct FillOptions {
  bool refine = true;          // add vertices inside the patch to match the surrounding density
  bool fair = true;            // move them so the patch continues the surface's curvature
  size_t max_edges = 5000;     // larger loops are refused (triangulating them is slow and rarely wanted)
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct FillResult {
  int hole = -1;
  bool filled = false;
  std::string reason;           // why not, when not
  std::string method;           // how, when filled: "smooth", or a flatter patch where the smooth one cut the surface
  size_t new_faces = 0, new_vertices = 0;
  double seconds = 0;
  nlohmann::json toJson() const;
};

// Fills the listed holes (ids from findHoles on this same mesh) in order. A patch that would cut the
// surface is undone and a flatter one tried (refined without fairing, then the rim's triangulation
// alone); a hole no patch fills is reported with the first reason. New vertices take the
// mean colour of the hole's loop. The mesh stays manifold.
std::vector<FillResult> fillHoles(TriangleMesh& mesh, const std::vector<Hole>& holes, const std::vector<int>& ids,
                                  const FillOptions& options, const Progress& progress);

nlohmann::json topologyJson(const MeshTopology& t);

// Pairs of faces of the mesh that cut through each other (CGAL), counted up to `limit`. The mesh
// must be manifold (repairManifold first).
size_t countSelfIntersections(const TriangleMesh& mesh, size_t limit);

}  // namespace parallax
