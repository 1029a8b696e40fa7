#include "sfm/incremental_mapper.h"
#include "sfm/next_best_view.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_set>

#include <opencv2/calib3d.hpp>

#include "base/log.h"
#include "base/option_check.h"
#include "base/thread_pool.h"
#include "base/timer.h"
#include "geometry/pose_estimation.h"
#include "geometry/triangulation.h"
#include "sfm/motion_averaging.h"

#include <functional>

namespace parallax {

namespace {
constexpr double kDeg = M_PI / 180.0;

// Adds the lifetime of the scope to a named timing bucket.
class ScopedTiming {
 public:
  ScopedTiming(std::map<std::string, double>& t, const char* name) : t_(t), name_(name) {}
  ~ScopedTiming() { t_[name_] += timer_.seconds(); }
 private:
  std::map<std::string, double>& t_;
  const char* name_;
  Timer timer_;
};

Matrix34d projectionOf(const Image& img) {
  Matrix34d P;
  P.leftCols<3>() = img.R();
  P.col(3) = img.t;
  return P;
}
}  // namespace

IncrementalMapper::IncrementalMapper(MapperInput input, MapperOptions options)
    : in_(std::move(input)), opt_(options) {
  opt_.check();
  // Bundle adjustment works on the RADIAL model; other models are converted once here.
  for (auto& [id, cam] : in_.cameras) cam = cam.asRadial();
}

Reconstruction IncrementalMapper::emptyModel() const {
  Reconstruction rec;
  rec.cameras = in_.cameras;
  for (const auto& mi : in_.images) {
    Image img;
    img.image_id = mi.image_id;
    img.camera_id = mi.camera_id;
    img.name = mi.name;
    img.points2d = mi.points2d;
    img.point3d_ids.assign(mi.points2d.size(), -1);
    rec.images[mi.image_id] = std::move(img);
  }
  return rec;
}

Eigen::Vector2d IncrementalMapper::normalized(const Reconstruction& rec, int image_id, int idx) const {
  const Image& img = rec.images.at(image_id);
  return rec.cameras.at(img.camera_id).unproject(img.points2d[idx]);
}

double IncrementalMapper::pixelThresholdToNormalized(const Reconstruction& rec, int image_id, double px) const {
  return px / rec.cameras.at(rec.images.at(image_id).camera_id).focalX();
}

void IncrementalMapper::selfCalibrate() {
  if (!opt_.self_calibrate) return;
  std::map<int, int> image_camera;
  std::map<int, const MapperImage*> by_id;
  for (const auto& mi : in_.images) {
    image_camera[mi.image_id] = mi.camera_id;
    by_id[mi.image_id] = &mi;
  }
  // Cameras without a focal prior, grouped by image size: one estimate per group, from the pairs
  // inside it, so that photos with a camera each (import.camera_mode = per-image) start from a
  // focal length found together.
  std::map<std::pair<int, int>, std::set<int>> groups;
  for (const auto& [cam_id, cam] : in_.cameras)
    if (!cam.has_prior_focal) groups[{cam.width, cam.height}].insert(cam_id);
  for (const auto& [size, members] : groups) {
    const Camera& cam = in_.cameras.at(*members.begin());
    // Fundamental matrices are not stored in the graph; re-estimate them from the inliers of the
    // strongest non-planar pairs of this group.
    std::vector<std::pair<int, std::pair<int, int>>> cands;
    for (const auto& [key, info] : in_.graph.pairs()) {
      if (!members.count(image_camera[key.first]) || !members.count(image_camera[key.second])) continue;
      if (info.config == TwoViewConfig::PlanarOrPanoramic || info.config == TwoViewConfig::Planar ||
          info.config == TwoViewConfig::Panoramic || info.num_inliers < 40)
        continue;
      cands.push_back({info.num_inliers, key});
    }
    std::sort(cands.rbegin(), cands.rend());
    if (cands.size() > 40) cands.resize(40);
    std::vector<Eigen::Matrix3d> Fs;
    for (const auto& c : cands) {
      const auto& inl = in_.graph.pairInliers(c.second.first, c.second.second);
      const auto& a = by_id[c.second.first]->points2d;
      const auto& b = by_id[c.second.second]->points2d;
      // Eight-point on all inliers (they are already verified), Hartley-normalised inside OpenCV.
      std::vector<cv::Point2d> pa, pb;
      for (const auto& m : inl) {
        pa.emplace_back(a[m.first].x(), a[m.first].y());
        pb.emplace_back(b[m.second].x(), b[m.second].y());
      }
      cv::Mat F = cv::findFundamentalMat(pa, pb, cv::FM_8POINT);
      if (F.rows != 3) continue;
      Eigen::Matrix3d Fe;
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) Fe(r, k) = F.at<double>(r, k);
      Fs.push_back(Fe);
    }
    if (Fs.size() < 3) continue;
    const double maxdim = std::max(cam.width, cam.height);
    // Search the focal lengths of real lenses (fields of view of about 15 to 90 degrees); a minimum
    // at the edge of that range is a failure of the method, not an answer.
    const double lo = 0.5 * maxdim, hi = 4.0 * maxdim;
    const double f = estimateFocalFromFundamentals(Fs, cam.cx(), cam.cy(), lo, hi);
    if (f == 0)
      logInfo(members.size() == 1 ? "camera " + std::to_string(*members.begin()) : std::to_string(members.size()) + " cameras",
              ": the fundamental matrices of ", Fs.size(), " pairs do not pin the focal length down (photos taken around one point?); "
              "starting from ", cam.focalX(), " px, refined by bundle adjustment");
    if (f > 1.05 * lo && f < 0.95 * hi) {
      logInfo(members.size() == 1 ? "camera " + std::to_string(*members.begin()) : std::to_string(members.size()) + " cameras",
              ": focal length self-calibrated from ", Fs.size(), " pairs: ", f, " px (prior was ", cam.focalX(), ")");
      for (int cam_id : members) {
        in_.cameras.at(cam_id).params[0] = f;
        self_calibrated_[cam_id] = f;
      }
    }
  }
}

bool IncrementalMapper::goodAngle(const Reconstruction& rec, const std::vector<TrackElement>& track, const Eigen::Vector3d& X) const {
  const double min_angle = opt_.min_tri_angle_deg * kDeg;
  for (size_t i = 0; i < track.size(); ++i)
    for (size_t j = i + 1; j < track.size(); ++j)
      if (triangulationAngle(rec.images.at(track[i].image_id).center(), rec.images.at(track[j].image_id).center(), X) >= min_angle)
        return true;
  return false;
}

bool IncrementalMapper::initialize(Reconstruction& rec, const std::set<int>& taken) {
  std::vector<std::pair<int, std::pair<int, int>>> cands;
  for (const auto& [key, info] : in_.graph.pairs()) {
    if (taken.count(key.first) || taken.count(key.second)) continue;
    if (info.config == TwoViewConfig::Degenerate || info.config == TwoViewConfig::PlanarOrPanoramic ||
        info.config == TwoViewConfig::Planar || info.config == TwoViewConfig::Panoramic)
      continue;
    if (info.num_inliers < opt_.init_min_points) continue;
    cands.push_back({info.num_inliers, key});
  }
  std::sort(cands.begin(), cands.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  if (static_cast<int>(cands.size()) > opt_.init_candidates) cands.resize(opt_.init_candidates);

  // Each candidate's two-view reconstruction on its own (in parallel: each writes only its slot),
  // then the best chosen in the candidates' order, as one loop would.
  struct Trial {
    double score = -1;  // stays -1 where the candidate fails
    double median = 0;
    RelativePose pose;
    std::vector<std::pair<FeatureMatch, Eigen::Vector3d>> points;
  };
  std::vector<Trial> trials(cands.size());
  ThreadPool::global().parallelFor(cands.size(), [&](size_t k) {
    const int a = cands[k].second.first, b = cands[k].second.second;
    Trial& tr = trials[k];
    const auto& inl = in_.graph.pairInliers(a, b);
    std::vector<Eigen::Vector2d> x1, x2;
    for (const auto& m : inl) {
      x1.push_back(normalized(rec, a, m.first));
      x2.push_back(normalized(rec, b, m.second));
    }
    const double thr = 0.5 * (pixelThresholdToNormalized(rec, a, 2.0) + pixelThresholdToNormalized(rec, b, 2.0));
    if (!estimateRelativePose(x1, x2, thr, &tr.pose)) return;
    Matrix34d P1 = Matrix34d::Zero(), P2;
    P1.leftCols<3>().setIdentity();
    P2.leftCols<3>() = tr.pose.R;
    P2.col(3) = tr.pose.t;
    const Eigen::Vector3d c1 = Eigen::Vector3d::Zero(), c2 = -tr.pose.R.transpose() * tr.pose.t;
    const double fa = rec.cameras.at(rec.images.at(a).camera_id).focalX();
    const double fb = rec.cameras.at(rec.images.at(b).camera_id).focalX();
    std::vector<double> angles;
    for (size_t i = 0; i < inl.size(); ++i) {
      if (!tr.pose.inlier[i]) continue;
      const Eigen::Vector3d X = triangulateTwoView(P1, P2, x1[i], x2[i]);
      if (pointDepth(P1, X) <= 0 || pointDepth(P2, X) <= 0) continue;
      const Eigen::Vector3d p1 = P1 * X.homogeneous(), p2 = P2 * X.homogeneous();
      const double e1 = (p1.head<2>() / p1.z() - x1[i]).norm() * fa, e2 = (p2.head<2>() / p2.z() - x2[i]).norm() * fb;
      if (e1 > opt_.max_reproj_error || e2 > opt_.max_reproj_error) continue;
      const double ang = triangulationAngle(c1, c2, X);
      if (ang < opt_.min_tri_angle_deg * kDeg) continue;
      angles.push_back(ang);
      tr.points.push_back({inl[i], X});
    }
    if (static_cast<int>(tr.points.size()) < opt_.init_min_points) return;
    std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
    tr.median = angles[angles.size() / 2] / kDeg;
    tr.score = tr.points.size() * std::min(1.0, tr.median / opt_.init_tri_angle_deg);
  });
  int best = -1;  // the first candidate of the highest score
  for (size_t k = 0; k < cands.size(); ++k) {
    const Trial& tr = trials[k];
    if (tr.score < 0) continue;
    logDebug("init candidate ", rec.images.at(cands[k].second.first).name, " + ",
             rec.images.at(cands[k].second.second).name, ": ", tr.points.size(), " points, median angle ", tr.median,
             " deg, score ", tr.score);
    if (best < 0 || tr.score > trials[best].score) best = static_cast<int>(k);
  }
  if (best < 0) return false;
  const auto [a, b] = cands[best].second;
  const Trial& chosen = trials[best];
  Image& A = rec.images.at(a);
  Image& B = rec.images.at(b);
  A.q = Eigen::Quaterniond::Identity();
  A.t.setZero();
  B.q = Eigen::Quaterniond(chosen.pose.R).normalized();
  B.t = chosen.pose.t;
  A.registered = B.registered = true;
  for (const auto& [m, X] : chosen.points)
    rec.addPoint(X, {{a, static_cast<int>(m.first)}, {b, static_cast<int>(m.second)}});
  logInfo("initial pair: ", A.name, " + ", B.name, " with ", chosen.points.size(), " points");
  BundleOptions bo;
  bo.refine_focal = bo.refine_distortion = bo.refine_principal_point = false;
  bo.max_iterations = opt_.ba_max_iterations;
  bundleAdjust(rec, bo);
  filterPoints(rec, nullptr);
  return static_cast<int>(rec.points.size()) >= opt_.init_min_points / 2;
}

bool IncrementalMapper::registerImage(Reconstruction& rec, int image_id) {
  ScopedTiming st(timing_, "register");
  Image& img = rec.images.at(image_id);
  std::vector<Eigen::Vector3d> X;
  std::vector<Eigen::Vector2d> x;
  std::vector<std::pair<int, int64_t>> link;  // (feature idx, point id)
  std::unordered_set<int64_t> used;
  for (int i = 0; i < static_cast<int>(img.points2d.size()); ++i) {
    for (const auto& c : in_.graph.correspondences(image_id, i)) {
      const Image& other = rec.images.at(c.image_id);
      if (!other.registered) continue;
      const int64_t pid = other.point3d_ids[c.point2d_idx];
      if (pid < 0 || used.count(pid)) continue;
      used.insert(pid);
      X.push_back(rec.points.at(pid).xyz);
      x.push_back(normalized(rec, image_id, i));
      link.push_back({i, pid});
      break;
    }
  }
  if (static_cast<int>(X.size()) < opt_.abs_pose_min_inliers) return false;
  AbsolutePose pose;
  if (!estimateAbsolutePose(X, x, pixelThresholdToNormalized(rec, image_id, opt_.max_reproj_error), opt_.seed + image_id, &pose))
    return false;
  if (pose.num_inliers < opt_.abs_pose_min_inliers || pose.num_inliers < opt_.abs_pose_min_ratio * X.size()) return false;
  img.q = pose.q;
  img.t = pose.t;
  img.registered = true;
  for (size_t k = 0; k < link.size(); ++k)
    if (pose.inlier[k]) rec.addObservation(link[k].second, {image_id, link[k].first});
  logDebug("registered ", img.name, " with ", pose.num_inliers, " / ", X.size(), " 2D-3D inliers");
  return true;
}

int IncrementalMapper::triangulateImage(Reconstruction& rec, int image_id) {
  ScopedTiming st(timing_, "triangulate");
  const Image& img = rec.images.at(image_id);
  const double thr = opt_.max_reproj_error;
  int created = 0;
  for (int i = 0; i < static_cast<int>(img.points2d.size()); ++i) {
    if (rec.images.at(image_id).point3d_ids[i] >= 0) continue;
    std::vector<TrackElement> obs{{image_id, i}};
    for (const auto& c : in_.graph.correspondences(image_id, i)) {
      const Image& other = rec.images.at(c.image_id);
      if (other.registered && other.point3d_ids[c.point2d_idx] < 0) obs.push_back({c.image_id, c.point2d_idx});
    }
    if (obs.size() < 2) continue;
    auto consistent = [&](const Eigen::Vector3d& P, const std::vector<TrackElement>& cand) {
      std::vector<TrackElement> keep;
      std::set<int> seen_images;
      for (const auto& el : cand) {
        if (seen_images.count(el.image_id)) continue;
        const Image& im = rec.images.at(el.image_id);
        Eigen::Vector2d px;
        if (!rec.projectPoint(P, im, &px)) continue;
        if ((px - im.points2d[el.point2d_idx]).norm() > thr) continue;
        keep.push_back(el);
        seen_images.insert(el.image_id);
      }
      return keep;
    };
    auto dlt = [&](const std::vector<TrackElement>& t) {
      std::vector<Matrix34d> P;
      std::vector<Eigen::Vector2d> xs;
      for (const auto& el : t) {
        P.push_back(projectionOf(rec.images.at(el.image_id)));
        xs.push_back(normalized(rec, el.image_id, el.point2d_idx));
      }
      return triangulateMultiView(P, xs);
    };
    std::vector<TrackElement> track;
    Eigen::Vector3d X;
    // All observations at once first; on failure seed from the new view and one other.
    X = dlt(obs);
    track = consistent(X, obs);
    if (track.size() != obs.size()) {
      track.clear();
      for (size_t k = 1; k < obs.size() && track.size() < 2; ++k) {
        const Eigen::Vector3d X2 = dlt({obs[0], obs[k]});
        auto t2 = consistent(X2, obs);
        if (t2.size() >= 2 && goodAngle(rec, t2, X2)) {
          X = t2.size() > 2 ? dlt(t2) : X2;
          track = consistent(X, t2);
        }
      }
    }
    if (track.size() < 2 || !goodAngle(rec, track, X)) continue;
    rec.addPoint(X, track);
    ++created;
  }
  return created;
}

int IncrementalMapper::completeAndMerge(Reconstruction& rec) {
  ScopedTiming st(timing_, "complete_merge");
  const double thr = opt_.max_reproj_error;
  int changes = 0;
  for (int image_id : rec.registeredIds()) {
    const int n = static_cast<int>(rec.images.at(image_id).points2d.size());
    for (int i = 0; i < n; ++i) {
      const int64_t pid = rec.images.at(image_id).point3d_ids[i];
      if (pid < 0) continue;
      for (const auto& c : in_.graph.correspondences(image_id, i)) {
        Image& other = rec.images.at(c.image_id);
        if (!other.registered) continue;
        auto pit = rec.points.find(pid);
        if (pit == rec.points.end()) break;
        const int64_t qid = other.point3d_ids[c.point2d_idx];
        if (qid == pid) continue;
        const bool already_in_image = std::any_of(pit->second.track.begin(), pit->second.track.end(),
                                                  [&](const TrackElement& e) { return e.image_id == c.image_id; });
        if (qid < 0) {
          if (already_in_image) continue;
          if (rec.reprojectionError(pit->second, {c.image_id, c.point2d_idx}) <= thr) {
            rec.addObservation(pid, {c.image_id, c.point2d_idx});
            ++changes;
          }
          continue;
        }
        // Merge two points whose tracks meet, if the merged point fits every observation.
        const Point3D& p = pit->second;
        const Point3D& q = rec.points.at(qid);
        std::set<int> imgs;
        bool conflict = false;
        for (const auto& e : p.track) imgs.insert(e.image_id);
        for (const auto& e : q.track) conflict |= imgs.count(e.image_id) > 0;
        if (conflict) continue;
        const double wp = p.track.size(), wq = q.track.size();
        Point3D merged;
        merged.xyz = (wp * p.xyz + wq * q.xyz) / (wp + wq);
        bool ok = true;
        for (const auto* t : {&p.track, &q.track})
          for (const auto& e : *t) ok = ok && rec.reprojectionError(merged, e) <= thr;
        if (!ok) continue;
        rec.mergePoints(pid, qid);
        ++changes;
      }
    }
  }
  return changes;
}

int IncrementalMapper::filterPoints(Reconstruction& rec, const std::set<int64_t>* only) {
  ScopedTiming st(timing_, "filter");
  std::vector<int64_t> ids;
  if (only) ids.assign(only->begin(), only->end());
  else for (const auto& [id, p] : rec.points) ids.push_back(id);
  int removed = 0;
  for (int64_t id : ids) {
    auto it = rec.points.find(id);
    if (it == rec.points.end()) continue;
    std::vector<TrackElement> bad;
    for (const auto& el : it->second.track)
      if (rec.reprojectionError(it->second, el) > opt_.max_reproj_error) bad.push_back(el);
    for (const auto& el : bad) {
      rec.deleteObservation(el.image_id, el.point2d_idx);
      ++removed;
    }
    it = rec.points.find(id);
    if (it == rec.points.end()) continue;
    if (!goodAngle(rec, it->second.track, it->second.xyz)) {
      removed += static_cast<int>(it->second.track.size());
      rec.deletePoint(id);
    }
  }
  return removed;
}

void IncrementalMapper::localAdjust(Reconstruction& rec, int image_id) {
  // The new image and the registered images sharing the most 3D points with it.
  std::map<int, int> shared;
  for (int64_t pid : rec.images.at(image_id).point3d_ids) {
    if (pid < 0) continue;
    for (const auto& el : rec.points.at(pid).track)
      if (el.image_id != image_id) ++shared[el.image_id];
  }
  std::vector<std::pair<int, int>> order;
  for (const auto& [id, n] : shared) order.push_back({n, id});
  std::sort(order.rbegin(), order.rend());
  std::set<int> variable{image_id}, constant;
  for (size_t k = 0; k < order.size(); ++k) {
    if (static_cast<int>(k) < opt_.local_ba_images - 1) variable.insert(order[k].second);
    else constant.insert(order[k].second);
  }
  // Images outside the window observing the window's points stay fixed; so does the gauge.
  std::set<int64_t> pts;
  for (int id : variable)
    for (int64_t pid : rec.images.at(id).point3d_ids)
      if (pid >= 0) pts.insert(pid);
  for (int64_t pid : pts)
    for (const auto& el : rec.points.at(pid).track)
      if (!variable.count(el.image_id)) constant.insert(el.image_id);
  if (constant.empty() && variable.size() > 1) {
    // Nothing anchors the window: hold its oldest member.
    const int first = *variable.begin() == image_id ? *std::next(variable.begin()) : *variable.begin();
    variable.erase(first);
    constant.insert(first);
  }
  BundleOptions bo;
  bo.refine_focal = bo.refine_distortion = bo.refine_principal_point = false;
  bo.max_iterations = 12;
  bo.fix_gauge = false;
  {
    ScopedTiming st(timing_, "local_ba");
    bundleAdjust(rec, bo, variable, constant);
  }
  filterPoints(rec, &pts);
}

void IncrementalMapper::distortionMode(const Reconstruction& rec, BundleOptions* bo) const {
  std::string mode = opt_.refine_distortion;
  if (mode == "auto") {
    // Largest normalised image radius: tan of the half-diagonal field of view.
    double r = 1e9;
    for (const auto& [id, c] : rec.cameras) r = std::min(r, std::hypot(c.width / 2.0, c.height / 2.0) / c.focalX());
    mode = r < 0.35 ? "none" : r < 0.6 ? "k1" : "k1k2";
  }
  bo->refine_distortion = mode != "none";
  bo->refine_k2 = mode == "k1k2";
}

void IncrementalMapper::globalAdjust(Reconstruction& rec, bool final_pass, std::optional<double> tolerance) {
  BundleOptions bo;
  const int n = rec.numRegistered();
  bo.refine_focal = opt_.refine_focal && n >= 3;
  distortionMode(rec, &bo);
  // In auto mode distortion waits for the final passes: while the focal length is still a guess,
  // the field of view (and so whether k1/k2 are observable) is not known.
  const bool wait = opt_.refine_distortion == "auto" && !final_pass;
  bo.refine_distortion = bo.refine_distortion && n >= 4 && !wait;
  bo.refine_principal_point = false;
  // The passes while the model grows stop after 10 iterations: they move the model most of the
  // way, and the final pass converges anyway; fewer cost accuracy (docs/benchmarks.md, "Bundle
  // adjustment's stopping rules").
  bo.max_iterations = final_pass ? opt_.ba_max_iterations : std::min(opt_.ba_max_iterations, 10);
  bo.function_tolerance = tolerance.value_or(whole_model_tolerance_);
  rec.normalize();
  {
    ScopedTiming st(timing_, "global_ba");
    bundleAdjust(rec, bo);
  }
  filterPoints(rec, nullptr);
}

IncrementalMapper::Trial IncrementalMapper::trialAdjust(const Reconstruction& held, bool principal_point, bool second_radial_term) {
  Trial t{held, 0.0};
  BundleOptions bo;
  bo.refine_focal = opt_.refine_focal;
  distortionMode(t.model, &bo);
  bo.refine_principal_point = principal_point;
  if (second_radial_term) bo.refine_distortion = bo.refine_k2 = true;
  bo.max_iterations = opt_.ba_max_iterations;
  bo.function_tolerance = whole_model_tolerance_;
  {
    ScopedTiming st(timing_, principal_point ? "principal_point" : "second_radial_term");
    bundleAdjust(t.model, bo);
  }
  filterPoints(t.model, nullptr);
  t.error = t.model.meanReprojectionError();
  t.enough_points = t.model.points.size() >= 0.95 * held.points.size();
  return t;
}

void IncrementalMapper::finalAdjust(Reconstruction& rec) {
  const bool trial_follows = opt_.refine_principal_point && rec.numRegistered() >= 5;
  // With the principal point trial to follow, the pass with the centre held only has to bring the
  // model near its optimum: the trial starts from there and converges anyway, and the held pass is
  // taken to the usual tolerance only where its result is the one kept (the trial rejected or a
  // close call), so it stops at a relative cost change of 1e-4. Not looser: the trial must start
  // near the held optimum or it settles elsewhere along the principal point's trade-off with tilt
  // (docs/benchmarks.md, "Bundle adjustment's stopping rules").
  globalAdjust(rec, true, trial_follows ? kNearOptimumTolerance : whole_model_tolerance_);
  if (!trial_follows) return;
  double before = rec.meanReprojectionError();
  Trial centre = trialAdjust(rec, true, false);
  const auto wins = [&](const Trial& t, double gain) { return t.enough_points && t.error < before * (1.0 - gain); };
  // A held model closer to its optimum has a lower error: decide against that one unless the
  // trial wins by twice the margin.
  if (!wins(centre, 2 * opt_.principal_point_min_gain)) {
    globalAdjust(rec, true);
    before = rec.meanReprojectionError();
  }
  const double g = opt_.principal_point_min_gain;
  bool keep = wins(centre, g);
  // Where one radial term is refined (a moderate field of view, auto mode), the principal point
  // also moves the distortion's centre: higher-order radial distortion left unmodelled, seen
  // through features spread unevenly over the photos, is then absorbed by shifting the centre and
  // tilting every camera by the same angle. The shift stands only if a second radial term, with
  // the centre held, does not explain as much.
  BundleOptions mode;
  distortionMode(rec, &mode);
  if (keep && opt_.refine_distortion == "auto" && mode.refine_distortion && !mode.refine_k2) {
    Trial radial = trialAdjust(rec, false, true);
    const bool centre_beats_radial = centre.error < radial.error * (1.0 - g);
    logInfo("principal point refinement: a second radial term instead gives ", radial.error, " px",
            centre_beats_radial ? "" : ": the centre stays, the second radial term is kept");
    if (!centre_beats_radial) {
      keep = false;
      if (wins(radial, g)) rec = std::move(radial.model);
    }
  }
  logInfo("principal point refinement: reprojection ", before, " -> ", centre.error, " px, ", keep ? "kept" : "rejected (not significant)");
  if (keep) rec = std::move(centre.model);
}

std::vector<Reconstruction> IncrementalMapper::run(const Progress& progress) {
  // The incremental model is already close when it is adjusted as a whole: stopping at a relative
  // cost change of 1e-5 rather than 1e-6 halves the final passes with the same accuracy. The
  // global mapper keeps 1e-6: its adjustments start far off (docs/benchmarks.md, "Bundle
  // adjustment's stopping rules").
  whole_model_tolerance_ = 1e-5;
  {
    ScopedTiming st(timing_, "self_calibrate");
    selfCalibrate();
  }
  std::vector<Reconstruction> models;
  std::set<int> taken;
  const int total = static_cast<int>(in_.images.size());
  while (static_cast<int>(taken.size()) + 2 <= total) {
    progress.check();
    Reconstruction rec = emptyModel();
    bool initialized;
    {
      ScopedTiming st(timing_, "initialize");
      initialized = initialize(rec, taken);
    }
    if (!initialized) break;
    growModel(rec, taken, progress, models.size() + 1, static_cast<int>(taken.size()));
    finishModel(rec, progress);
    for (int id : rec.registeredIds()) taken.insert(id);
    logInfo("model ", models.size() + 1, ": ", rec.numRegistered(), " images, ", rec.points.size(), " points");
    if (rec.numRegistered() >= std::min(opt_.min_model_size, total)) models.push_back(std::move(rec));
    if (!opt_.multiple_models) break;
  }
  const auto largestFirst = [&] {
    std::stable_sort(models.begin(), models.end(), [](const Reconstruction& a, const Reconstruction& b) {
      return a.numRegistered() > b.numRegistered();
    });
  };
  largestFirst();
  if (models.size() > 1) {
    absorbOtherModels(models, progress);
    largestFirst();
  }
  logTiming();
  progress.report(1.0, "structure from motion done");
  return models;
}

void IncrementalMapper::growModel(Reconstruction& rec, const std::set<int>& excluded, const Progress& progress, size_t model_number,
                                  int done_elsewhere) {
  const int total = static_cast<int>(in_.images.size());
  int last_global = rec.numRegistered();
  std::set<int> failed;
  NextBestView nbv(in_.graph);
  for (;;) {
    progress.report(static_cast<double>(std::min(total, done_elsewhere + rec.numRegistered())) / total,
                    "registered " + std::to_string(rec.numRegistered()) + " images in model " + std::to_string(model_number));
    // Next-best view: most features that see an existing 3D point.
    std::vector<std::pair<int, int>> cand;
    {
      ScopedTiming st(timing_, "next_best_view");
      cand = nbv.candidates(rec, [&](int id) { return excluded.count(id) > 0 || failed.count(id) > 0; }, opt_.abs_pose_min_inliers);
    }
    if (cand.empty()) return;
    bool registered = false;
    for (const auto& [visible, id] : cand) {
      progress.check();
      if (!registerImage(rec, id)) {
        failed.insert(id);
        continue;
      }
      registered = true;
      triangulateImage(rec, id);
      // The local adjustment is left out where a global one follows at once: it would be undone.
      const bool global = rec.numRegistered() >= last_global * opt_.global_ba_growth || rec.numRegistered() <= 4;
      if (!global) localAdjust(rec, id);
      if (global) {
        globalAdjust(rec, false);
        completeAndMerge(rec);
        for (int rid : rec.registeredIds()) triangulateImage(rec, rid);
        last_global = rec.numRegistered();
      }
      failed.clear();  // a grown model may now let earlier failures register
      break;
    }
    if (!registered) return;
  }
}

void IncrementalMapper::finishModel(Reconstruction& rec, const Progress& progress) {
  // Final refinement: tracks completed, then everything free, principal point if asked. (No
  // global pass before completing the tracks: it changed nothing measurable.)
  progress.check();
  completeAndMerge(rec);
  for (int rid : rec.registeredIds()) triangulateImage(rec, rid);
  finalAdjust(rec);
}

void IncrementalMapper::absorbOtherModels(std::vector<Reconstruction>& models, const Progress& progress) {
  // A photo taken by an earlier, smaller model was never tried against the later ones: where a
  // ring's weak link split the photos, the largest model may still register them.
  Reconstruction& main = models.front();
  const int before = main.numRegistered();
  growModel(main, {}, progress, 1, 0);
  if (main.numRegistered() == before) return;
  finishModel(main, progress);
  logInfo("largest model: ", before, " -> ", main.numRegistered(), " images with the photos of the other models tried again");
  // Models whose photos have all joined the largest one are gone; the others stay as they were.
  const std::set<int> in_main = [&] {
    const auto ids = main.registeredIds();
    return std::set<int>(ids.begin(), ids.end());
  }();
  std::vector<Reconstruction> kept;
  kept.push_back(std::move(main));
  for (size_t k = 1; k < models.size(); ++k) {
    bool all_in = true;
    for (int id : models[k].registeredIds()) all_in = all_in && in_main.count(id);
    if (!all_in) kept.push_back(std::move(models[k]));
  }
  models = std::move(kept);
}

}  // namespace parallax

namespace parallax {

std::vector<Reconstruction> IncrementalMapper::runGlobal(const Progress& progress) {
  whole_model_tolerance_ = 1e-6;
  {
    ScopedTiming st(timing_, "self_calibrate");
    selfCalibrate();
  }
  // The pairs' relative poses are only as good as the focal lengths they were computed with. A
  // focal length self-calibrated from fundamental matrices can be far off (the temple ring: 343 px
  // for 1520): when the adjustment moves a focal length by more than 2 %, the pass is redone
  // from the adjusted intrinsics (at most four passes).
  std::vector<Reconstruction> models;
  for (int pass = 0; pass < 4; ++pass) {
    models = globalPass(progress);
    if (models.empty()) return models;
    bool moved = false;
    for (auto& [id, cam] : in_.cameras) {
      const Camera& adjusted = models.front().cameras.at(id);
      if (std::abs(adjusted.focalX() / cam.focalX() - 1) > 0.02) moved = true;
    }
    if (!moved) break;
    logInfo("global sfm: focal lengths moved by more than 2 % in the adjustment; again from the adjusted intrinsics");
    for (auto& [id, cam] : in_.cameras) {
      cam = models.front().cameras.at(id);
      // Distortion fitted around wrong poses is no guide: start again without it.
      for (size_t k = 3; k < cam.params.size(); ++k) cam.params[k] = 0;
    }
  }
  logTiming();
  progress.report(1.0, "structure from motion done");
  return models;
}

// Where the time went, per step, summed over the run.
void IncrementalMapper::logTiming() const {
  std::string t;
  for (const auto& [k, v] : timing_) t += " " + k + "=" + std::to_string(v).substr(0, 5);
  logInfo("sfm timing (s):", t);
}

namespace {

struct PairPose {
  int a, b, inliers;
  RelativePose pose;
  bool ok = false;
};
using GlobalTrack = std::vector<std::pair<int, int>>;  // (image, feature)

// Tracks: connected (image, feature) sets along the verified inliers, at most one feature per
// image; the longest first, enough of them to hold every camera (the linear system stays small).
std::vector<GlobalTrack> globalTracks(const std::vector<PairPose>& pp, const RotationAveragingResult& rot, const CorrespondenceGraph& graph) {
  std::map<std::pair<int, int>, int> node;
  std::vector<int> parent;
  auto id_of = [&](int image, int f) {
    auto [it, inserted] = node.try_emplace({image, f}, static_cast<int>(parent.size()));
    if (inserted) parent.push_back(it->second);
    return it->second;
  };
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  for (const auto& p : pp) {
    if (!p.ok || !rot.rotations.count(p.a) || !rot.rotations.count(p.b)) continue;
    const auto& inl = graph.pairInliers(p.a, p.b);
    for (size_t i = 0; i < inl.size(); ++i) {
      if (!p.pose.inlier[i]) continue;
      const int u = find(id_of(p.a, static_cast<int>(inl[i].first))), v = find(id_of(p.b, static_cast<int>(inl[i].second)));
      if (u != v) parent[std::max(u, v)] = std::min(u, v);
    }
  }
  std::map<int, std::vector<std::pair<int, int>>> members;
  for (const auto& [key, id] : node) members[find(id)].push_back(key);
  std::vector<GlobalTrack> tracks;
  for (auto& [root, m] : members) {
    std::set<int> imgs;
    bool clash = false;
    for (const auto& [img, f] : m) clash |= !imgs.insert(img).second;
    if (!clash && m.size() >= 2) tracks.push_back(std::move(m));
  }
  // Longest tracks first, enough of them to hold every camera (the linear system stays small).
  std::stable_sort(tracks.begin(), tracks.end(), [](const auto& x, const auto& y) { return x.size() > y.size(); });
  const size_t max_tracks = std::max<size_t>(2000, 60 * rot.rotations.size());
  if (tracks.size() > max_tracks) tracks.resize(max_tracks);
  return tracks;
}

// Cameras the adjustment could not hold (too few points left): out, as the incremental mapper
// would never have registered them.
void unregisterWeakImages(Reconstruction& rec, int min_points) {
  for (int id : rec.registeredIds()) {
    int seen = 0;
    for (int64_t p : rec.images.at(id).point3d_ids) seen += p >= 0;
    if (seen < min_points) {
      for (int i = 0; i < static_cast<int>(rec.images.at(id).point3d_ids.size()); ++i)
        if (rec.images.at(id).point3d_ids[i] >= 0) rec.deleteObservation(id, i);
      rec.images.at(id).registered = false;
    }
  }
}

}  // namespace

std::vector<Reconstruction> IncrementalMapper::globalPass(const Progress& progress) {
  Reconstruction rec = emptyModel();
  progress.report(0.0, "relative poses of the photo pairs");
  // A relative pose per verified pair (essential matrix on its inliers).
  std::vector<PairPose> pp;
  for (const auto& [key, info] : in_.graph.pairs())
    if (info.num_inliers >= 30 && info.config != TwoViewConfig::Degenerate) pp.push_back({key.first, key.second, info.num_inliers, {}, false});
  {
    ScopedTiming st(timing_, "relative_poses");
    ThreadPool::global().parallelFor(pp.size(), [&](size_t k) {
      PairPose& p = pp[k];
      const auto& inl = in_.graph.pairInliers(p.a, p.b);
      std::vector<Eigen::Vector2d> x1, x2;
      for (const auto& m : inl) {
        x1.push_back(normalized(rec, p.a, m.first));
        x2.push_back(normalized(rec, p.b, m.second));
      }
      const double thr = 0.5 * (pixelThresholdToNormalized(rec, p.a, 2.0) + pixelThresholdToNormalized(rec, p.b, 2.0));
      p.ok = estimateRelativePose(x1, x2, thr, &p.pose) && p.pose.num_inliers >= std::max(20, p.inliers / 2);
    });
  }
  progress.check();
  // Rotations.
  std::vector<RelativeRotation> rel;
  const PairPose* strongest = nullptr;
  for (const auto& p : pp) {
    if (!p.ok) continue;
    rel.push_back({p.a, p.b, p.pose.R, static_cast<double>(p.pose.num_inliers)});
    if (!strongest || p.pose.num_inliers > strongest->pose.num_inliers) strongest = &p;
  }
  if (!strongest) {
    logWarn("global sfm: no pair gave a relative pose");
    return {};
  }
  RotationAveragingResult rot;
  {
    ScopedTiming st(timing_, "rotation_averaging");
    rot = averageRotations(rel);
  }
  logInfo("global sfm: ", rel.size(), " pair poses, rotations of ", rot.rotations.size(), " images averaged in ", rot.iterations,
          " iterations, ", rot.outlier_pairs, " pairs disagree (> 5 deg)");
  progress.report(0.2, "camera positions");
  const std::vector<GlobalTrack> tracks = globalTracks(pp, rot, in_.graph);
  std::vector<RayObservation> rays;
  for (size_t t = 0; t < tracks.size(); ++t)
    for (const auto& [img, f] : tracks[t]) {
      const Eigen::Vector3d v = rot.rotations.at(img).transpose() * normalized(rec, img, f).homogeneous();
      rays.push_back({img, static_cast<int>(t), v.normalized()});
    }
  // Positions, twice: the second time without the rays the first solution calls wrong.
  const Eigen::Vector3d dir = -(rot.rotations.at(strongest->b).transpose() * strongest->pose.t);
  PositionsResult pos;
  {
    ScopedTiming st(timing_, "positions");
    pos = positionsFromPoints(rays, static_cast<int>(tracks.size()), strongest->a, strongest->b, dir);
  }
  logInfo("global sfm: positions of ", pos.centres.size(), " images from ", rays.size(), " rays of ", tracks.size(), " tracks");
  if (pos.centres.size() < 2) return {};
  for (const auto& [id, c] : pos.centres) {
    Image& img = rec.images.at(id);
    img.q = Eigen::Quaterniond(rot.rotations.at(id));
    img.t = -rot.rotations.at(id) * c;
    img.registered = true;
  }
  progress.report(0.4, "triangulation and bundle adjustment");
  // Points along the correspondence graph, then the incremental mapper's refinement passes.
  for (int id : rec.registeredIds()) triangulateImage(rec, id);
  filterPoints(rec, nullptr);
  for (int pass = 0; pass < 3; ++pass) {
    progress.check();
    globalAdjust(rec, false);
    completeAndMerge(rec);
    for (int id : rec.registeredIds()) triangulateImage(rec, id);
  }
  unregisterWeakImages(rec, opt_.abs_pose_min_inliers);
  // The three passes above adjusted the model; its tracks are completed once more before the
  // final adjustment.
  progress.check();
  completeAndMerge(rec);
  for (int id : rec.registeredIds()) triangulateImage(rec, id);
  finalAdjust(rec);
  logInfo("global model: ", rec.numRegistered(), " images, ", rec.points.size(), " points");
  std::vector<Reconstruction> models;
  if (rec.numRegistered() >= std::min(opt_.min_model_size, static_cast<int>(in_.images.size()))) models.push_back(std::move(rec));
  return models;
}

void MapperOptions::check() const {
  requirePositive("sfm.max_reproj_error", max_reproj_error);
  requireBetween("sfm.min_tri_angle", min_tri_angle_deg, 0, 90);
  requireBetween("sfm.init_tri_angle_deg", init_tri_angle_deg, 1e-6, 90);
  requireAtLeast("sfm.init_min_points", init_min_points, 5);
  requireAtLeast("sfm.init_candidates", init_candidates, 1);
  requireAtLeast("sfm.abs_pose_min_inliers", abs_pose_min_inliers, 3);
  requireBetween("sfm.abs_pose_min_ratio", abs_pose_min_ratio, 0, 1);
  requireAtLeast("sfm.local_ba_images", local_ba_images, 1);
  requireAtLeast("sfm.global_ba_growth", global_ba_growth, 1);
  if (refine_distortion != "auto" && refine_distortion != "none" && refine_distortion != "k1" && refine_distortion != "k1k2")
    throw Error("sfm.refine_distortion '" + refine_distortion + "'", "is none of auto, none, k1, k1k2");
  requireAtLeast("sfm.principal_point_min_gain", principal_point_min_gain, 0);
  requireAtLeast("sfm.min_model_size", min_model_size, 2);
  requireAtLeast("sfm.ba_max_iterations", ba_max_iterations, 1);
}

}  // namespace parallax
