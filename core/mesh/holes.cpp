#include "mesh/holes.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <unordered_map>

#include "base/error.h"

namespace parallax {

nlohmann::json Hole::toJson(bool with_loop) const {
  nlohmann::json j{{"id", id},
                   {"boundary_edges", edges()},
                   {"perimeter", perimeter},
                   {"area", area},
                   {"centre", {centre.x(), centre.y(), centre.z()}},
                   {"normal", {normal.x(), normal.y(), normal.z()}}};
  if (with_loop) {
    j["vertices"] = loop;
    nlohmann::json r = nlohmann::json::array();
    for (const auto& p : rim) r.push_back({p.x(), p.y(), p.z()});
    j["rim"] = r;
  }
  return j;
}

nlohmann::json FillResult::toJson() const {
  // No time here: holes.json is a result, the same for the same mesh (the time is in the summary).
  nlohmann::json j{{"hole", hole}, {"filled", filled}, {"new_faces", new_faces}, {"new_vertices", new_vertices}};
  if (!reason.empty()) j["reason"] = reason;
  if (!method.empty()) j["method"] = method;
  return j;
}

nlohmann::json topologyJson(const MeshTopology& t) {
  return {{"vertices", t.vertices},
          {"faces", t.faces},
          {"components", t.components},
          {"holes", t.boundary_loops},
          {"boundary_edges", t.boundary_edges},
          {"non_manifold_edges", t.non_manifold_edges},
          {"non_manifold_vertices", t.non_manifold_vertices},
          {"euler", t.euler},
          {"watertight", t.watertight()}};
}

std::vector<Hole> findHoles(const TriangleMesh& m) {
  // Directed edges a->b of each face; a boundary edge is one whose twin b->a no face has.
  std::vector<uint64_t> directed;
  directed.reserve(m.faces.size() * 3);
  for (const auto& t : m.faces)
    for (int k = 0; k < 3; ++k) directed.push_back((uint64_t(uint32_t(t[k])) << 32) | uint32_t(t[(k + 1) % 3]));
  std::vector<uint64_t> sorted = directed;
  std::sort(sorted.begin(), sorted.end());
  for (size_t i = 1; i < sorted.size(); ++i)
    if (sorted[i] == sorted[i - 1])
      throw Error("mesh", "is not manifold or not consistently oriented (an edge is used twice in one direction); run the mesh cleanup first");
  std::unordered_map<int, int> next;  // boundary: a -> b, walking with the surface on the left
  for (uint64_t e : directed) {
    const uint64_t twin = (e << 32) | (e >> 32);
    if (std::binary_search(sorted.begin(), sorted.end(), twin)) continue;
    const int a = int(e >> 32), b = int(e & 0xffffffffu);
    if (!next.emplace(a, b).second)
      throw Error("mesh", "vertex " + std::to_string(a) + " is on two boundaries (non-manifold); run the mesh cleanup first");
  }
  std::vector<int> starts;
  for (const auto& kv : next) starts.push_back(kv.first);
  std::sort(starts.begin(), starts.end());
  std::unordered_map<int, bool> visited;
  std::vector<Hole> holes;
  for (int s : starts) {
    if (visited.count(s)) continue;
    Hole h;
    int v = s;
    do {
      visited[v] = true;
      h.loop.push_back(v);
      auto it = next.find(v);
      if (it == next.end()) throw Error("mesh", "a boundary does not close at vertex " + std::to_string(v));
      v = it->second;
    } while (v != s && h.loop.size() <= next.size());
    // The hole's own orientation runs against the surface's boundary edges.
    std::reverse(h.loop.begin() + 1, h.loop.end());
    const size_t n = h.loop.size();
    for (int id : h.loop) h.centre += m.vertices[id].cast<double>(), h.rim.push_back(m.vertices[id]);
    h.centre /= double(n);
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d a = m.vertices[h.loop[i]].cast<double>(), b = m.vertices[h.loop[(i + 1) % n]].cast<double>();
      h.perimeter += (b - a).norm();
      const Eigen::Vector3d c = (a - h.centre).cross(b - h.centre);
      h.normal += c;
      h.area += 0.5 * c.norm();
    }
    if (h.normal.norm() > 0) h.normal.normalize();
    holes.push_back(std::move(h));
  }
  // Loops were found from their smallest vertex upward, so this order is the id order.
  for (size_t i = 0; i < holes.size(); ++i) holes[i].id = static_cast<int>(i);
  return holes;
}

}  // namespace parallax
