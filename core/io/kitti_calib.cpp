#include "io/kitti_calib.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "base/error.h"

namespace parallax {

namespace fs = std::filesystem;

nlohmann::json StereoRig::toJson() const {
  return {{"fx", fx}, {"fy", fy}, {"cx", cx}, {"cy", cy}, {"baseline", baseline}, {"width", width}, {"height", height}};
}

StereoRig StereoRig::fromJson(const nlohmann::json& j) {
  StereoRig r;
  try {
    r.fx = j.at("fx").get<double>();
    r.fy = j.at("fy").get<double>();
    r.cx = j.at("cx").get<double>();
    r.cy = j.at("cy").get<double>();
    r.baseline = j.at("baseline").get<double>();
    r.width = j.at("width").get<int>();
    r.height = j.at("height").get<int>();
  } catch (const nlohmann::json::exception& e) {
    throw Error("stereo rig", std::string("incomplete description (") + e.what() + ")");
  }
  if (!(r.fx > 0 && r.fy > 0 && r.baseline > 0 && r.width > 0 && r.height > 0))
    throw Error("stereo rig", "focal length, baseline and image size must be positive");
  return r;
}

namespace {

// The 12 numbers of a 3x4 matrix on one line, after an optional "Pn:" label; false when the line
// holds no numbers at all.
bool parseMatrixLine(const std::string& line, const fs::path& file, int line_no, std::string& label, Eigen::Matrix<double, 3, 4>& P) {
  std::string rest = line;
  label.clear();
  const auto colon = rest.find(':');
  if (colon != std::string::npos) {
    label = rest.substr(0, colon);
    label.erase(std::remove_if(label.begin(), label.end(), [](unsigned char c) { return std::isspace(c) != 0; }), label.end());
    rest = rest.substr(colon + 1);
  }
  std::istringstream in(rest);
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  if (v.empty() && label.empty()) return false;
  if (v.size() != 12 || !in.eof())
    throw Error(file.string() + ":" + std::to_string(line_no),
                "expected 12 numbers (a 3x4 matrix, row by row), found " + std::to_string(v.size()) + (in.eof() ? "" : " and text"));
  for (double e : v)
    if (!std::isfinite(e)) throw Error(file.string() + ":" + std::to_string(line_no), "a number is not finite");
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) P(r, c) = v[r * 4 + c];
  return true;
}

struct MatrixLine {
  std::string label;
  Eigen::Matrix<double, 3, 4> P;
  int line_no;
};

// Every 3x4 matrix of a file, one per line (empty lines skipped). what: "calibration" or "poses".
std::vector<MatrixLine> readMatrixLines(const fs::path& path, const char* what) {
  std::ifstream in(path);
  if (!in) throw Error(path.string(), std::string("cannot open the ") + what + " file");
  std::vector<MatrixLine> out;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    MatrixLine m;
    m.line_no = ++line_no;
    if (parseMatrixLine(line, path, line_no, m.label, m.P)) out.push_back(m);
  }
  return out;
}

}  // namespace

StereoRig readKittiCalib(const fs::path& calib) {
  std::map<std::string, Eigen::Matrix<double, 3, 4>> labelled;
  std::vector<Eigen::Matrix<double, 3, 4>> unlabelled;
  for (const MatrixLine& m : readMatrixLines(calib, "calibration")) {
    if (m.label.empty()) unlabelled.push_back(m.P);
    else labelled[m.label] = m.P;
  }
  Eigen::Matrix<double, 3, 4> P0, P1;
  if (labelled.count("P0") && labelled.count("P1")) P0 = labelled["P0"], P1 = labelled["P1"];
  else if (labelled.empty() && unlabelled.size() >= 2) P0 = unlabelled[0], P1 = unlabelled[1];
  else if (labelled.count("P0") || unlabelled.size() == 1)
    throw Error(calib.string(), "has no P1 (the right camera's 3x4 projection matrix): a stereo rig needs P0 and P1");
  else throw Error(calib.string(), "holds no projection matrices (expected P0 and P1, 12 numbers each)");
  StereoRig r;
  r.fx = P0(0, 0), r.fy = P0(1, 1), r.cx = P0(0, 2), r.cy = P0(1, 2);
  if (!(r.fx > 0 && r.fy > 0) || std::abs(P0(2, 2) - 1.0) > 1e-9)
    throw Error(calib.string(), "P0 is not a camera matrix K [I | 0] (focal lengths must be positive, P0[2,2] = 1)");
  const double tol = 1e-6 * r.fx;
  if (std::abs(P1(0, 0) - r.fx) > tol || std::abs(P1(1, 1) - r.fy) > tol || std::abs(P1(0, 2) - r.cx) > tol ||
      std::abs(P1(1, 2) - r.cy) > tol || std::abs(P1(1, 3)) > tol)
    throw Error(calib.string(), "P0 and P1 are not a rectified pair (same intrinsics, right camera beside the left one)");
  // P1 = K [I | (-b, 0, 0)] after KITTI's convention (P0's own translation, if any, taken out).
  r.baseline = (P0(0, 3) - P1(0, 3)) / r.fx;
  if (!(r.baseline > 0))
    throw Error(calib.string(), "P1 puts the right camera at x = " + std::to_string(-r.baseline) +
                                    " from the left one: expected a positive baseline (P1[0,3] < 0)");
  return r;
}

std::vector<std::pair<Eigen::Matrix3d, Eigen::Vector3d>> readKittiPoses(const fs::path& poses) {
  std::vector<std::pair<Eigen::Matrix3d, Eigen::Vector3d>> out;
  for (const MatrixLine& m : readMatrixLines(poses, "poses")) {
    const Eigen::Matrix3d Rcw = m.P.leftCols<3>();
    if ((Rcw.transpose() * Rcw - Eigen::Matrix3d::Identity()).norm() > 1e-3 || Rcw.determinant() < 0)
      throw Error(poses.string() + ":" + std::to_string(m.line_no), "the 3x3 part is not a rotation");
    const Eigen::Matrix3d R = Rcw.transpose();
    out.push_back({R, -R * m.P.col(3)});
  }
  if (out.empty()) throw Error(poses.string(), "holds no poses");
  return out;
}

}  // namespace parallax
