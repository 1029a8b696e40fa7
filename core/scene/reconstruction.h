#pragma once
// The sparse model: cameras, posed images with their 2D features, and 3D points with tracks.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "camera/camera.h"

namespace parallax {

struct TrackElement {
  int image_id;
  int point2d_idx;
};

struct Point3D {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  std::array<uint8_t, 3> color{{128, 128, 128}};
  double error = 0;  // mean reprojection error, pixels
  std::vector<TrackElement> track;
};

struct Image {
  int image_id = -1;
  int camera_id = -1;
  std::string name;
  // World-to-camera: x_cam = R(q) X + t.
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  bool registered = false;
  std::vector<Eigen::Vector2d> points2d;       // OpenCV pixel convention
  std::vector<int64_t> point3d_ids;            // per 2D point, -1 if none

  Eigen::Matrix3d R() const { return q.toRotationMatrix(); }
  Eigen::Vector3d center() const { return -(R().transpose() * t); }
  int numPoints3D() const;
};

class Reconstruction {
 public:
  std::map<int, Camera> cameras;
  std::map<int, Image> images;
  std::unordered_map<int64_t, Point3D> points;

  int64_t addPoint(const Eigen::Vector3d& xyz, const std::vector<TrackElement>& track);
  void addObservation(int64_t point_id, const TrackElement& el);
  void deletePoint(int64_t point_id);
  void deleteObservation(int image_id, int point2d_idx);  // deletes the point if its track gets < 2
  // Moves all observations of b into a, deleting b.
  void mergePoints(int64_t a, int64_t b);

  int numRegistered() const;
  std::vector<int> registeredIds() const;
  double meanTrackLength() const;
  double meanReprojectionError() const;  // over all observations, pixels
  // Stores each point's mean reprojection error (Point3D::error, written to points3D.txt).
  void updatePointErrors();
  double reprojectionError(const Point3D& p, const TrackElement& el) const;
  bool projectPoint(const Eigen::Vector3d& X, const Image& img, Eigen::Vector2d* px, double* depth = nullptr) const;
  // Applies x' = s R x + t to the world (points and camera poses).
  void transform(double s, const Eigen::Matrix3d& R, const Eigen::Vector3d& t);
  void normalize();  // centre the points at origin with unit median distance (stable numbers for BA)

 private:
  int64_t next_point_id_ = 1;
};

}  // namespace parallax
