#pragma once
// The one triangle-mesh type every stage after `dense` and the ui/scene code speak: positions, optional
// per-vertex normals and colours, triangles, and optional per-corner texture coordinates with a texture
// page per face (pages are PNG files named relative to the mesh file). CGAL and OpenMesh meet it only
// through conversions inside the .cpp files that use them.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace parallax {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3f> normals;          // per vertex, or empty
  std::vector<std::array<uint8_t, 3>> colors;    // per vertex, or empty
  std::vector<Eigen::Vector3i> faces;
  std::vector<Eigen::Vector2f> uvs;              // 3 per face (corner order), or empty; v up, OBJ style
  std::vector<int> face_page;                    // texture page per face (same size as faces), or empty
  std::vector<std::string> pages;                // texture file names, relative to the mesh file

  size_t vertexCount() const { return vertices.size(); }
  size_t faceCount() const { return faces.size(); }
  bool hasNormals() const { return !normals.empty(); }
  bool hasColors() const { return !colors.empty(); }
  bool hasTexture() const { return !uvs.empty() && !pages.empty(); }
  // Area-weighted vertex normals from the faces.
  void computeVertexNormals();
  // Drops the faces whose keep flag is false, then the vertices no face uses (attributes follow).
  void keepFaces(const std::vector<bool>& keep);
  void removeUnreferencedVertices();
  Eigen::Vector3f faceNormal(int f) const;  // unit, zero for a degenerate face
  double area() const;
};

// What a mesh is, topologically: what `holes` reports before and after a fill.
struct MeshTopology {
  size_t vertices = 0, faces = 0, edges = 0;
  size_t components = 0;
  size_t boundary_loops = 0;
  size_t boundary_edges = 0;
  size_t non_manifold_edges = 0;   // edges with more than two faces
  size_t non_manifold_vertices = 0;  // vertices whose faces form more than one fan
  long long euler = 0;             // V - E + F
  bool watertight() const { return boundary_edges == 0 && non_manifold_edges == 0 && non_manifold_vertices == 0; }
};
MeshTopology analyseTopology(const TriangleMesh& mesh);

// For each corner (3 * face + k), which fan of faces around its vertex it belongs to: 0 for the
// first, 1.. for further fans (a vertex with a corner in fan 1 or above is non-manifold).
std::vector<int> cornerFans(const TriangleMesh& mesh);

// Face-adjacency components (faces sharing an edge), as a component id per face; returns the count.
size_t faceComponents(const TriangleMesh& mesh, std::vector<int>& component);

// Gives every vertex not yet `known` the mean value of its known neighbours, sweeping outwards (over
// a hole's patch, a region no photo saw) until nothing more can be reached. Returns how many vertices
// stay unknown (islands without any known vertex). T: a value type with += and / float (a colour).
template <class T>
size_t spreadToUnknownVertices(const std::vector<Eigen::Vector3i>& faces, std::vector<T>& values, std::vector<bool>& known,
                               const T& zero) {
  size_t unknown = 0;
  for (bool k : known) unknown += !k;
  while (unknown > 0) {
    std::vector<T> sum(values.size(), zero);
    std::vector<int> count(values.size(), 0);
    for (const auto& t : faces)
      for (int k = 0; k < 3; ++k)
        for (int j = 1; j < 3; ++j) {
          const int a = t[k], b = t[(k + j) % 3];
          if (!known[a] && known[b]) sum[a] += values[b], ++count[a];
        }
    size_t reached = 0;
    for (size_t v = 0; v < values.size(); ++v)
      if (!known[v] && count[v] > 0) values[v] = sum[v] / float(count[v]), known[v] = true, ++reached;
    if (reached == 0) break;
    unknown -= reached;
  }
  return unknown;
}

}  // namespace parallax
