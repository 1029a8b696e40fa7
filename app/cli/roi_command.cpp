// parallax-cli roi: the region of interest of a project, shown or set (the box the dense stage
// keeps, see mvs/region_of_interest.h). A box set here is project/roi.json, and dense.roi names it.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "base/atomic_file.h"
#include "base/error.h"
#include "commands.h"
#include "scene/oriented_box.h"

namespace parallax::cli {

namespace fs = std::filesystem;

namespace {

void printBox(const OrientedBox& b, const std::string& from) {
  std::printf("Region of interest (%s):\n  centre %.6g %.6g %.6g\n  size   %.6g %.6g %.6g\n", from.c_str(), b.centre.x(), b.centre.y(),
              b.centre.z(), b.size.x(), b.size.y(), b.size.z());
  for (int i = 0; i < 3; ++i) std::printf("  axis %d %.6f %.6f %.6f\n", i, b.axes(i, 0), b.axes(i, 1), b.axes(i, 2));
}

int showRegion(Project& project) {
  const std::string roi = project.stage("dense").params.value("roi", std::string("off"));
  const fs::path estimated = project.denseDir() / "roi.json";
  if (roi != "off" && roi != "auto") {
    printBox(OrientedBox::fromJson(readJsonFile(roi, "region of interest"), roi), "set by hand, " + roi);
  } else if (roi == "auto" && fs::exists(estimated)) {
    printBox(OrientedBox::fromJson(readJsonFile(estimated, "region of interest"), estimated.string()), "automatic, " + estimated.string());
  } else {
    std::printf("Region of interest: %s\n", roi == "auto" ? "automatic, not estimated yet (run dense)" : "none (every point is kept)");
  }
  return kOk;
}

}  // namespace

int cmdRoi(const RoiRequest& r) {
  if (!Project::exists(r.project_dir)) throw Error(r.project_dir, "no project here");
  const ProjectLock lock = lockProject(r.project_dir);
  Project project = Project::open(r.project_dir);
  if (r.show) return showRegion(project);
  std::string roi = r.mode;
  if (!r.set.empty()) {
    if (r.set.size() != 6) throw Error("roi --set", "needs six numbers: the centre x y z and the size sx sy sz");
    OrientedBox box;
    box.centre = Eigen::Vector3d(r.set[0], r.set[1], r.set[2]);
    box.size = Eigen::Vector3d(r.set[3], r.set[4], r.set[5]);
    if (!r.rotation.empty()) {
      if (r.rotation.size() != 3) throw Error("roi --rotation", "needs three angles in degrees (about x, then y, then z)");
      const double k = M_PI / 180.0;
      const Eigen::Matrix3d R = (Eigen::AngleAxisd(r.rotation[2] * k, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(r.rotation[1] * k, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(r.rotation[0] * k, Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix();
      box.axes = R.transpose();  // rows: the box's axes in the model's frame
    }
    const fs::path file = fs::absolute(project.dir() / "roi.json");
    const nlohmann::json j = box.toJson();
    OrientedBox::fromJson(j, "roi --set");  // a box of no size is refused before anything is written
    writeTextAtomic(file, j.dump(2) + "\n");
    roi = file.string();
  }
  if (roi.empty()) throw Error("roi", "say --show, --set cx cy cz sx sy sz, --auto or --off");
  project.stage("dense").params["roi"] = roi;
  project.save();
  std::printf("dense.roi is now %s; the dense stage and those after it run again next time\n", roi.c_str());
  return kOk;
}

}  // namespace parallax::cli
