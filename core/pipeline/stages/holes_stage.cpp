// holes: lists every boundary loop of mesh/mesh.ply in mesh/holes.json, fills the small ones
// automatically and the ones asked for by hand (mesh/hole_edits.json), and writes mesh/mesh_filled.ply.
#include <algorithm>
#include <set>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/log.h"
#include "io/ply_mesh.h"
#include "mesh/holes.h"
#include "mesh/mesh_cleanup.h"
#include "pipeline/hole_edits.h"
#include "pipeline/param_binding.h"
#include "pipeline/stage.h"
#include "tasks/task_record.h"

namespace parallax {

namespace {

// The stage's parameters, bound to the options they fill (pipeline/param_binding.h).
struct HolesParams {
  bool auto_fill = true;
  double max_auto_size = 0.1;  // share of the model's size (its bounding box diagonal)
  FillOptions fill;
};

const BoundSchema<HolesParams>& bound() {
  static const BoundSchema<HolesParams> s = [] {
    using P = HolesParams;
    BoundSchema<P> b("holes", "Holes");
    b.add(&P::auto_fill, "auto_fill", "Fill small holes automatically", "fill small holes automatically");
    b.add(&P::max_auto_size, "max_auto_size", "Largest hole filled automatically",
          "holes whose rim is shorter than this share of the model's size are filled automatically")
        .range(0.0, 10.0).units("share");
    b.add(member(&P::fill, &FillOptions::refine), "refine", "Match the surrounding triangle size", "give the patch as many triangles as the surface around it")
        .more();
    b.add(member(&P::fill, &FillOptions::fair), "fair", "Blend the patch into the surface", "bend the patch so it continues the surface smoothly").more();
    b.add(member(&P::fill, &FillOptions::max_edges), "max_edges", "Largest rim ever filled", "never fill a hole whose rim has more edges than this")
        .more().range(3, 1000000).units("edges");
    return b;
  }();
  return s;
}

class HolesStage : public Stage {
 public:
  const StageSchema& schema() const override { return bound().schema(); }

  std::string externalFingerprint(const Project& project, const nlohmann::json&) const override { return holeEditsFingerprint(project); }

  std::vector<std::filesystem::path> outputs(const Project& project) const override {
    return {project.meshDir() / "mesh_filled.ply", project.meshDir() / "holes.json"};
  }

  nlohmann::json run(Project& project, const nlohmann::json& params, const Progress& progress) const override {
    const auto in = project.meshDir() / "mesh.ply";
    if (!std::filesystem::exists(in)) throw Error(in.string(), "no mesh (run mesh first)");
    // Whether the mesh cuts through itself is checked once per mesh.ply (seconds on a million faces),
    // not again for every fill by hand.
    const auto cache = project.meshDir() / ".self_intersections.json";
    const std::string key = fileStamp(in);
    long long crossing = -1;
    if (std::filesystem::exists(cache)) {
      try {
        const auto j = nlohmann::json::parse(readTextFile(cache));
        if (j.value("mesh", std::string()) == key) crossing = j.value("self_intersections", -1LL);
      } catch (const std::exception&) {
      }
    }
    const auto meshed = project.stages.find("mesh");
    const size_t pieces = meshed == project.stages.end() ? 0 : meshed->second.summary.value("removed_small_components", size_t(0));
    const nlohmann::json summary =
        processHoles(readMeshPly(in), readHoleEdits(project), params, project.meshDir(), progress, crossing, pieces);
    writeTextAtomic(cache, nlohmann::json{{"mesh", key}, {"self_intersections", summary["self_intersections"]}}.dump() + "\n");
    return summary;
  }
};

}  // namespace

nlohmann::json processHoles(TriangleMesh mesh, const std::vector<HoleEdit>& edits, const nlohmann::json& params,
                            const std::filesystem::path& dir, const Progress& progress, long long known_self_intersections,
                            size_t small_pieces_removed) {
  if (mesh.faces.empty()) throw Error("mesh", "has no faces");
  CleanupReport repaired;
  repairManifold(mesh, repaired);
  const MeshTopology before = analyseTopology(mesh);
  // A surface that cuts through itself is not refused (the fills can still be right), but said.
  const size_t crossing = known_self_intersections >= 0 ? size_t(known_self_intersections) : countSelfIntersections(mesh, 1000);
  if (crossing > 0)
    logWarn("holes: the mesh cuts through itself (", crossing >= 1000 ? "1000 or more" : std::to_string(crossing),
            " pairs of faces); fills near those places may be refused");
  std::vector<Hole> holes = findHoles(mesh);
  Eigen::Vector3f lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const auto& v : mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  const double size = (hi - lo).norm();
  const HolesParams p = bound().read(params);
  const FillOptions& fo = p.fill;
  std::vector<int> ids;
  std::set<int> automatic, manual;
  if (p.auto_fill)
    for (const auto& h : holes)
      if (h.perimeter <= p.max_auto_size * size && h.edges() <= fo.max_edges)
        ids.push_back(h.id), automatic.insert(h.id);
  for (const auto& e : edits)
    if (!automatic.count(e.hole) && manual.insert(e.hole).second) ids.push_back(e.hole);
  const std::vector<FillResult> fills = fillHoles(mesh, holes, ids, fo, progress.sub(0.05, 0.95));
  const MeshTopology after = analyseTopology(mesh);
  if (after.non_manifold_edges || after.non_manifold_vertices)
    throw Error("holes", "filling left the mesh non-manifold (a bug; please report it with this mesh)");
  nlohmann::json list = nlohmann::json::array();
  size_t filled = 0, refused = 0;
  double fill_seconds = 0;
  for (const auto& h : holes) {
    nlohmann::json j = h.toJson();
    j["status"] = "open";
    for (const auto& f : fills)
      if (f.hole == h.id) {
        j["status"] = f.filled ? (automatic.count(h.id) ? "filled automatically" : "filled by hand") : "refused";
        if (!f.filled) j["reason"] = f.reason;
      }
    list.push_back(j);
  }
  nlohmann::json fill_list = nlohmann::json::array();
  for (const auto& f : fills) {
    fill_list.push_back(f.toJson());
    (f.filled ? filled : refused)++;
    fill_seconds += f.seconds;
  }
  nlohmann::json topology_before = topologyJson(before);
  topology_before["small_pieces_removed"] = small_pieces_removed;
  const nlohmann::json report{{"holes", list},         {"fills", fill_list},
                              {"before", topology_before}, {"after", topologyJson(after)},
                              {"model_size", size},     {"self_intersections", crossing}};
  ensureWritableDir(dir);
  writeMeshPly(mesh, dir / "mesh_filled.ply");
  writeTextAtomic(dir / "holes.json", report.dump(1) + "\n");
  logInfo("holes: ", holes.size(), " found, ", filled, " filled, ", refused, " refused; ", after.boundary_loops,
          " open after, watertight ", after.watertight() ? "yes" : "no");
  return {{"holes", holes.size()},          {"filled", filled},
          {"refused", refused},             {"open_after", after.boundary_loops},
          {"watertight", after.watertight()}, {"faces", after.faces},
          {"vertices", after.vertices},     {"components", after.components},
          {"euler_before", before.euler},   {"euler_after", after.euler},
          {"self_intersections", crossing}, {"fill_seconds", fill_seconds}};
}

std::unique_ptr<Stage> makeHolesStage() { return std::make_unique<HolesStage>(); }

}  // namespace parallax
