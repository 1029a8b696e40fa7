// The only file that includes CGAL: hole filling by Polygon Mesh Processing on a Surface_mesh.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <stdexcept>
#include <unordered_set>

#include "base/error.h"
#include "base/log.h"
#include "base/option_check.h"
#include "mesh/holes.h"

namespace parallax {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using VertexIndex = SurfaceMesh::Vertex_index;
using FaceIndex = SurfaceMesh::Face_index;
using HalfedgeIndex = SurfaceMesh::Halfedge_index;

namespace {

SurfaceMesh toSurfaceMesh(const TriangleMesh& m) {
  SurfaceMesh sm;
  sm.reserve(m.vertices.size(), m.faces.size() * 3 / 2, m.faces.size());
  for (const auto& v : m.vertices) sm.add_vertex(Kernel::Point_3(v.x(), v.y(), v.z()));
  for (size_t f = 0; f < m.faces.size(); ++f) {
    const auto& t = m.faces[f];
    if (sm.add_face(VertexIndex(t[0]), VertexIndex(t[1]), VertexIndex(t[2])) == SurfaceMesh::null_face())
      throw Error("mesh", "face " + std::to_string(f) + " makes the mesh non-manifold; run the mesh cleanup first");
  }
  return sm;
}

// The border halfedge that leaves the hole's first vertex towards its second (the hole on its face side).
HalfedgeIndex borderHalfedge(const SurfaceMesh& sm, const Hole& hole) {
  const VertexIndex a(hole.loop[0]), b(hole.loop[1 % hole.loop.size()]);
  for (HalfedgeIndex h : sm.halfedges_around_target(sm.halfedge(a))) {
    const HalfedgeIndex out = sm.opposite(h);  // leaves a
    if (sm.is_border(out) && sm.target(out) == b) return out;
    if (sm.is_border(h) && sm.source(h) == b) return h;
  }
  for (HalfedgeIndex h : sm.halfedges_around_target(sm.halfedge(a)))
    if (sm.is_border(h)) return h;
  return SurfaceMesh::null_halfedge();
}

bool patchCutsSurface(const SurfaceMesh& sm, const std::vector<FaceIndex>& patch) {
  // The patch against itself and against every face near it (inside its box, enlarged by a tenth).
  CGAL::Bbox_3 box;
  for (FaceIndex f : patch)
    for (VertexIndex v : sm.vertices_around_face(sm.halfedge(f))) box += sm.point(v).bbox();
  const double pad = 0.1 * std::max({box.xmax() - box.xmin(), box.ymax() - box.ymin(), box.zmax() - box.zmin()});
  box = CGAL::Bbox_3(box.xmin() - pad, box.ymin() - pad, box.zmin() - pad, box.xmax() + pad, box.ymax() + pad, box.zmax() + pad);
  std::vector<FaceIndex> near;
  for (FaceIndex f : sm.faces()) {
    CGAL::Bbox_3 fb;
    for (VertexIndex v : sm.vertices_around_face(sm.halfedge(f))) fb += sm.point(v).bbox();
    if (CGAL::do_overlap(box, fb)) near.push_back(f);
  }
  std::vector<std::pair<FaceIndex, FaceIndex>> hits;
  PMP::self_intersections(near, sm, std::back_inserter(hits));
  const std::unordered_set<uint32_t> mine = [&] {
    std::unordered_set<uint32_t> s;
    for (FaceIndex f : patch) s.insert(uint32_t(f));
    return s;
  }();
  for (const auto& [f, g] : hits)
    if (mine.count(uint32_t(f)) || mine.count(uint32_t(g))) return true;
  return false;
}

}  // namespace

size_t countSelfIntersections(const TriangleMesh& m, size_t limit) {
  const SurfaceMesh sm = toSurfaceMesh(m);
  struct Counter {
    size_t* n;
    size_t limit;
    Counter& operator*() { return *this; }
    Counter& operator++() { return *this; }
    Counter operator++(int) { return *this; }
    Counter& operator=(const std::pair<FaceIndex, FaceIndex>&) {
      if (++*n >= limit) throw std::range_error("enough");
      return *this;
    }
  };
  size_t n = 0;
  try {
    PMP::self_intersections(sm.faces(), sm, Counter{&n, limit});
  } catch (const std::range_error&) {
  }
  return n;
}

std::vector<FillResult> fillHoles(TriangleMesh& m, const std::vector<Hole>& holes, const std::vector<int>& ids,
                                  const FillOptions& o, const Progress& progress) {
  o.check();
  SurfaceMesh sm = toSurfaceMesh(m);
  const size_t original_vertices = m.vertices.size();
  std::vector<FillResult> results;
  std::vector<std::array<uint8_t, 3>> new_colors;  // for vertices added, in order of index
  for (size_t i = 0; i < ids.size(); ++i) {
    progress.check();
    progress.report(double(i) / double(ids.size()), "filling hole " + std::to_string(ids[i]));
    const auto start = std::chrono::steady_clock::now();
    FillResult r;
    r.hole = ids[i];
    auto it = std::find_if(holes.begin(), holes.end(), [&](const Hole& h) { return h.id == ids[i]; });
    if (it == holes.end()) {
      r.reason = "no hole " + std::to_string(ids[i]) + " (the mesh has " + std::to_string(holes.size()) + ")";
    } else if ([&] {
                 // A rim that passes twice through one place (a pinched vertex split in two by the
                 // repair) would be closed by a face of zero area.
                 std::vector<std::array<float, 3>> at;
                 for (int v : it->loop) at.push_back({m.vertices[v].x(), m.vertices[v].y(), m.vertices[v].z()});
                 std::sort(at.begin(), at.end());
                 return std::adjacent_find(at.begin(), at.end()) != at.end();
               }()) {
      r.reason = "its rim touches itself at a pinched vertex";
    } else if (it->edges() > o.max_edges) {
      r.reason = "its boundary has " + std::to_string(it->edges()) + " edges, over the limit of " + std::to_string(o.max_edges);
    } else {
      const HalfedgeIndex h = borderHalfedge(sm, *it);
      if (h == SurfaceMesh::null_halfedge() || !sm.is_border(h)) {
        r.reason = "its boundary is no longer open (filled already?)";
      } else {
        // The smooth patch first; where it would cut the surface (a fairing that bulges into a
        // nearby fold), flatter ones: refined but not faired, then the boundary's triangulation alone.
        enum class Kind { RefineFair, Refine, Plain };
        std::vector<Kind> kinds;
        if (o.refine && o.fair) kinds.push_back(Kind::RefineFair);
        if (o.refine) kinds.push_back(Kind::Refine);
        kinds.push_back(Kind::Plain);
        for (size_t k = 0; k < kinds.size() && !r.filled; ++k) {
          const HalfedgeIndex border = k == 0 ? h : borderHalfedge(sm, *it);
          if (border == SurfaceMesh::null_halfedge() || !sm.is_border(border)) break;
          std::vector<FaceIndex> patch;
          std::vector<VertexIndex> added;
          bool ok = false;
          if (kinds[k] == Kind::RefineFair) {
            ok = std::get<0>(PMP::triangulate_refine_and_fair_hole(sm, border, std::back_inserter(patch), std::back_inserter(added)));
          } else if (kinds[k] == Kind::Refine) {
            PMP::triangulate_and_refine_hole(sm, border, std::back_inserter(patch), std::back_inserter(added));
            ok = !patch.empty();
          } else {
            PMP::triangulate_hole(sm, border, std::back_inserter(patch));
            ok = !patch.empty();
          }
          std::string why;
          if (!ok && !patch.empty()) {
            why = "fairing failed (the patch could not be made smooth)";
          } else if (patch.empty()) {
            why = "no triangulation of its boundary was found";
          } else if (patchCutsSurface(sm, patch)) {
            why = "the patch would cut through the surface (self-intersection)";
          } else {
            r.filled = true;
            r.new_faces = patch.size();
            r.new_vertices = added.size();
            r.method = kinds[k] == Kind::RefineFair ? "smooth" : kinds[k] == Kind::Refine ? "refined, not smoothed" : "flat";
          }
          if (!r.filled) {
            if (r.reason.empty()) r.reason = why;  // the first reason is the one a user can act on
            for (FaceIndex f : patch)
              if (!sm.is_removed(f)) CGAL::Euler::remove_face(sm.halfedge(f), sm);
            if (patch.empty()) break;  // every kind starts from the same triangulation
          }
        }
        if (r.filled && !r.reason.empty())
          logInfo("hole ", r.hole, ": the smooth patch was refused (", r.reason, "); filled by a ", r.method, " one");
        if (r.filled) r.reason.clear();
      }
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!r.filled) logWarn("hole ", r.hole, " not filled: ", r.reason);
    results.push_back(r);
  }
  // Colours of new vertices: the mean colour of the loop they close (per hole; cheap and never black).
  sm.collect_garbage();
  TriangleMesh out;
  out.vertices.reserve(sm.number_of_vertices());
  for (VertexIndex v : sm.vertices()) {
    const auto& p = sm.point(v);
    out.vertices.emplace_back(float(p.x()), float(p.y()), float(p.z()));
  }
  for (FaceIndex f : sm.faces()) {
    Eigen::Vector3i t;
    int k = 0;
    for (VertexIndex v : sm.vertices_around_face(sm.halfedge(f))) t[k++] = int(uint32_t(v));
    out.faces.push_back(t);
  }
  if (m.hasColors()) {
    // Vertices below original_vertices kept their index (patches only add); new ones average their
    // already coloured neighbours, sweeping until every new vertex has a colour.
    std::vector<Eigen::Vector3f> colour(out.vertices.size(), Eigen::Vector3f(128, 128, 128));
    std::vector<bool> known(out.vertices.size(), false);
    for (size_t v = 0; v < std::min(original_vertices, out.vertices.size()); ++v)
      colour[v] = Eigen::Vector3f(m.colors[v][0], m.colors[v][1], m.colors[v][2]), known[v] = true;
    spreadToUnknownVertices(out.faces, colour, known, Eigen::Vector3f(Eigen::Vector3f::Zero()));
    out.colors.resize(out.vertices.size());
    for (size_t v = 0; v < out.vertices.size(); ++v)
      out.colors[v] = {uint8_t(colour[v].x() + 0.5f), uint8_t(colour[v].y() + 0.5f), uint8_t(colour[v].z() + 0.5f)};
  }
  out.computeVertexNormals();
  m = std::move(out);
  progress.report(1.0, "holes filled");
  return results;
}

void FillOptions::check() const { requireAtLeast("holes.max_edges", static_cast<double>(max_edges), 3); }

}  // namespace parallax
