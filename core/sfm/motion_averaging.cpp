#include "sfm/motion_averaging.h"

#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>
#include <set>

namespace parallax {

namespace {

Eigen::Vector3d logMap(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d expMap(const Eigen::Vector3d& w) {
  const double a = w.norm();
  return a < 1e-15 ? Eigen::Matrix3d::Identity() : Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

RotationAveragingResult averageRotations(const std::vector<RelativeRotation>& pairs, double outlier_deg, int max_iterations) {
  RotationAveragingResult out;
  if (pairs.empty()) return out;
  // Maximum spanning tree (Prim from the image with the most weight), then rotations along it.
  std::map<int, std::vector<size_t>> edges_of;
  std::map<int, double> strength;
  for (size_t e = 0; e < pairs.size(); ++e) {
    edges_of[pairs[e].a].push_back(e);
    edges_of[pairs[e].b].push_back(e);
    strength[pairs[e].a] += pairs[e].weight;
    strength[pairs[e].b] += pairs[e].weight;
  }
  const int root = std::max_element(strength.begin(), strength.end(), [](const auto& x, const auto& y) {
                     return x.second != y.second ? x.second < y.second : x.first > y.first;
                   })->first;
  std::map<int, Eigen::Matrix3d>& R = out.rotations;
  R[root] = Eigen::Matrix3d::Identity();
  std::priority_queue<std::pair<double, size_t>> frontier;
  for (size_t e : edges_of[root]) frontier.push({pairs[e].weight, e});
  while (!frontier.empty()) {
    const size_t e = frontier.top().second;
    frontier.pop();
    const RelativeRotation& p = pairs[e];
    const bool has_a = R.count(p.a) > 0, has_b = R.count(p.b) > 0;
    if (has_a == has_b) continue;
    const int next = has_a ? p.b : p.a;
    R[next] = has_a ? Eigen::Matrix3d(p.R * R[p.a]) : Eigen::Matrix3d(p.R.transpose() * R[p.b]);
    for (size_t f : edges_of[next]) frontier.push({pairs[f].weight, f});
  }
  // Unknowns: a tangent update w_i per image but the root; R_i <- exp(w_i) R_i. Per pair,
  // w_b - M w_a = log(R_ab M^T) with M = R_b R_a^T.
  std::map<int, int> index;
  for (const auto& [id, r] : R)
    if (id != root) index[id] = static_cast<int>(index.size());
  const int n = static_cast<int>(index.size());
  if (n == 0) return out;
  const double sigma = outlier_deg * M_PI / 180.0;
  for (int it = 0; it < max_iterations; ++it) {
    // Graduated non-convexity: the robust weight starts wide (a spanning tree through a wrong pair
    // starts far off) and narrows to sigma, so that wrong pairs lose their say gradually.
    const double sigma_now = std::max(sigma, (60.0 * M_PI / 180.0) * std::pow(0.5, it));
    std::vector<Eigen::Triplet<double>> trip;
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(3 * n);
    // Normal equations assembled block by block.
    std::map<std::pair<int, int>, Eigen::Matrix3d> blocks;
    auto add = [&](int i, int j, const Eigen::Matrix3d& m) {
      auto [itb, inserted] = blocks.try_emplace({i, j}, m);
      if (!inserted) itb->second += m;
    };
    for (const auto& p : pairs) {
      if (!R.count(p.a) || !R.count(p.b)) continue;
      const Eigen::Matrix3d M = R[p.b] * R[p.a].transpose();
      const Eigen::Vector3d r = logMap(p.R * M.transpose());
      // Geman-McClure weight: pairs far off the consensus count for nothing.
      const double e2 = r.squaredNorm(), s2 = sigma_now * sigma_now;
      const double w = p.weight * s2 * s2 / ((s2 + e2) * (s2 + e2));
      const int ia = p.a == root ? -1 : index[p.a], ib = p.b == root ? -1 : index[p.b];
      // Row block J = [ -M (a), I (b) ]; J^T W J and J^T W r.
      if (ia >= 0) {
        add(ia, ia, w * M.transpose() * M);
        rhs.segment<3>(3 * ia) += -w * M.transpose() * r;
      }
      if (ib >= 0) {
        add(ib, ib, w * Eigen::Matrix3d::Identity());
        rhs.segment<3>(3 * ib) += w * r;
      }
      if (ia >= 0 && ib >= 0) {
        add(ia, ib, -w * M.transpose());
        add(ib, ia, -w * M);
      }
    }
    for (const auto& [ij, m] : blocks)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) trip.emplace_back(3 * ij.first + r, 3 * ij.second + c, m(r, c));
    for (int k = 0; k < 3 * n; ++k) trip.emplace_back(k, k, 1e-9);  // images held by no pair
    Eigen::SparseMatrix<double> H(3 * n, 3 * n);
    H.setFromTriplets(trip.begin(), trip.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(H);
    if (solver.info() != Eigen::Success) break;
    const Eigen::VectorXd w = solver.solve(rhs);
    double largest = 0;
    for (const auto& [id, k] : index) {
      R[id] = expMap(w.segment<3>(3 * k)) * R[id];
      largest = std::max(largest, w.segment<3>(3 * k).norm());
    }
    out.iterations = it + 1;
    if (largest < 1e-7 && sigma_now == sigma) break;
  }
  for (const auto& p : pairs)
    if (R.count(p.a) && R.count(p.b) && logMap(p.R * R[p.a] * R[p.b].transpose()).norm() > sigma) ++out.outlier_pairs;
  return out;
}

PositionsResult positionsFromPoints(const std::vector<RayObservation>& rays, int num_tracks, int fixed_image, int scale_image,
                                    const Eigen::Vector3d& scale_direction) {
  // Each ray gives (X - c) x v = 0: with S = [v]x, S c - S X = 0. The points are eliminated per
  // track (Schur complement), which leaves a quadratic form c^T Q c in the free camera centres
  // (fixed_image at the origin). Its eigenvector of the smallest eigenvalue, of unit length, is the
  // solution up to scale: a homogeneous problem has no preference for shrunken solutions, unlike
  // one with a camera pinned at a distance.
  PositionsResult out;
  std::map<int, int> cam_index;
  for (const auto& r : rays)
    if (r.image != fixed_image && !cam_index.count(r.image)) cam_index[r.image] = static_cast<int>(cam_index.size());
  const int nc = static_cast<int>(cam_index.size());
  if (nc == 0 || !cam_index.count(scale_image)) return out;
  std::vector<std::vector<const RayObservation*>> by_track(num_tracks);
  for (const auto& r : rays) by_track[r.track].push_back(&r);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(3 * nc, 3 * nc);
  std::vector<Eigen::Matrix3d> Hxx(num_tracks, Eigen::Matrix3d::Zero());
  for (int t = 0; t < num_tracks; ++t) {
    const auto& obs = by_track[t];
    if (obs.size() < 2) continue;
    std::vector<Eigen::Matrix3d> P(obs.size());
    Eigen::Matrix3d& H = Hxx[t];
    for (size_t k = 0; k < obs.size(); ++k) {
      const Eigen::Matrix3d S = skew(obs[k]->ray);
      P[k] = obs[k]->weight * S.transpose() * S;
      H += P[k];
    }
    const Eigen::Matrix3d Hinv = (H + 1e-12 * Eigen::Matrix3d::Identity()).inverse();
    for (size_t k = 0; k < obs.size(); ++k) {
      auto ik = cam_index.find(obs[k]->image);
      if (ik == cam_index.end()) continue;  // the fixed camera: c = 0
      Q.block<3, 3>(3 * ik->second, 3 * ik->second) += P[k];
      for (size_t l = 0; l < obs.size(); ++l) {
        auto il = cam_index.find(obs[l]->image);
        if (il == cam_index.end()) continue;
        Q.block<3, 3>(3 * ik->second, 3 * il->second) -= P[k] * Hinv * P[l];
      }
    }
  }
  Q = 0.5 * (Q + Q.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Q);
  if (eig.info() != Eigen::Success) return out;
  Eigen::VectorXd c = eig.eigenvectors().col(0);
  // Scale and sign: scale_image at the given distance and direction from fixed_image.
  const Eigen::Vector3d cs = c.segment<3>(3 * cam_index.at(scale_image));
  const double along = cs.dot(scale_direction.normalized());
  if (std::abs(along) < 1e-12) return out;
  c /= along;
  out.centres[fixed_image] = Eigen::Vector3d::Zero();
  for (const auto& [img, k] : cam_index) out.centres[img] = c.segment<3>(3 * k);
  // The points: X = H_xx^-1 sum P_k c_k.
  out.points.assign(num_tracks, Eigen::Vector3d::Zero());
  for (int t = 0; t < num_tracks; ++t) {
    const auto& obs = by_track[t];
    if (obs.size() < 2) continue;
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (const auto* o : obs) {
      const Eigen::Matrix3d S = skew(o->ray);
      b += o->weight * S.transpose() * S * out.centres.at(o->image);
    }
    out.points[t] = (Hxx[t] + 1e-12 * Eigen::Matrix3d::Identity()).inverse() * b;
  }
  return out;
}

}  // namespace parallax
