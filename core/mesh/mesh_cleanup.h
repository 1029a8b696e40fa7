#pragma once
// Makes a mesh fit for hole filling, texturing and export: removes degenerate and duplicate faces,
// keeps at most two faces on an edge, keeps only the largest fan of faces at a non-manifold vertex
// (splitting the vertex when rounds of that do not settle it), drops small
// disconnected pieces; optionally decimates to a face budget (OpenMesh's quadric decimater) and
// smooths lightly (Taubin's lambda|mu, which does not shrink). Vertex ids stay in order where possible.
#include "base/progress.h"
#include "mesh/triangle_mesh.h"

namespace parallax {

struct CleanupOptions {
  double min_component_share = 0.01;  // drop pieces with fewer faces than this share of the largest
  size_t target_faces = 0;            // decimate to at most this many faces (0: no decimation)
  int smooth_iterations = 0;          // Taubin lambda|mu rounds (0: none)
  // Throws Error naming the field when a value is one the algorithm cannot work with.
  void check() const;
};

struct CleanupReport {
  size_t degenerate_faces = 0, duplicate_faces = 0, non_manifold_edge_faces = 0;
  size_t welded_vertices = 0;  // copies at exactly the same place merged
  size_t pinch_faces = 0;  // dropped around non-manifold vertices (all but the largest fan)
  size_t split_vertices = 0, small_components = 0, small_component_faces = 0;
  size_t decimated_faces = 0;
};

void cleanMesh(TriangleMesh& mesh, const CleanupOptions& options, const Progress& progress, CleanupReport& report);

// The manifold repair alone (degenerate, duplicate, >2 faces per edge, non-manifold vertices).
void repairManifold(TriangleMesh& mesh, CleanupReport& report);

// OpenMesh quadric decimation; keeps vertex colours. Lives in decimate.cpp.
void decimateMesh(TriangleMesh& mesh, size_t target_faces, const Progress& progress);

void taubinSmooth(TriangleMesh& mesh, int iterations, float lambda = 0.5f, float mu = -0.53f);

}  // namespace parallax
