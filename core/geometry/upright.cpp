#include "geometry/upright.h"

#include "geometry/point_index.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>

namespace parallax {

namespace {

constexpr size_t kMaxFloorPoints = 20000;   // the plane search samples at most this many
constexpr int kFloorTrials = 1500;
constexpr size_t kSampleNeighbours = 24;   // a trial's second and third points among the first's nearest
constexpr double kFloorMaxTiltDeg = 25.0;  // a floor's normal within this of the cameras' up
constexpr double kFloorMinShare = 0.03;    // of the points on the plane
constexpr double kBelowFloorShare = 0.05;  // at most this share of the points below it

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

// Up from the cameras' level x axes, on the side of their -y axes.
Eigen::Vector3d upFromCameras(const std::vector<Eigen::Matrix3d>& R) {
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean_up = Eigen::Vector3d::Zero();
  for (const auto& r : R) {
    const Eigen::Vector3d x = r.row(0).transpose();
    scatter += x * x.transpose();
    mean_up -= r.row(1).transpose();
  }
  scatter /= static_cast<double>(R.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);  // ascending eigenvalues
  const Eigen::Vector3d lambda = eig.eigenvalues();
  Eigen::Vector3d up;
  if (lambda(1) > 4.0 * lambda(0) + 1e-6) {
    up = eig.eigenvectors().col(0);
  } else {
    // The x axes pin only one direction (the photos all face the same way): up is the mean -y
    // axis with that direction taken out.
    const Eigen::Vector3d pinned = eig.eigenvectors().col(2);
    up = mean_up - mean_up.dot(pinned) * pinned;
  }
  if (up.dot(mean_up) < 0) up = -up;
  return up.normalized();
}

struct Plane {
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double d = 0;  // n . x = d
  size_t inliers = 0;
};

size_t countInliers(const std::vector<Eigen::Vector3d>& pts, const Plane& p, double tol, size_t* below) {
  size_t in = 0, under = 0;
  for (const auto& x : pts) {
    const double h = p.n.dot(x) - p.d;
    if (std::abs(h) < tol) ++in;
    else if (h < -3 * tol) ++under;
  }
  *below = under;
  return in;
}

// The points' spread: their median distance from their (coordinate-wise) median.
double spreadOf(const std::vector<Eigen::Vector3d>& pts, Eigen::Vector3d* centre) {
  Eigen::Vector3d c;
  for (int k = 0; k < 3; ++k) {
    std::vector<double> v;
    v.reserve(pts.size());
    for (const auto& p : pts) v.push_back(p(k));
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    c(k) = v[v.size() / 2];
  }
  std::vector<double> d;
  d.reserve(pts.size());
  for (const auto& p : pts) d.push_back((p - c).norm());
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  *centre = c;
  return d[d.size() / 2];
}

// Least squares through the points within tol of `p`, the normal kept on p's side.
Plane refine(const std::vector<Eigen::Vector3d>& pts, const Plane& p, double tol) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<const Eigen::Vector3d*> in;
  for (const auto& x : pts)
    if (std::abs(p.n.dot(x) - p.d) < tol) in.push_back(&x), mean += x;
  if (in.size() < 3) return p;
  mean /= static_cast<double>(in.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto* x : in) cov += (*x - mean) * (*x - mean).transpose();
  Plane r;
  r.n = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
  if (r.n.dot(p.n) < 0) r.n = -r.n;
  r.d = r.n.dot(mean);
  return r;
}

// A trial plane through a point and two of its near neighbours: a floor seen in a corner of the
// photos holds a few percent of the points, which three points drawn from all of them would
// almost never hit together.
class PlaneSampler {
 public:
  PlaneSampler(const std::vector<Eigen::Vector3d>& pts, unsigned seed) : rng_(seed), pick_(0, pts.size() - 1), pts_(pts) {
    for (const auto& p : pts) as_float_.push_back(p.cast<float>());
    index_ = std::make_unique<PointIndex>(as_float_);
  }
  bool draw(Eigen::Vector3d* n, Eigen::Vector3d* a) {
    uint32_t idx[kSampleNeighbours];
    float d2[kSampleNeighbours];
    const size_t first = pick_(rng_);
    const size_t k = index_->knn(as_float_[first], kSampleNeighbours, idx, d2);
    if (k < 3) return false;
    std::uniform_int_distribution<size_t> near(1, k - 1);
    const size_t i = near(rng_), j = near(rng_);
    if (i == j) return false;
    *a = pts_[first];
    *n = (pts_[idx[i]] - *a).cross(pts_[idx[j]] - *a);
    if (n->norm() < 1e-12) return false;
    n->normalize();
    return true;
  }

 private:
  std::mt19937 rng_;
  std::uniform_int_distribution<size_t> pick_;
  const std::vector<Eigen::Vector3d>& pts_;
  std::vector<Eigen::Vector3f> as_float_;
  std::unique_ptr<PointIndex> index_;
};

// The largest plane near `up` that nearly every point lies above; inliers 0 where there is none.
Plane findFloor(const std::vector<Eigen::Vector3d>& all, const Eigen::Vector3d& up, unsigned seed, double* tol_out) {
  std::vector<Eigen::Vector3d> pts;
  const size_t stride = std::max<size_t>(1, all.size() / kMaxFloorPoints);
  for (size_t i = 0; i < all.size(); i += stride) pts.push_back(all[i]);
  Plane best;
  best.inliers = 0;
  if (pts.size() < 20) return best;
  Eigen::Vector3d centre;
  const double tol = 0.01 * spreadOf(pts, &centre);
  *tol_out = tol;
  if (tol <= 0) return best;
  PlaneSampler sampler(pts, seed);
  const double cos_tilt = std::cos(kFloorMaxTiltDeg * M_PI / 180.0);
  for (int t = 0; t < kFloorTrials; ++t) {
    Eigen::Vector3d n, a;
    if (!sampler.draw(&n, &a)) continue;
    if (n.dot(up) < 0) n = -n;
    if (n.dot(up) < cos_tilt) continue;
    Plane p{n, n.dot(a), 0};
    size_t below = 0;
    p.inliers = countInliers(pts, p, tol, &below);
    if (below > kBelowFloorShare * pts.size() || p.inliers <= best.inliers) continue;
    best = p;
  }
  if (best.inliers < std::max<size_t>(20, static_cast<size_t>(kFloorMinShare * pts.size()))) return Plane{up, 0, 0};
  Plane r = refine(pts, best, tol);
  size_t below = 0;
  r.inliers = countInliers(pts, r, tol, &below) * stride;
  return r;
}

}  // namespace

UprightEstimate estimateUpright(const std::vector<Eigen::Matrix3d>& world_to_camera, const std::vector<Eigen::Vector3d>& points,
                                unsigned seed) {
  UprightEstimate e;
  if (world_to_camera.size() < 2) return e;
  e.found = true;
  e.cameras_up = upFromCameras(world_to_camera);
  e.up = e.cameras_up;
  e.method = "cameras";
  double tol = 0;
  const Plane floor = findFloor(points, e.cameras_up, seed, &tol);
  if (floor.inliers > 0) {
    e.floor = true;
    e.floor_points = floor.inliers;
    e.floor_angle_deg = angleDeg(floor.n, e.cameras_up);
    e.up = floor.n;
    e.method = "floor";
  }
  // Heading: the cameras' mean viewing direction, made level, becomes +Y.
  Eigen::Vector3d forward = Eigen::Vector3d::Zero();
  for (const auto& r : world_to_camera) forward += r.row(2).transpose();
  forward -= forward.dot(e.up) * e.up;
  if (forward.norm() < 1e-6 * world_to_camera.size()) {
    // Looking straight down: the first camera's image rows give the heading instead.
    forward = world_to_camera.front().row(0).transpose().cross(e.up);
  }
  const Eigen::Vector3d y = forward.normalized(), z = e.up, x = y.cross(z);
  e.rotation.row(0) = x.transpose();
  e.rotation.row(1) = y.transpose();
  e.rotation.row(2) = z.transpose();
  if (e.floor) {
    Eigen::Vector3d centre;
    std::vector<Eigen::Vector3d> pts(points);
    spreadOf(pts, &centre);
    e.origin = centre - (floor.n.dot(centre) - floor.d) * floor.n;
  }
  return e;
}

}  // namespace parallax
