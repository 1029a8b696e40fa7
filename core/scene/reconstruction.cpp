#include "scene/reconstruction.h"

#include <algorithm>
#include <cmath>

namespace parallax {

int Image::numPoints3D() const {
  return static_cast<int>(std::count_if(point3d_ids.begin(), point3d_ids.end(), [](int64_t id) { return id >= 0; }));
}

int64_t Reconstruction::addPoint(const Eigen::Vector3d& xyz, const std::vector<TrackElement>& track) {
  const int64_t id = next_point_id_++;
  Point3D& p = points[id];
  p.xyz = xyz;
  p.track = track;
  for (const auto& el : track) images.at(el.image_id).point3d_ids[el.point2d_idx] = id;
  return id;
}

void Reconstruction::addObservation(int64_t point_id, const TrackElement& el) {
  points.at(point_id).track.push_back(el);
  images.at(el.image_id).point3d_ids[el.point2d_idx] = point_id;
}

void Reconstruction::deletePoint(int64_t point_id) {
  auto it = points.find(point_id);
  if (it == points.end()) return;
  for (const auto& el : it->second.track) images.at(el.image_id).point3d_ids[el.point2d_idx] = -1;
  points.erase(it);
}

void Reconstruction::deleteObservation(int image_id, int point2d_idx) {
  Image& img = images.at(image_id);
  const int64_t pid = img.point3d_ids[point2d_idx];
  if (pid < 0) return;
  Point3D& p = points.at(pid);
  img.point3d_ids[point2d_idx] = -1;
  p.track.erase(std::remove_if(p.track.begin(), p.track.end(),
                               [&](const TrackElement& e) { return e.image_id == image_id && e.point2d_idx == point2d_idx; }),
                p.track.end());
  if (p.track.size() < 2) deletePoint(pid);
}

void Reconstruction::mergePoints(int64_t a, int64_t b) {
  if (a == b) return;
  Point3D& pa = points.at(a);
  Point3D& pb = points.at(b);
  const double wa = static_cast<double>(pa.track.size()), wb = static_cast<double>(pb.track.size());
  pa.xyz = (wa * pa.xyz + wb * pb.xyz) / (wa + wb);
  for (const auto& el : pb.track) {
    pa.track.push_back(el);
    images.at(el.image_id).point3d_ids[el.point2d_idx] = a;
  }
  points.erase(b);
}

int Reconstruction::numRegistered() const {
  int n = 0;
  for (const auto& [id, img] : images) n += img.registered ? 1 : 0;
  return n;
}

std::vector<int> Reconstruction::registeredIds() const {
  std::vector<int> ids;
  for (const auto& [id, img] : images)
    if (img.registered) ids.push_back(id);
  return ids;
}

double Reconstruction::meanTrackLength() const {
  if (points.empty()) return 0;
  size_t n = 0;
  for (const auto& [id, p] : points) n += p.track.size();
  return static_cast<double>(n) / points.size();
}

bool Reconstruction::projectPoint(const Eigen::Vector3d& X, const Image& img, Eigen::Vector2d* px, double* depth) const {
  const Eigen::Vector3d xc = img.q * X + img.t;
  if (depth) *depth = xc.z();
  if (xc.z() <= 1e-12) return false;
  *px = cameras.at(img.camera_id).project(xc.head<2>() / xc.z());
  return true;
}

double Reconstruction::reprojectionError(const Point3D& p, const TrackElement& el) const {
  const Image& img = images.at(el.image_id);
  Eigen::Vector2d px;
  if (!projectPoint(p.xyz, img, &px)) return 1e9;
  return (px - img.points2d[el.point2d_idx]).norm();
}

double Reconstruction::meanReprojectionError() const {
  double sum = 0;
  size_t n = 0;
  for (const auto& [id, p] : points) {
    for (const auto& el : p.track) sum += reprojectionError(p, el);
    n += p.track.size();
  }
  return n ? sum / n : 0;
}

void Reconstruction::updatePointErrors() {
  for (auto& [id, p] : points) {
    double e = 0;
    for (const auto& el : p.track) e += reprojectionError(p, el);
    p.error = p.track.empty() ? 0 : e / p.track.size();
  }
}

void Reconstruction::transform(double s, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  for (auto& [id, p] : points) p.xyz = s * R * p.xyz + t;
  for (auto& [id, img] : images) {
    if (!img.registered) continue;
    // New world X' = sRX + t; camera: x = Rc X + tc = Rc R^T (X' - t)/s + tc.
    const Eigen::Matrix3d Rc = img.R() * R.transpose();
    const Eigen::Vector3d tc = img.t * s - Rc * t;
    img.q = Eigen::Quaterniond(Rc).normalized();
    img.t = tc;
  }
}

void Reconstruction::normalize() {
  if (points.size() < 3) return;
  std::vector<double> xs, ys, zs;
  for (const auto& [id, p] : points) { xs.push_back(p.xyz.x()); ys.push_back(p.xyz.y()); zs.push_back(p.xyz.z()); }
  auto median = [](std::vector<double> v) { std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end()); return v[v.size() / 2]; };
  const Eigen::Vector3d c(median(xs), median(ys), median(zs));
  std::vector<double> d;
  for (const auto& [id, p] : points) d.push_back((p.xyz - c).norm());
  const double md = median(d);
  if (md <= 0) return;
  transform(1.0 / md, Eigen::Matrix3d::Identity(), -c / md);
}

}  // namespace parallax
