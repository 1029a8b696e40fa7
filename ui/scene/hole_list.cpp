#include "scene/hole_list.h"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "base/atomic_file.h"
#include "base/error.h"

namespace parallax {

const HoleInfo* HoleList::find(int id) const {
  for (const auto& h : holes)
    if (h.id == id) return &h;
  return nullptr;
}

HoleList readHoleList(const std::filesystem::path& path) {
  HoleList list;
  if (!std::filesystem::exists(path)) return list;
  try {
    const auto j = nlohmann::json::parse(readTextFile(path));
    list.model_size = j.value("model_size", 0.0);
    if (j.contains("after")) list.watertight = j["after"].value("watertight", false);
    for (const auto& h : j.at("holes")) {
      HoleInfo info;
      info.id = h.at("id").get<int>();
      info.edges = h.value("boundary_edges", size_t(0));
      info.perimeter = h.value("perimeter", 0.0);
      info.area = h.value("area", 0.0);
      const auto c = h.at("centre"), n = h.at("normal");
      info.centre = Eigen::Vector3d(c[0], c[1], c[2]);
      info.normal = Eigen::Vector3d(n[0], n[1], n[2]);
      info.status = h.value("status", std::string("open"));
      info.reason = h.value("reason", std::string());
      if (h.contains("rim"))
        for (const auto& p : h["rim"]) info.rim.emplace_back(p[0].get<float>(), p[1].get<float>(), p[2].get<float>());
      if (info.open()) ++list.open;
      list.holes.push_back(std::move(info));
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string(), std::string("cannot read the hole list: ") + e.what());
  }
  return list;
}

int nearestHole(const HoleList& list, const Eigen::Vector2d& s,
                const std::function<bool(const Eigen::Vector3d&, Eigen::Vector2d&)>& project, double max_distance) {
  int best = -1;
  double best_d = max_distance;
  for (const auto& h : list.holes) {
    if (!h.open() || h.rim.empty()) continue;
    Eigen::Vector2d prev;
    bool have_prev = project(h.rim.back().cast<double>(), prev);
    for (const auto& p : h.rim) {
      Eigen::Vector2d cur;
      const bool have = project(p.cast<double>(), cur);
      if (have && have_prev) {
        // Distance from the click to the rim's segment on the screen.
        const Eigen::Vector2d ab = cur - prev;
        const double t = ab.squaredNorm() > 0 ? std::clamp((s - prev).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
        const double d = (prev + t * ab - s).norm();
        if (d < best_d) best_d = d, best = h.id;
      }
      prev = cur;
      have_prev = have;
    }
  }
  return best;
}

}  // namespace parallax
