#include "mesh/mesh_cleanup.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <numeric>

#include "base/option_check.h"

namespace parallax {

void repairManifold(TriangleMesh& m, CleanupReport& report) {
  // Vertices at exactly the same place are one (Poisson's output has a few unwelded copies, which
  // would leave zero-width cracks that no fill can close).
  {
    std::vector<int> order(m.vertices.size());
    std::iota(order.begin(), order.end(), 0);
    auto key = [&](int v) { return std::array<float, 3>{m.vertices[v].x(), m.vertices[v].y(), m.vertices[v].z()}; };
    std::sort(order.begin(), order.end(), [&](int a, int b) { return key(a) < key(b) || (key(a) == key(b) && a < b); });
    std::vector<int> remap(m.vertices.size());
    for (size_t i = 0; i < order.size(); ++i) {
      remap[order[i]] = (i > 0 && key(order[i]) == key(order[i - 1])) ? remap[order[i - 1]] : order[i];
      if (remap[order[i]] != order[i]) ++report.welded_vertices;
    }
    if (report.welded_vertices > 0) {
      for (auto& t : m.faces)
        for (int k = 0; k < 3; ++k) t[k] = remap[t[k]];
      m.removeUnreferencedVertices();
    }
  }
  const size_t n = m.faces.size();
  std::vector<bool> keep(n, true);
  // Degenerate: a repeated vertex or (almost) no area.
  for (size_t f = 0; f < n; ++f) {
    const auto& t = m.faces[f];
    const Eigen::Vector3f &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const bool repeated = t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || a == b || b == c || a == c;
    // Relative to the longest edge: with fused multiply-add, the cross product of equal vectors need not be 0.
    const float longest = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    if (repeated || (b - a).cross(c - a).squaredNorm() <= 1e-12f * longest * longest) {
      keep[f] = false;
      ++report.degenerate_faces;
    }
  }
  // Duplicates: the same three vertices, whatever the order.
  std::vector<std::pair<std::array<int, 3>, int>> sorted;
  sorted.reserve(n);
  for (size_t f = 0; f < n; ++f) {
    if (!keep[f]) continue;
    std::array<int, 3> k{m.faces[f][0], m.faces[f][1], m.faces[f][2]};
    std::sort(k.begin(), k.end());
    sorted.emplace_back(k, int(f));
  }
  std::sort(sorted.begin(), sorted.end());
  for (size_t i = 1; i < sorted.size(); ++i)
    if (sorted[i].first == sorted[i - 1].first) {
      keep[sorted[i].second] = false;
      ++report.duplicate_faces;
    }
  // An edge shared by more than two faces keeps its first two.
  std::vector<std::pair<uint64_t, int>> edges;
  edges.reserve(3 * n);
  for (size_t f = 0; f < n; ++f) {
    if (!keep[f]) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = m.faces[f][k], b = m.faces[f][(k + 1) % 3];
      edges.emplace_back((uint64_t(std::min(a, b)) << 32) | std::max(a, b), int(f));
    }
  }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    for (size_t k = i + 2; k < j; ++k)
      if (keep[edges[k].second]) {
        keep[edges[k].second] = false;
        ++report.non_manifold_edge_faces;
      }
    i = j;
  }
  m.keepFaces(keep);
  // Non-manifold vertices (faces around a vertex in more than one fan, where two pieces of surface
  // touch at a point): the faces of all but the largest fan are dropped, which turns a pinched rim
  // into a plain one a hole fill can close; a few rounds, as a drop can pinch a neighbour.
  for (int round = 0; round < 3; ++round) {
    const std::vector<int> fan = cornerFans(m);
    std::vector<std::vector<int>> fan_size(m.vertices.size());
    bool any = false;
    for (size_t c = 0; c < fan.size(); ++c) {
      if (fan[c] == 0 && fan_size[m.faces[c / 3][c % 3]].empty()) continue;
      any = any || fan[c] > 0;
    }
    if (!any) break;
    for (size_t c = 0; c < fan.size(); ++c) {
      auto& sizes = fan_size[m.faces[c / 3][c % 3]];
      if (sizes.size() <= size_t(fan[c])) sizes.resize(fan[c] + 1, 0);
      ++sizes[fan[c]];
    }
    std::vector<bool> keep_face(m.faces.size(), true);
    for (size_t c = 0; c < fan.size(); ++c) {
      const auto& sizes = fan_size[m.faces[c / 3][c % 3]];
      if (sizes.size() < 2) continue;
      const int largest = int(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
      if (fan[c] != largest) keep_face[c / 3] = false;
    }
    report.pinch_faces += size_t(std::count(keep_face.begin(), keep_face.end(), false));
    m.keepFaces(keep_face);
  }
  // What is left: every fan after the first gets its own copy of the vertex.
  const std::vector<int> fan = cornerFans(m);
  std::vector<std::vector<int>> copies(m.vertices.size());
  for (size_t c = 0; c < fan.size(); ++c) {
    if (fan[c] == 0) continue;
    const int v = m.faces[c / 3][c % 3];
    auto& list = copies[v];
    if (list.size() < size_t(fan[c])) list.resize(fan[c], -1);
    int& copy = list[fan[c] - 1];
    if (copy < 0) {
      copy = static_cast<int>(m.vertices.size());
      m.vertices.push_back(m.vertices[v]);
      if (!m.normals.empty()) m.normals.push_back(m.normals[v]);
      if (!m.colors.empty()) m.colors.push_back(m.colors[v]);
      ++report.split_vertices;
    }
    m.faces[c / 3][c % 3] = copy;
  }
}

void taubinSmooth(TriangleMesh& m, int iterations, float lambda, float mu) {
  if (iterations <= 0 || m.faces.empty()) return;
  std::vector<Eigen::Vector3f> sum(m.vertices.size());
  std::vector<int> count(m.vertices.size());
  auto step = [&](float w) {
    std::fill(sum.begin(), sum.end(), Eigen::Vector3f::Zero());
    std::fill(count.begin(), count.end(), 0);
    for (const auto& t : m.faces)
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        sum[a] += m.vertices[b], ++count[a];
        sum[b] += m.vertices[a], ++count[b];
      }
    for (size_t v = 0; v < m.vertices.size(); ++v)
      if (count[v] > 0) m.vertices[v] += w * (sum[v] / float(count[v]) - m.vertices[v]);
  };
  for (int i = 0; i < iterations; ++i) {
    step(lambda);
    step(mu);
  }
  m.computeVertexNormals();
}

void cleanMesh(TriangleMesh& m, const CleanupOptions& o, const Progress& progress, CleanupReport& report) {
  o.check();
  progress.report(0.0, "repairing");
  repairManifold(m, report);
  progress.check();
  std::vector<int> comp;
  const size_t n = faceComponents(m, comp);
  if (n > 1 && o.min_component_share > 0) {
    std::vector<size_t> size(n, 0);
    for (int c : comp) ++size[c];
    const size_t largest = *std::max_element(size.begin(), size.end());
    const double cut = o.min_component_share * double(largest);
    std::vector<bool> keep(m.faces.size());
    for (size_t f = 0; f < m.faces.size(); ++f) keep[f] = double(size[comp[f]]) >= cut;
    for (size_t c = 0; c < n; ++c)
      if (double(size[c]) < cut) ++report.small_components, report.small_component_faces += size[c];
    m.keepFaces(keep);
  }
  progress.check();
  if (o.target_faces > 0 && m.faces.size() > o.target_faces) {
    const size_t before = m.faces.size();
    decimateMesh(m, o.target_faces, progress.sub(0.2, 0.9));
    report.decimated_faces = before - m.faces.size();
    CleanupReport again;
    repairManifold(m, again);  // collapses can pinch a vertex
  }
  taubinSmooth(m, o.smooth_iterations);
  if (!m.hasNormals() || m.normals.size() != m.vertices.size()) m.computeVertexNormals();
  progress.report(1.0, "clean: " + std::to_string(m.faces.size()) + " faces");
}

void CleanupOptions::check() const {
  requireBetween("mesh.min_component_share", min_component_share, 0, 1);
  requireAtLeast("mesh.smooth_iterations", smooth_iterations, 0);
}

}  // namespace parallax
