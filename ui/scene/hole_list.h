#pragma once
// The holes stage's listing (mesh/holes.json) as the GUI's Holes panel and viewport use it: each
// hole's size, place, status and rim, and which one a point on the screen is nearest to.
#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace parallax {

struct HoleInfo {
  int id = -1;
  size_t edges = 0;
  double perimeter = 0, area = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
  std::string status;  // "open", "filled automatically", "filled by hand", "refused"
  std::string reason;  // why a fill was refused
  std::vector<Eigen::Vector3f> rim;
  bool open() const { return status == "open" || status == "refused"; }
};

struct HoleList {
  std::vector<HoleInfo> holes;
  double model_size = 0;
  bool watertight = false;
  size_t open = 0;
  const HoleInfo* find(int id) const;
};

// Empty when the file does not exist; throws Error naming the file when it cannot be read.
HoleList readHoleList(const std::filesystem::path& holes_json);

// The open hole whose rim passes nearest to a screen point, within max_distance pixels; -1 when
// none. project maps a world point to screen pixels (false when it is behind the eye).
int nearestHole(const HoleList& list, const Eigen::Vector2d& screen,
                const std::function<bool(const Eigen::Vector3d&, Eigen::Vector2d&)>& project, double max_distance);

}  // namespace parallax
