#include <gtest/gtest.h>

#include <cmath>

#include "base/progress.h"
#include "mesh/holes.h"
#include "mesh/triangle_mesh.h"

using namespace parallax;

namespace {

// An n x n grid of unit squares in the plane z = 0, two triangles each, without the squares whose
// lower-left corner lies in [lo, hi)^2: a square hole of (hi - lo) squares a side.
TriangleMesh gridWithHole(int n, int lo, int hi) {
  TriangleMesh m;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) m.vertices.emplace_back(float(x), float(y), 0.f);
  auto id = [n](int x, int y) { return y * (n + 1) + x; };
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      if (x >= lo && x < hi && y >= lo && y < hi) continue;
      m.faces.emplace_back(id(x, y), id(x + 1, y), id(x + 1, y + 1));
      m.faces.emplace_back(id(x, y), id(x + 1, y + 1), id(x, y + 1));
    }
  m.removeUnreferencedVertices();
  return m;
}

}  // namespace

// The outer border and the cut square are the grid's two boundary loops, measured as drawn.
TEST(Holes, FindsEveryBoundaryLoopWithItsSize) {
  const TriangleMesh m = gridWithHole(10, 3, 6);
  const auto holes = findHoles(m);
  ASSERT_EQ(holes.size(), 2u);
  std::vector<double> perimeters{holes[0].perimeter, holes[1].perimeter};
  std::sort(perimeters.begin(), perimeters.end());
  EXPECT_NEAR(perimeters[0], 12.0, 1e-6);  // the 3 x 3 hole
  EXPECT_NEAR(perimeters[1], 40.0, 1e-6);  // the 10 x 10 border
  const Hole& inner = holes[0].perimeter < holes[1].perimeter ? holes[0] : holes[1];
  EXPECT_EQ(inner.edges(), 12u);
  EXPECT_NEAR(inner.centre.x(), 4.5, 1e-6);
  EXPECT_NEAR(inner.centre.y(), 4.5, 1e-6);
  EXPECT_NEAR(std::abs(inner.normal.z()), 1.0, 1e-6);
  EXPECT_NEAR(inner.area, 9.0, 0.5);
}

// Filling the inner hole closes it with a patch in the plane: one loop left (the border), the
// patch's area the missing 9 square units, every new vertex on z = 0.
TEST(Holes, FillingClosesTheHoleInTheSurface) {
  TriangleMesh m = gridWithHole(10, 3, 6);
  const double area_before = m.area();
  const auto holes = findHoles(m);
  const Hole& inner = holes[0].perimeter < holes[1].perimeter ? holes[0] : holes[1];
  const size_t vertices_before = m.vertices.size();
  const auto results = fillHoles(m, holes, {inner.id}, FillOptions{}, Progress());
  ASSERT_EQ(results.size(), 1u);
  ASSERT_TRUE(results[0].filled) << results[0].reason;
  EXPECT_GT(results[0].new_faces, 0u);
  EXPECT_EQ(findHoles(m).size(), 1u);
  EXPECT_NEAR(m.area() - area_before, 9.0, 1e-3);
  for (size_t v = vertices_before; v < m.vertices.size(); ++v) EXPECT_NEAR(m.vertices[v].z(), 0.f, 1e-4);
}
