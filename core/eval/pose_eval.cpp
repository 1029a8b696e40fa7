#include "eval/pose_eval.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include "base/error.h"
#include "geometry/pose_estimation.h"
#include "io/model_io.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {
std::string baseName(const std::string& n) { return fs::path(n).filename().string(); }

GroundTruth readMiddlebury(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw Error(p.string(), "cannot open ground truth");
  GroundTruth gt;
  int n = 0;
  in >> n;
  std::string name;
  while (in >> name) {
    double v[21];
    for (double& x : v)
      if (!(in >> x)) throw Error(p.string(), "truncated line for " + name);
    Eigen::Matrix3d R;
    R << v[9], v[10], v[11], v[12], v[13], v[14], v[15], v[16], v[17];
    const Eigen::Vector3d t(v[18], v[19], v[20]);
    gt[name] = {R, -R.transpose() * t};
  }
  return gt;
}

GroundTruth readStrecha(const fs::path& dir) {
  GroundTruth gt;
  if (!fs::is_directory(dir)) throw Error(dir.string(), "strecha ground truth must be a folder of .camera files");
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string fn = e.path().filename().string();
    if (e.path().extension() != ".camera") continue;
    std::ifstream in(e.path());
    double v[26];
    for (double& x : v)
      if (!(in >> x)) throw Error(e.path().string(), "expected 26 numbers");
    Eigen::Matrix3d Rcw;  // camera -> world
    Rcw << v[12], v[13], v[14], v[15], v[16], v[17], v[18], v[19], v[20];
    gt[fn.substr(0, fn.size() - 7)] = {Rcw.transpose(), Eigen::Vector3d(v[21], v[22], v[23])};
  }
  return gt;
}

GroundTruth readKitti(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw Error(p.string(), "cannot open ground truth");
  GroundTruth gt;
  std::string line;
  int i = 0;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    double v[12];
    bool ok = true;
    for (double& x : v) ok = ok && static_cast<bool>(ss >> x);
    if (!ok) continue;
    Eigen::Matrix3d Rcw;
    Rcw << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", i++);
    gt[name] = {Rcw.transpose(), Eigen::Vector3d(v[3], v[7], v[11])};
  }
  return gt;
}

// Robovision ring: images/extrinsics_cameraNN.txt holds one line, 3x4 [R|T] camera -> world.
GroundTruth readRobovision(const fs::path& dir) {
  GroundTruth gt;
  if (!fs::is_directory(dir)) throw Error(dir.string(), "robovision ground truth must be the images folder");
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string fn = e.path().filename().string();
    if (fn.rfind("extrinsics_camera", 0) != 0) continue;
    std::ifstream in(e.path());
    double v[12];
    for (double& x : v)
      if (!(in >> x)) throw Error(e.path().string(), "expected 12 numbers");
    Eigen::Matrix3d Rcw;
    Rcw << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    const std::string id = fn.substr(17, fn.size() - 17 - 4);  // "NN"
    gt["image_camera" + id + ".png"] = {Rcw.transpose(), Eigen::Vector3d(v[3], v[7], v[11])};
  }
  return gt;
}

GroundTruth readColmapGt(const fs::path& dir) {
  const Reconstruction rec = readColmapText(dir);
  GroundTruth gt;
  for (const auto& [id, img] : rec.images) gt[baseName(img.name)] = {img.R(), img.center()};
  return gt;
}

}  // namespace

GroundTruth readGroundTruth(const fs::path& path, const std::string& format) {
  if (format == "middlebury") return readMiddlebury(path);
  if (format == "strecha") return readStrecha(path);
  if (format == "kitti") return readKitti(path);
  if (format == "colmap") return readColmapGt(path);
  if (format == "robovision") return readRobovision(path);
  throw Error("ground-truth format '" + format + "'", "unknown (use middlebury, strecha, kitti, robovision or colmap)");
}

PoseEvaluation evaluatePoses(const Reconstruction& rec, const GroundTruth& gt) {
  PoseEvaluation ev;
  ev.gt_images = static_cast<int>(gt.size());
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& [n, p] : gt) centroid += p.C;
  centroid /= std::max<size_t>(1, gt.size());
  for (const auto& [n, p] : gt) ev.extent += (p.C - centroid).norm();
  ev.extent /= std::max<size_t>(1, gt.size());

  std::map<std::string, const Image*> est;
  for (const auto& [id, img] : rec.images)
    if (img.registered) est[baseName(img.name)] = &img;
  std::vector<Eigen::Vector3d> src, dst;
  std::vector<std::string> names;
  for (const auto& [n, p] : gt) {
    auto it = est.find(n);
    if (it == est.end()) continue;
    src.push_back(it->second->center());
    dst.push_back(p.C);
    names.push_back(n);
  }
  ev.registered = static_cast<int>(names.size());
  for (const auto& [n, p] : gt) {
    PoseErrorRow row;
    row.name = n;
    row.registered = est.count(n) > 0;
    ev.rows.push_back(row);
  }
  if (names.size() < 3) return ev;
  const Similarity S = estimateSimilarity(src, dst);
  std::vector<double> rot;
  double sq = 0;
  for (auto& row : ev.rows) {
    if (!row.registered) continue;
    const Image& img = *est.at(row.name);
    const GtPose& g = gt.at(row.name);
    // S maps estimate to GT (X_gt = s R_S X_est + t), so in GT coordinates the camera rotation is R_est R_S^T.
    const Eigen::Matrix3d R_in_gt = img.R() * S.R.transpose();
    row.rotation_deg = rotationAngleDeg(R_in_gt * g.R.transpose());
    row.centre_error = (S.apply(img.center()) - g.C).norm();
    rot.push_back(row.rotation_deg);
    sq += row.centre_error * row.centre_error;
    ev.centre_max = std::max(ev.centre_max, row.centre_error);
  }
  ev.rotation_mean_deg = std::accumulate(rot.begin(), rot.end(), 0.0) / rot.size();
  ev.rotation_max_deg = *std::max_element(rot.begin(), rot.end());
  std::nth_element(rot.begin(), rot.begin() + rot.size() / 2, rot.end());
  ev.rotation_median_deg = rot[rot.size() / 2];
  ev.centre_rms = std::sqrt(sq / names.size());
  ev.centre_rms_percent = ev.extent > 0 ? 100.0 * ev.centre_rms / ev.extent : 0;
  return ev;
}

nlohmann::json PoseEvaluation::toJson() const {
  nlohmann::json j;
  j["gt_images"] = gt_images;
  j["registered"] = registered;
  j["extent"] = extent;
  j["rotation_mean_deg"] = rotation_mean_deg;
  j["rotation_median_deg"] = rotation_median_deg;
  j["rotation_max_deg"] = rotation_max_deg;
  j["centre_rms"] = centre_rms;
  j["centre_rms_percent"] = centre_rms_percent;
  j["centre_max"] = centre_max;
  for (const auto& r : rows) {
    nlohmann::json jr{{"name", r.name}, {"registered", r.registered}};
    if (r.registered) {
      jr["rotation_deg"] = r.rotation_deg;
      jr["centre_error"] = r.centre_error;
    }
    j["images"].push_back(jr);
  }
  return j;
}

// By atan2 of sine and cosine, not acos of the trace: acos loses half the digits near zero, where the
// errors of a good model are (1e-6 deg of rounding noise on an exact rotation).
double rotationAngleDeg(const Eigen::Matrix3d& R) {
  const double sine = 0.5 * Eigen::Vector3d(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1)).norm();
  return std::atan2(sine, (R.trace() - 1) / 2) * 180.0 / M_PI;
}

}  // namespace parallax
