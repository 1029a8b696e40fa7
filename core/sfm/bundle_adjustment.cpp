#include "sfm/bundle_adjustment.h"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <unordered_set>

#include "base/log.h"
#include "base/thread_pool.h"
#include "sfm/reprojection_cost.h"

namespace parallax {

namespace {

// Everything free: pose, point and intrinsics.
class ReprojectionCost : public ceres::SizedCostFunction<2, 6, 3, 5> {
 public:
  ReprojectionCost(double u, double v) : u_(u), v_(v) {}
  bool Evaluate(double const* const* p, double* res, double** J) const override {
    reprojectionResidual(p[0], p[1], p[2], u_, v_, res, J ? J[0] : nullptr, J ? J[1] : nullptr, J ? J[2] : nullptr);
    return true;
  }

 private:
  double u_, v_;
};

// Intrinsics held (local adjustments, fixed calibrations): the camera is no parameter block, so
// every Schur f-block is a 6-vector pose, the case Ceres's SchurEliminator<2, 3, 6> is specialised for.
class FixedCameraCost : public ceres::SizedCostFunction<2, 6, 3> {
 public:
  FixedCameraCost(double u, double v, const double* cam) : u_(u), v_(v) { std::copy(cam, cam + 5, cam_); }
  bool Evaluate(double const* const* p, double* res, double** J) const override {
    reprojectionResidual(p[0], p[1], cam_, u_, v_, res, J ? J[0] : nullptr, J ? J[1] : nullptr, nullptr);
    return true;
  }

 private:
  double u_, v_, cam_[5];
};

// Pose and intrinsics held (images outside a local window): only the point moves.
class FixedViewCost : public ceres::SizedCostFunction<2, 3> {
 public:
  FixedViewCost(double u, double v, const double* pose, const double* cam) : u_(u), v_(v) {
    std::copy(pose, pose + 6, pose_);
    std::copy(cam, cam + 5, cam_);
  }
  bool Evaluate(double const* const* p, double* res, double** J) const override {
    reprojectionResidual(pose_, p[0], cam_, u_, v_, res, nullptr, J ? J[0] : nullptr, nullptr);
    return true;
  }

 private:
  double u_, v_, pose_[6], cam_[5];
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

}  // namespace

BundleSummary bundleAdjust(Reconstruction& rec, const BundleOptions& opt, const std::set<int>& variable_in,
                           const std::set<int>& constant_in) {
  quietGlog();
  BundleSummary summary;
  std::set<int> variable = variable_in;
  if (variable.empty())
    for (int id : rec.registeredIds()) variable.insert(id);
  if (variable.empty()) return summary;

  // Everything Ceres touches lives in these arrays; written back at the end.
  std::map<int, std::array<double, 6>> poses;
  std::map<int, std::vector<double>> cams;
  std::unordered_set<int64_t> point_ids;
  for (int id : variable)
    for (int64_t pid : rec.images.at(id).point3d_ids)
      if (pid >= 0) point_ids.insert(pid);

  // One loss object shared by all residuals, owned here rather than by the problem.
  std::unique_ptr<ceres::LossFunction> loss_owner(new ceres::CauchyLoss(opt.loss_scale));
  ceres::LossFunction* loss = loss_owner.get();
  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popt);

  std::set<int> used_constant;
  const bool camera_held = !opt.refine_focal && !opt.refine_principal_point && !opt.refine_distortion;
  for (int64_t pid : point_ids) {
    Point3D& p = rec.points.at(pid);
    for (const auto& el : p.track) {
      const bool is_var = variable.count(el.image_id) > 0;
      if (!is_var && !constant_in.count(el.image_id) && !variable_in.empty()) continue;
      Image& img = rec.images.at(el.image_id);
      if (!img.registered) continue;
      if (!is_var) used_constant.insert(el.image_id);
      auto [it, inserted] = poses.try_emplace(el.image_id);
      if (inserted) toArray(img, it->second.data());
      auto [cit, cinserted] = cams.try_emplace(img.camera_id);
      if (cinserted) cit->second = rec.cameras.at(img.camera_id).params;
      const Eigen::Vector2d& x = img.points2d[el.point2d_idx];
      if (camera_held && !is_var)
        problem.AddResidualBlock(new FixedViewCost(x.x(), x.y(), it->second.data(), cit->second.data()),
                                 loss, p.xyz.data());
      else if (camera_held)
        problem.AddResidualBlock(new FixedCameraCost(x.x(), x.y(), cit->second.data()),
                                 loss, it->second.data(), p.xyz.data());
      else
        problem.AddResidualBlock(new ReprojectionCost(x.x(), x.y()),
                                 loss, it->second.data(), p.xyz.data(), cit->second.data());
      ++summary.residuals;
    }
  }
  if (summary.residuals == 0) return summary;
  // Poses of images not in the variable set stay fixed (they are parameter blocks only where the
  // intrinsics move).
  for (auto& [id, pose] : poses)
    if (!variable.count(id) && problem.HasParameterBlock(pose.data())) problem.SetParameterBlockConstant(pose.data());

  if (opt.fix_gauge && variable_in.empty()) {
    // Global adjustment: fix the first registered image, and the largest translation coordinate of
    // the second, which removes the seven-degree gauge freedom.
    auto it = poses.begin();
    problem.SetParameterBlockConstant(it->second.data());
    ++it;
    if (it != poses.end()) {
      int k = 3;
      for (int j = 4; j < 6; ++j)
        if (std::abs(it->second[j]) > std::abs(it->second[k])) k = j;
      problem.SetManifold(it->second.data(), new ceres::SubsetManifold(6, {k}));
    }
  }
  for (auto& [id, params] : cams) {
    if (camera_held) continue;  // no parameter block: the costs hold a copy
    std::vector<int> fixed;
    if (!opt.refine_focal) fixed.push_back(0);
    if (!opt.refine_principal_point) { fixed.push_back(1); fixed.push_back(2); }
    if (!opt.refine_distortion) { fixed.push_back(3); fixed.push_back(4); }
    else if (!opt.refine_k2) fixed.push_back(4);
    if (fixed.size() == 5) problem.SetParameterBlockConstant(params.data());
    else if (!fixed.empty()) problem.SetManifold(params.data(), new ceres::SubsetManifold(5, fixed));
  }

  const size_t moving = std::count_if(poses.begin(), poses.end(), [&](const auto& kv) { return variable.count(kv.first) > 0; });
  ceres::Solver::Options so;
  so.max_num_iterations = opt.max_iterations;
  so.num_threads = opt.num_threads > 0 ? opt.num_threads : ThreadPool::global().size();
  if (static_cast<int>(moving) > opt.threads_above_images) so.num_threads = ThreadPool::global().size();
  so.function_tolerance = 1e-6;
  so.gradient_tolerance = 1e-10;
  so.parameter_tolerance = 1e-8;
  if (moving <= 60) {
    so.linear_solver_type = ceres::DENSE_SCHUR;
  } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    so.linear_solver_type = ceres::SPARSE_SCHUR;
  } else {
    so.linear_solver_type = ceres::ITERATIVE_SCHUR;
    so.preconditioner_type = ceres::SCHUR_JACOBI;
  }
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary s;
  ceres::Solve(so, &problem, &s);
  summary.converged = s.termination_type == ceres::CONVERGENCE;
  summary.iterations = static_cast<int>(s.iterations.size());
  if (std::getenv("PARALLAX_BA_REPORT")) logInfo(s.FullReport());
  logDebug("BA: ", poses.size(), " images, ", summary.residuals, " residuals, ", summary.iterations, " iterations, ",
           s.total_time_in_seconds, " s (", s.termination_type == ceres::CONVERGENCE ? "converged" : "stopped", ")");

  for (auto& [id, pose] : poses)
    if (variable.count(id)) fromArray(pose.data(), rec.images.at(id));
  for (auto& [id, params] : cams) rec.cameras.at(id).params = params;
  return summary;
}

}  // namespace parallax
