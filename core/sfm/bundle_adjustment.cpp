#include "sfm/bundle_adjustment.h"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <unordered_set>

#include "base/log.h"
#include "base/option_check.h"
#include "base/thread_pool.h"
#include "sfm/reprojection_cost.h"

namespace parallax {

namespace {

// Pose, point and intrinsics. The camera block has six entries, [f, cx, cy, k1, k2, unused], and
// the derivatives of the held ones are zero (no manifold): every Schur f-block is then 6 wide, pose
// or camera, the case Ceres's SchurEliminator<2, 3, 6> is specialised for (a 5-wide camera beside
// 6-wide poses, or a subset manifold, falls back to the dynamic eliminator).
class ReprojectionCost : public ceres::SizedCostFunction<2, 6, 3, 6> {
 public:
  ReprojectionCost(double u, double v, const std::array<bool, 5>& free, PoseRotationCache* cache)
      : u_(u), v_(v), free_(free), cache_(cache) {}
  bool Evaluate(double const* const* p, double* res, double** J) const override {
    double J_cam[10];
    const bool want_cam = J && J[2];
    reprojectionResidual(p[0], p[1], p[2], u_, v_, res, J ? J[0] : nullptr, J ? J[1] : nullptr, want_cam ? J_cam : nullptr, cache_);
    if (want_cam)
      for (int r = 0; r < 2; ++r) {
        for (int k = 0; k < 5; ++k) J[2][r * 6 + k] = free_[k] ? J_cam[r * 5 + k] : 0.0;
        J[2][r * 6 + 5] = 0.0;
      }
    return true;
  }

 private:
  double u_, v_;
  std::array<bool, 5> free_;
  PoseRotationCache* cache_;  // the pose's, or null (adjustments on several threads)
};

// Holds one translation coordinate of the second image where it is (the scale of the gauge) by a
// stiff prior rather than a subset manifold, which would make that pose block 5 wide.
class GaugeCost : public ceres::SizedCostFunction<1, 6> {
 public:
  GaugeCost(int coordinate, double value) : k_(coordinate), value_(value), weight_(1e6 / std::max(std::abs(value), 1e-9)) {}
  bool Evaluate(double const* const* p, double* res, double** J) const override {
    res[0] = weight_ * (p[0][3 + k_] - value_);
    if (J && J[0]) {
      std::fill(J[0], J[0] + 6, 0.0);
      J[0][3 + k_] = weight_;
    }
    return true;
  }

 private:
  int k_;
  double value_, weight_;
};

// Intrinsics held (local adjustments, fixed calibrations): the camera is no parameter block, so
// every Schur f-block is a 6-vector pose, the case Ceres's SchurEliminator<2, 3, 6> is specialised for.
class FixedCameraCost : public ceres::SizedCostFunction<2, 6, 3> {
 public:
  FixedCameraCost(double u, double v, const double* cam, PoseRotationCache* cache) : u_(u), v_(v), cache_(cache) {
    std::copy(cam, cam + 5, cam_);
  }
  bool Evaluate(double const* const* p, double* res, double** J) const override {
    reprojectionResidual(p[0], p[1], cam_, u_, v_, res, J ? J[0] : nullptr, J ? J[1] : nullptr, nullptr, cache_);
    return true;
  }

 private:
  double u_, v_, cam_[5];
  PoseRotationCache* cache_;
};

// Pose and intrinsics held (images outside a local window): only the point moves. The rotation
// is computed once here rather than at every evaluation.
class FixedViewCost : public ceres::SizedCostFunction<2, 3> {
 public:
  FixedViewCost(double u, double v, const double* pose, const double* cam) : u_(u), v_(v) {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R_map(R_);
    R_map = angleAxisRotation(pose);
    std::copy(pose + 3, pose + 6, t_);
    std::copy(cam, cam + 5, cam_);
  }
  bool Evaluate(double const* const* p, double* res, double** J) const override {
    pointResidual(R_, t_, p[0], cam_, u_, v_, res, J ? J[0] : nullptr);
    return true;
  }

 private:
  double u_, v_, R_[9], t_[3], cam_[5];
};

void toArray(const Image& img, double* pose) {
  const Eigen::AngleAxisd aa(img.q);
  const Eigen::Vector3d w = aa.axis() * aa.angle();
  for (int k = 0; k < 3; ++k) {
    pose[k] = w[k];
    pose[3 + k] = img.t[k];
  }
}

void fromArray(const double* pose, Image& img) {
  const Eigen::Vector3d w(pose[0], pose[1], pose[2]);
  const double angle = w.norm();
  img.q = angle > 1e-15 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle)) : Eigen::Quaterniond::Identity();
  img.q.normalize();
  img.t = Eigen::Vector3d(pose[3], pose[4], pose[5]);
}

// Ceres logs through glog; keep its warnings (e.g. a rejected LM step) out of the user's terminal.
void quietGlog() {
  static std::once_flag once;
  std::call_once(once, [] {
    FLAGS_minloglevel = google::GLOG_ERROR;
    FLAGS_logtostderr = true;
    if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("parallax");
  });
}

// Global adjustment: fix the first registered image, and the largest translation coordinate of
// the second, which removes the seven-degree gauge freedom.
void fixGauge(ceres::Problem& problem, const std::map<int, double*>& poses) {
  auto it = poses.begin();
  problem.SetParameterBlockConstant(it->second);
  ++it;
  if (it != poses.end()) {
    int k = 3;
    for (int j = 4; j < 6; ++j)
      if (std::abs(it->second[j]) > std::abs(it->second[k])) k = j;
    problem.AddResidualBlock(new GaugeCost(k - 3, it->second[k]), nullptr, it->second);
  }
}

ceres::Solver::Options solverOptions(const BundleOptions& opt, size_t moving, int num_threads, ceres::Problem& problem,
                                     const std::vector<std::pair<int64_t, double*>>& points, const std::map<int, double*>& poses,
                                     const std::map<int, double*>& cams) {
  ceres::Solver::Options so;
  so.max_num_iterations = opt.max_iterations;
  so.num_threads = num_threads;
  so.function_tolerance = opt.function_tolerance;
  so.gradient_tolerance = 1e-10;
  so.parameter_tolerance = 1e-8;
  // Dense Schur for small problems; sparse Cholesky of the reduced camera system up to
  // iterative_above images; above, conjugate gradients on the implicit Schur complement, whose cost
  // grows with the observations while the sparse factorisation's fill-in grows faster.
  if (moving <= 60) {
    so.linear_solver_type = ceres::DENSE_SCHUR;
  } else if (static_cast<int>(moving) <= opt.iterative_above_images && ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    so.linear_solver_type = ceres::SPARSE_SCHUR;
  } else {
    so.linear_solver_type = ceres::ITERATIVE_SCHUR;
    so.preconditioner_type = ceres::SCHUR_JACOBI;
  }
  // Columns scaled to unit norm only where conjugate gradients need the conditioning. With a
  // factorisation Levenberg-Marquardt takes the same steps either way (its damping follows the
  // columns' scale), and skipping the scaling saves Ceres two passes over the Jacobian per iteration.
  so.jacobi_scaling = so.linear_solver_type == ceres::ITERATIVE_SCHUR;
  so.logging_type = ceres::SILENT;
  // The elimination order given, not searched for: points first (the Schur complement's
  // e-blocks), then poses and intrinsics. Ceres's automatic ordering finds the same split with a
  // graph search at every solve.
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (const auto& [pid, X] : points) ordering->AddElementToGroup(X, 0);
  for (auto& [id, pose] : poses)
    if (problem.HasParameterBlock(pose)) ordering->AddElementToGroup(pose, 1);
  for (auto& [id, cam] : cams)
    if (problem.HasParameterBlock(cam)) ordering->AddElementToGroup(cam, 1);
  so.linear_solver_ordering = ordering;
  return so;
}

}  // namespace

BundleSummary bundleAdjust(Reconstruction& rec, const BundleOptions& opt, const std::set<int>& variable_in,
                           const std::set<int>& constant_in) {
  opt.check();
  quietGlog();
  BundleSummary summary;
  std::set<int> variable = variable_in;
  if (variable.empty())
    for (int id : rec.registeredIds()) variable.insert(id);
  if (variable.empty()) return summary;

  // Everything Ceres touches lives in these arrays, written back at the end: points in one array,
  // poses and intrinsics ([f, cx, cy, k1, k2, unused]) in another, each in the order first met.
  // Ceres orders the blocks of an elimination group by address, so contiguous arrays filled in a
  // fixed order keep the solve the same from run to run (map nodes would not).
  std::unordered_set<int64_t> point_ids;
  for (int id : variable)
    for (int64_t pid : rec.images.at(id).point3d_ids)
      if (pid >= 0) point_ids.insert(pid);
  std::vector<std::array<double, 3>> point_store;
  point_store.reserve(point_ids.size());
  std::vector<std::array<double, 6>> block_store;
  block_store.reserve(rec.images.size() + rec.cameras.size());  // never reallocated: the pointers stay
  std::map<int, double*> poses, cams;

  // One loss object shared by all residuals, owned here rather than by the problem.
  std::unique_ptr<ceres::LossFunction> loss_owner(new ceres::CauchyLoss(opt.loss_scale));
  ceres::LossFunction* loss = loss_owner.get();
  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popt);

  // Threads first: a single-threaded adjustment shares each view's rotation between its residuals.
  size_t moving = 0;
  for (int id : variable)
    if (rec.images.count(id) && rec.images.at(id).registered) ++moving;
  int num_threads = opt.num_threads > 0 ? opt.num_threads : ThreadPool::global().size();
  if (static_cast<int>(moving) > opt.threads_above_images) num_threads = ThreadPool::global().size();
  std::map<int, PoseRotationCache> rotations;
  auto cacheOf = [&](int image_id) { return num_threads == 1 ? &rotations[image_id] : nullptr; };

  std::set<int> used_constant;
  const bool camera_held = !opt.refine_focal && !opt.refine_principal_point && !opt.refine_distortion;
  const std::array<bool, 5> free = {opt.refine_focal, opt.refine_principal_point, opt.refine_principal_point,
                                    opt.refine_distortion, opt.refine_distortion && opt.refine_k2};
  std::vector<std::pair<int64_t, double*>> points;
  points.reserve(point_ids.size());
  for (int64_t pid : point_ids) {
    Point3D& p = rec.points.at(pid);
    double* X = nullptr;
    for (const auto& el : p.track) {
      const bool is_var = variable.count(el.image_id) > 0;
      if (!is_var && !constant_in.count(el.image_id) && !variable_in.empty()) continue;
      Image& img = rec.images.at(el.image_id);
      if (!img.registered) continue;
      if (!is_var) used_constant.insert(el.image_id);
      if (!X) {
        point_store.push_back({p.xyz.x(), p.xyz.y(), p.xyz.z()});
        X = point_store.back().data();
        points.push_back({pid, X});
      }
      auto [it, inserted] = poses.try_emplace(el.image_id, nullptr);
      if (inserted) {
        it->second = block_store.emplace_back().data();
        toArray(img, it->second);
      }
      auto [cit, cinserted] = cams.try_emplace(img.camera_id, nullptr);
      if (cinserted) {
        const auto& params = rec.cameras.at(img.camera_id).params;
        cit->second = block_store.emplace_back().data();
        std::fill(cit->second, cit->second + 6, 0.0);
        std::copy(params.begin(), params.begin() + 5, cit->second);
      }
      double* pose = it->second;
      double* cam = cit->second;
      const Eigen::Vector2d& x = img.points2d[el.point2d_idx];
      if (camera_held && !is_var)
        problem.AddResidualBlock(new FixedViewCost(x.x(), x.y(), pose, cam), loss, X);
      else if (camera_held)
        problem.AddResidualBlock(new FixedCameraCost(x.x(), x.y(), cam, cacheOf(el.image_id)), loss, pose, X);
      else
        problem.AddResidualBlock(new ReprojectionCost(x.x(), x.y(), free, cacheOf(el.image_id)), loss, pose, X, cam);
      ++summary.residuals;
    }
  }
  if (summary.residuals == 0) return summary;
  // Poses of images not in the variable set stay fixed (they are parameter blocks only where the
  // intrinsics move).
  for (auto& [id, pose] : poses)
    if (!variable.count(id) && problem.HasParameterBlock(pose)) problem.SetParameterBlockConstant(pose);

  if (opt.fix_gauge && variable_in.empty()) fixGauge(problem, poses);
  const ceres::Solver::Options so = solverOptions(opt, moving, num_threads, problem, points, poses, cams);
  ceres::Solver::Summary s;
  ceres::Solve(so, &problem, &s);
  summary.converged = s.termination_type == ceres::CONVERGENCE;
  summary.iterations = static_cast<int>(s.iterations.size());
  if (std::getenv("PARALLAX_BA_REPORT")) logInfo(s.FullReport());
  logDebug("BA: ", poses.size(), " images, ", summary.residuals, " residuals, ", summary.iterations, " iterations, ",
           s.total_time_in_seconds, " s (", s.termination_type == ceres::CONVERGENCE ? "converged" : "stopped", ")");

  for (auto& [id, pose] : poses)
    if (variable.count(id)) fromArray(pose, rec.images.at(id));
  for (auto& [id, params] : cams) std::copy(params, params + 5, rec.cameras.at(id).params.begin());
  for (const auto& [pid, X] : points) rec.points.at(pid).xyz = Eigen::Vector3d(X[0], X[1], X[2]);
  return summary;
}

void BundleOptions::check() const {
  requirePositive("bundle_adjustment.loss_scale", loss_scale);
  requireAtLeast("bundle_adjustment.max_iterations", max_iterations, 0);
  requirePositive("bundle_adjustment.function_tolerance", function_tolerance);
  requireAtLeast("bundle_adjustment.num_threads", num_threads, 0);
  requireAtLeast("bundle_adjustment.threads_above_images", threads_above_images, 0);
  requireAtLeast("bundle_adjustment.iterative_above_images", iterative_above_images, 0);
}

}  // namespace parallax
