#include "io/known_cameras.h"

#include <cmath>

#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "base/atomic_file.h"
#include "base/error.h"
#include "io/model_io.h"
#include "io/kitti_calib.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {

// An image side from a number in a file: a whole number of pixels in a plausible range (a cast of
// 1e26 to int is undefined; found by fuzz_known_cameras).
int imageSide(double v, const fs::path& file) {
  if (!(v >= 0 && v <= 1e6)) throw Error(file.string(), "implausible image size " + std::to_string(v));
  return static_cast<int>(v);
}

Camera pinhole(double fx, double fy, double cx, double cy, int w, int h) {
  Camera c;
  c.model = CameraModel::Pinhole;
  c.width = w;
  c.height = h;
  c.params = {fx, fy, cx, cy};
  return c;
}

std::vector<KnownCamera> readMiddlebury(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw Error(p.string(), "cannot open the cameras file");
  int count = 0;
  if (!(in >> count) || count <= 0) throw Error(p.string(), "expected the number of cameras on the first line");
  std::vector<KnownCamera> out;
  std::string name;
  while (in >> name) {
    double v[21];
    for (double& x : v)
      if (!(in >> x)) throw Error(p.string(), "truncated line for " + name + " (expected name and 21 numbers)");
    KnownCamera k;
    k.name = name;
    k.camera = pinhole(v[0], v[4], v[2], v[5], 0, 0);
    k.R << v[9], v[10], v[11], v[12], v[13], v[14], v[15], v[16], v[17];
    k.t = Eigen::Vector3d(v[18], v[19], v[20]);
    out.push_back(k);
  }
  if (static_cast<int>(out.size()) != count)
    throw Error(p.string(), "says " + std::to_string(count) + " cameras but holds " + std::to_string(out.size()));
  return out;
}

std::vector<KnownCamera> readStrecha(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw Error(dir.string(), "strecha cameras must be a folder of <image>.camera files");
  std::vector<KnownCamera> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".camera") continue;
    std::ifstream in(e.path());
    double v[26];
    for (double& x : v)
      if (!(in >> x)) throw Error(e.path().string(), "expected 26 numbers (K, distortion, R, C, width height)");
    KnownCamera k;
    k.name = e.path().stem().string();
    k.camera = pinhole(v[0], v[4], v[2], v[5], imageSide(v[24], e.path()), imageSide(v[25], e.path()));
    Eigen::Matrix3d Rcw;
    Rcw << v[12], v[13], v[14], v[15], v[16], v[17], v[18], v[19], v[20];
    k.R = Rcw.transpose();
    k.t = -k.R * Eigen::Vector3d(v[21], v[22], v[23]);
    out.push_back(k);
  }
  if (out.empty()) throw Error(dir.string(), "no .camera files here");
  return out;
}

// HALCON internal parameters: "Name:short:\tvalue;" lines.
std::map<std::string, double> readHalcon(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw Error(p.string(), "cannot open");
  std::map<std::string, double> v;
  const std::regex re(R"(^\s*([A-Za-z][A-Za-z0-9]*)\s*:\s*[A-Za-z0-9]+\s*:\s*([-+0-9.eE]+)\s*;)");
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, re)) {
      try {
        v[m[1]] = std::stod(m[2]);
      } catch (const std::exception&) {  // "1e999", "--": found by fuzz_known_cameras
        throw Error(p.string(), "parameter " + std::string(m[1]) + " is not a number (" + std::string(m[2]) + ")");
      }
    }
  }
  for (const char* key : {"Focus", "Sx", "Sy", "Cx", "Cy", "ImageWidth", "ImageHeight"})
    if (!v.count(key)) throw Error(p.string(), std::string("no ") + key + " parameter");
  return v;
}

std::vector<KnownCamera> readRobovision(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw Error(dir.string(), "robovision cameras must be the images folder (intrinsics_/extrinsics_cameraNN.txt)");
  std::vector<KnownCamera> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string fn = e.path().filename().string();
    if (fn.rfind("extrinsics_camera", 0) != 0 || e.path().extension() != ".txt") continue;
    const std::string id = fn.substr(17, fn.size() - 17 - 4);
    const fs::path intr = dir / ("intrinsics_camera" + id + ".txt");
    if (!fs::exists(intr)) throw Error(intr.string(), "missing (needed for " + fn + ")");
    const auto h = readHalcon(intr);
    if ((h.count("Poly1") && h.at("Poly1") != 0) || (h.count("Poly2") && h.at("Poly2") != 0))
      throw Error(intr.string(), "has lens distortion; only undistorted HALCON cameras are supported");
    std::ifstream in(e.path());
    double v[12];
    for (double& x : v)
      if (!(in >> x)) throw Error(e.path().string(), "expected 12 numbers (3x4 [R|T], camera to world)");
    KnownCamera k;
    k.name = "image_camera" + id + ".png";
    k.camera = pinhole(h.at("Focus") / h.at("Sx"), h.at("Focus") / h.at("Sy"), h.at("Cx"), h.at("Cy"),
                       imageSide(h.at("ImageWidth"), intr), imageSide(h.at("ImageHeight"), intr));
    Eigen::Matrix3d Rcw;
    Rcw << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    k.R = Rcw.transpose();
    k.t = -k.R * Eigen::Vector3d(v[3], v[7], v[11]);
    out.push_back(k);
  }
  if (out.empty()) throw Error(dir.string(), "no extrinsics_cameraNN.txt files here");
  return out;
}

std::vector<KnownCamera> readColmap(const fs::path& dir) {
  const Reconstruction rec = readColmapText(dir);
  std::vector<KnownCamera> out;
  for (const auto& [id, img] : rec.images) {
    if (!img.registered) continue;
    KnownCamera k;
    k.name = img.name;
    k.camera = rec.cameras.at(img.camera_id);
    k.R = img.R();
    k.t = img.t;
    out.push_back(k);
  }
  if (out.empty()) throw Error(dir.string(), "the model has no images");
  return out;
}

// A KITTI odometry sequence: path is its folder (calib.txt and poses.txt) or its poses.txt (with
// calib.txt beside it); the left camera P0 of frame i is image NNNNNN.png.
std::vector<KnownCamera> readKitti(const fs::path& path) {
  const fs::path dir = fs::is_directory(path) ? path : path.parent_path();
  const fs::path poses = fs::is_directory(path) ? dir / "poses.txt" : path;
  const StereoRig rig = readKittiCalib(dir / "calib.txt");
  std::vector<KnownCamera> out;
  const auto p = readKittiPoses(poses);
  for (size_t i = 0; i < p.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06zu.png", i);
    KnownCamera k;
    k.name = name;
    k.camera = pinhole(rig.fx, rig.fy, rig.cx, rig.cy, 0, 0);
    k.R = p[i].first;
    k.t = p[i].second;
    out.push_back(k);
  }
  return out;
}

}  // namespace

std::vector<KnownCamera> readKnownCameras(const fs::path& path, const std::string& format) {
  if (!fs::exists(path)) throw Error(path.string(), "not found");
  std::vector<KnownCamera> out;
  if (format == "colmap") out = readColmap(path);
  else if (format == "middlebury") out = readMiddlebury(path);
  else if (format == "strecha") out = readStrecha(path);
  else if (format == "robovision") out = readRobovision(path);
  else if (format == "kitti") out = readKitti(path);
  else if (format == "intrinsics") {
    // A user's own calibration: intrinsics per photo and no poses (import-cameras --intrinsics-only).
    for (const auto& [name, cam] : readKnownIntrinsics(path)) {
      KnownCamera k;
      k.name = name;
      k.camera = cam;
      k.R.setIdentity();
      k.t.setZero();
      out.push_back(k);
    }
  } else
    throw Error("cameras format '" + format + "'", "unknown (use colmap, middlebury, strecha, robovision, kitti or intrinsics)");
  for (const auto& k : out) {
    const double det = k.R.determinant();
    if (!(std::abs(det - 1.0) < 1e-3) || !((k.R * k.R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-3))
      throw Error(path.string(), "the rotation of " + k.name + " is not a rotation matrix");
    if (!(k.camera.focalX() > 0 && k.camera.focalY() > 0)) throw Error(path.string(), "the focal length of " + k.name + " is not positive");
  }
  return out;
}

namespace {
// Values no lens has: refused with the photo's name rather than left to break bundle adjustment.
void checkPhysical(const Camera& c, const std::string& name, const fs::path& path) {
  for (double v : c.params)
    if (!std::isfinite(v)) throw Error(path.string(), name + ": a camera parameter is not a number");
  const double side = std::max(c.width, c.height);
  if (!(c.focalX() > 0.05 * side && c.focalY() > 0.05 * side && c.focalX() < 100 * side && c.focalY() < 100 * side))
    throw Error(path.string(), name + ": focal length " + std::to_string(c.focalX()) + " px is impossible for a " +
                                   std::to_string(c.width) + "x" + std::to_string(c.height) + " photo");
  if (!(c.cx() >= 0 && c.cx() <= c.width && c.cy() >= 0 && c.cy() <= c.height))
    throw Error(path.string(), name + ": principal point (" + std::to_string(c.cx()) + ", " + std::to_string(c.cy()) +
                                   ") lies outside the " + std::to_string(c.width) + "x" + std::to_string(c.height) + " photo");
  // Radial and tangential terms: what follows the pinhole part of the model.
  const size_t pinhole = c.model == CameraModel::Pinhole || c.model == CameraModel::OpenCV ? 4 : 3;
  for (size_t i = pinhole; i < c.params.size(); ++i)
    if (std::abs(c.params[i]) > 1.5)
      throw Error(path.string(), name + ": distortion coefficient " + std::to_string(c.params[i]) + " is beyond any real lens (|k| <= 1.5)");
}
}  // namespace

void writeKnownIntrinsics(const fs::path& path, const std::map<std::string, Camera>& cameras) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, c] : cameras)
    j[name] = {{"model", cameraModelName(c.model)}, {"width", c.width}, {"height", c.height}, {"params", c.params}};
  writeTextAtomic(path, j.dump(2) + "\n");
}

std::map<std::string, Camera> readKnownIntrinsics(const fs::path& path) {
  if (!fs::exists(path)) throw Error(path.string(), "not found: sfm.keep_intrinsics needs import-cameras --intrinsics-only first");
  std::map<std::string, Camera> out;
  try {
    const auto j = nlohmann::json::parse(readTextFile(path));
    for (auto it = j.begin(); it != j.end(); ++it) {
      Camera c;
      c.model = cameraModelFromName(it.value().at("model").get<std::string>());
      c.width = imageSide(it.value().at("width").get<double>(), path);
      c.height = imageSide(it.value().at("height").get<double>(), path);
      c.params = it.value().at("params").get<std::vector<double>>();
      if (static_cast<int>(c.params.size()) != cameraModelParamCount(c.model)) throw Error(path.string(), it.key() + ": wrong number of camera parameters");
      checkPhysical(c, it.key(), path);
      out[it.key()] = c;
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string(), std::string("malformed: ") + e.what());
  }
  return out;
}

}  // namespace parallax
