#include "mvs/pmvs.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <deque>
#include <unordered_map>

#include "base/error.h"
#include "base/option_check.h"
#include "base/thread_pool.h"
#include "base/timer.h"

namespace parallax {

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// Linear two-view triangulation.
Eigen::Vector3d triangulate(const Eigen::Matrix<double, 3, 4>& P1, const Eigen::Matrix<double, 3, 4>& P2,
                            const Eigen::Vector2d& x1, const Eigen::Vector2d& x2) {
  Eigen::Matrix4d A;
  A.row(0) = x1.x() * P1.row(2) - P1.row(0);
  A.row(1) = x1.y() * P1.row(2) - P1.row(1);
  A.row(2) = x2.x() * P2.row(2) - P2.row(0);
  A.row(3) = x2.y() * P2.row(2) - P2.row(1);
  const Eigen::Vector4d X = Eigen::JacobiSVD<Eigen::Matrix4d>(A, Eigen::ComputeFullV).matrixV().col(3);
  return X.head<3>() / X.w();
}

// PMVS's neighbour relation: each centre lies near the other's plane, within twice the world size
// of one cell at the first patch (seen from its reference image).
bool areNeighbours(const Patch& p, const Patch& q, const DenseView& p_ref, int cell_size) {
  const double rho = cell_size * (p_ref.R * p.centre + p_ref.t).z() / p_ref.K(0, 0);
  const Eigen::Vector3d d = q.centre - p.centre;
  return std::abs(d.dot(p.normal)) + std::abs(d.dot(q.normal)) < 2 * rho;
}

// What expansion and matching propose: a new patch and the cell it was made for.
struct Proposal {
  Patch patch;
  int image = -1, cell = -1;
};

class PmvsSolver {
 public:
  PmvsSolver(const PmvsInput& in, const PmvsOptions& o)
      : in_(in), o_(o), views_(*in.views), photo_(*in.views, *in.greys, o.window), n_(static_cast<int>(views_.size())) {
    if (o.cell_size < 1) throw Error("pmvs", "the cell size must be at least 1 pixel");
    if (o.min_views < 2) throw Error("pmvs", "a patch needs at least 2 views");
    cos_max_ = std::cos(o.max_angle_deg * kPi / 180.0);
    near_.resize(n_);
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j)
        if (i != j && views_[i].viewDirection().dot(views_[j].viewDirection()) >= cos_max_ &&
            (views_[i].center() - views_[j].center()).norm() > 0)
          near_[i].push_back(j);
    gw_.resize(n_), gh_.resize(n_), qt_.resize(n_), qf_.resize(n_);
    for (int j = 0; j < n_; ++j) {
      gw_[j] = (views_[j].width + o.cell_size - 1) / o.cell_size;
      gh_[j] = (views_[j].height + o.cell_size - 1) / o.cell_size;
      qt_[j].assign(static_cast<size_t>(gw_[j]) * gh_[j], {});
      qf_[j].assign(static_cast<size_t>(gw_[j]) * gh_[j], {});
    }
  }

  PmvsResult solve(const Progress& progress) {
    PmvsResult r;
    Timer t;
    match(progress.sub(0, 0.2));
    r.stats.features = features_;
    r.stats.seeds = static_cast<int>(patches_.size());
    r.stats.sparse_seeds = sparse_seeds_;
    r.stats.seconds_match = t.seconds();
    for (int round = 0; round < o_.rounds; ++round) {
      const double a = 0.2 + 0.8 * round / o_.rounds, b = 0.2 + 0.8 * (round + 1) / o_.rounds;
      t = Timer();
      expand(progress.sub(a, a + 0.8 * (b - a)));
      r.stats.expanded.push_back(aliveCount());
      if (o_.normal_correction) r.stats.normals_corrected += correctNormals();
      r.stats.seconds_expand += t.seconds();
      t = Timer();
      filter();
      r.stats.filtered.push_back(aliveCount());
      r.stats.seconds_filter += t.seconds();
      progress.report(b, "round " + std::to_string(round + 1) + ": " + std::to_string(aliveCount()) + " patches");
    }
    for (size_t i = 0; i < patches_.size(); ++i)
      if (alive_[i]) r.patches.push_back(std::move(patches_[i]));
    return r;
  }

 private:
  // --- cells -------------------------------------------------------------------------------
  int cellOf(const Eigen::Vector3d& c, int j) const {
    Eigen::Vector2d x;
    double d;
    if (!views_[j].project(c, &x, &d)) return -1;
    const int cx = static_cast<int>(std::floor(x.x() / o_.cell_size)), cy = static_cast<int>(std::floor(x.y() / o_.cell_size));
    if (cx < 0 || cy < 0 || cx >= gw_[j] || cy >= gh_[j]) return -1;
    return cy * gw_[j] + cx;
  }
  double depthIn(const Eigen::Vector3d& c, int j) const { return (views_[j].R * c + views_[j].t).z(); }

  bool neighbours(const Patch& p, const Patch& q) const { return areNeighbours(p, q, views_[p.ref], o_.cell_size); }

  // Some live patch matched in image j lies in front of p there, and is not p's neighbour.
  bool occluded(const Patch& p, int j) const {
    const int cell = cellOf(p.centre, j);
    if (cell < 0) return true;
    const double d = depthIn(p.centre, j);
    for (int q : qt_[j][cell])
      if (alive_[q] && depthIn(patches_[q].centre, j) < d && !neighbours(p, patches_[q])) return true;
    return false;
  }

  std::vector<int> visibleSet(const Patch& p) const {
    std::vector<int> v;
    if (!photo_.facesAndInside(p.centre, p.normal, p.ref, cos_max_)) return v;
    v.push_back(p.ref);
    for (int j : near_[p.ref])
      if (photo_.facesAndInside(p.centre, p.normal, j, cos_max_) && !occluded(p, j)) v.push_back(j);
    return v;
  }

  // Fills V, T and the score of a patch whose centre, normal and reference are set; optimises it.
  // False when it does not reach min_views matching images.
  bool evaluate(Patch& p) const {
    std::vector<int> v = visibleSet(p);
    if (static_cast<int>(v.size()) < o_.min_views) return false;
    std::vector<float> s = photo_.correlations(p.centre, p.normal, p.ref, v);
    std::vector<int> t0;
    for (size_t i = 0; i < v.size(); ++i)
      if (s[i] >= o_.seed_correlation) t0.push_back(v[i]);
    if (static_cast<int>(t0.size()) < o_.min_views) return false;
    optimisePatch(photo_, p, t0);
    return settle(p);
  }

  // Recomputes V and T at the patch's current shape; false when T is too small.
  bool settle(Patch& p) const {
    p.visible = visibleSet(p);
    if (static_cast<int>(p.visible.size()) < o_.min_views) return false;
    const std::vector<float> s = photo_.correlations(p.centre, p.normal, p.ref, p.visible);
    p.good.clear();
    double sum = 0;
    for (size_t i = 0; i < p.visible.size(); ++i)
      if (s[i] >= o_.min_correlation) {
        p.good.push_back(p.visible[i]);
        if (p.visible[i] != p.ref) sum += s[i];
      }
    if (static_cast<int>(p.good.size()) < o_.min_views) return false;
    p.score = static_cast<float>(sum / (p.good.size() - 1));
    return true;
  }

  void registerCells(int id) {
    const Patch& p = patches_[id];
    for (int j : p.visible) {
      const int cell = cellOf(p.centre, j);
      if (cell < 0) continue;
      const bool good = std::find(p.good.begin(), p.good.end(), j) != p.good.end();
      (good ? qt_ : qf_)[j][cell].push_back(id);
    }
  }
  int add(Patch&& p) {
    patches_.push_back(std::move(p));
    alive_.push_back(1);
    const int id = static_cast<int>(patches_.size()) - 1;
    registerCells(id);
    return id;
  }
  void rebuildCells() {
    for (int j = 0; j < n_; ++j) {
      for (auto& c : qt_[j]) c.clear();
      for (auto& c : qf_[j]) c.clear();
    }
    for (size_t i = 0; i < patches_.size(); ++i)
      if (alive_[i]) registerCells(static_cast<int>(i));
  }
  int aliveCount() const { return static_cast<int>(std::count(alive_.begin(), alive_.end(), 1)); }
  bool cellHasNeighbourOf(const Patch& p, int j, int cell) const {
    for (const auto* q : {&qt_[j][cell], &qf_[j][cell]})
      for (int id : *q)
        if (alive_[id] && neighbours(p, patches_[id])) return true;
    return false;
  }

  // --- matching -----------------------------------------------------------------------------
  void match(const Progress& progress) {
    ThreadPool& pool = ThreadPool::global();
    std::vector<std::vector<SeedFeature>> feats(n_);
    pool.parallelFor(n_, [&](size_t i) { feats[i] = detectSeedFeatures((*in_.greys)[i], o_.features); });
    for (const auto& f : feats) features_ += static_cast<int>(f.size());
    std::vector<Eigen::Matrix<double, 3, 4>> P(n_);
    for (int i = 0; i < n_; ++i) {
      Eigen::Matrix<double, 3, 4> Rt;
      Rt << views_[i].R, views_[i].t;
      P[i] = views_[i].K * Rt;
    }
    for (int I = 0; I < n_; ++I) {
      progress.check();
      const DenseView& vi = views_[I];
      std::vector<Eigen::Matrix3d> F(near_[I].size());
      for (size_t k = 0; k < near_[I].size(); ++k) {
        const DenseView& vj = views_[near_[I][k]];
        const Eigen::Matrix3d R = vj.R * vi.R.transpose();
        const Eigen::Vector3d t = vj.t - R * vi.t;
        F[k] = vj.K.inverse().transpose() * skew(t) * R * vi.K.inverse();
      }
      // Features whose cell already holds a patch (from earlier references) are not tried.
      std::vector<int> todo;
      for (size_t f = 0; f < feats[I].size(); ++f) {
        const int cell = static_cast<int>(feats[I][f].y) / o_.cell_size * gw_[I] + static_cast<int>(feats[I][f].x) / o_.cell_size;
        if (qt_[I][cell].empty() && qf_[I][cell].empty()) todo.push_back(static_cast<int>(f));
      }
      const double dmin = in_.depth_min.empty() ? 0 : 0.5 * in_.depth_min[I];
      const double dmax = in_.depth_max.empty() ? 1e300 : 2.0 * in_.depth_max[I];
      std::vector<Proposal> found(todo.size());
      pool.parallelFor(todo.size(), [&](size_t k) {
        if (k % 64 == 0) progress.check();
        const SeedFeature& f = feats[I][todo[k]];
        const Eigen::Vector3d x(f.x, f.y, 1.0);
        std::vector<std::pair<double, Eigen::Vector3d>> cands;
        for (size_t s = 0; s < near_[I].size(); ++s) {
          const int J = near_[I][s];
          const Eigen::Vector3d l = F[s] * x;
          const double ln = std::hypot(l.x(), l.y());
          if (ln < 1e-12) continue;
          for (const SeedFeature& g : feats[J]) {
            if (g.type != f.type || std::abs(l.x() * g.x + l.y() * g.y + l.z()) > o_.epipolar_px * ln) continue;
            const Eigen::Vector3d X = triangulate(P[I], P[J], {f.x, f.y}, {g.x, g.y});
            const double di = depthIn(X, I);
            if (!(di > dmin && di < dmax) || depthIn(X, J) <= 0) continue;
            const double key = o_.seed_order == SeedOrder::Depth ? di : (X - vi.center()).norm();
            cands.push_back({key, X});
          }
        }
        std::sort(cands.begin(), cands.end(), [](const auto& a, const auto& b) {
          return a.first != b.first ? a.first < b.first : std::lexicographical_compare(a.second.data(), a.second.data() + 3, b.second.data(), b.second.data() + 3);
        });
        if (static_cast<int>(cands.size()) > o_.max_candidates) cands.resize(o_.max_candidates);
        for (const auto& [key, X] : cands) {
          Patch p;
          p.centre = X;
          p.normal = (vi.center() - X).normalized();
          p.ref = I;
          if (evaluate(p)) {
            found[k].patch = std::move(p);
            found[k].image = I;
            break;
          }
        }
      });
      for (auto& pr : found) commitSeed(std::move(pr));
      progress.report((I + 1.0) / (n_ + (o_.sparse_seeds ? 1 : 0)), "seeds from view " + vi.name);
    }
    if (o_.sparse_seeds) {
      std::vector<Proposal> found(in_.sparse.size());
      pool.parallelFor(in_.sparse.size(), [&](size_t k) {
        if (k % 64 == 0) progress.check();
        const SparseSeed& s = in_.sparse[k];
        int ref = -1;
        double best = 1e300;
        for (int v : s.views) {
          const double d = (views_[v].center() - s.xyz).norm();
          if (d < best) best = d, ref = v;
        }
        if (ref < 0) return;
        const int cell = cellOf(s.xyz, ref);
        if (cell < 0 || !qt_[ref][cell].empty() || !qf_[ref][cell].empty()) return;
        Patch p;
        p.centre = s.xyz;
        p.normal = (views_[ref].center() - s.xyz).normalized();
        p.ref = ref;
        if (evaluate(p)) found[k].patch = std::move(p), found[k].image = ref;
      });
      const size_t before = patches_.size();
      for (auto& pr : found) commitSeed(std::move(pr));
      sparse_seeds_ = static_cast<int>(patches_.size() - before);
    }
  }

  void commitSeed(Proposal&& pr) {
    if (pr.image < 0) return;
    const int cell = cellOf(pr.patch.centre, pr.patch.ref);
    if (cell < 0 || !qt_[pr.patch.ref][cell].empty()) return;  // one seed per reference cell
    add(std::move(pr.patch));
  }

  // --- expansion ----------------------------------------------------------------------------
  void expand(const Progress& progress) {
    std::deque<int> queue;
    for (size_t i = 0; i < patches_.size(); ++i)
      if (alive_[i]) queue.push_back(static_cast<int>(i));
    size_t done = 0;
    ThreadPool& pool = ThreadPool::global();
    while (!queue.empty()) {
      progress.check();
      std::vector<int> batch;
      while (!queue.empty() && static_cast<int>(batch.size()) < o_.batch) batch.push_back(queue.front()), queue.pop_front();
      std::vector<std::vector<Proposal>> out(batch.size());
      pool.parallelFor(batch.size(), [&](size_t k) { out[k] = proposeAround(patches_[batch[k]]); });
      for (auto& props : out)
        for (auto& pr : props) {
          if (cellHasNeighbourOf(pr.patch, pr.image, pr.cell)) continue;
          const int ref_cell = cellOf(pr.patch.centre, pr.patch.ref);
          if (ref_cell < 0 || cellHasNeighbourOf(pr.patch, pr.patch.ref, ref_cell)) continue;
          queue.push_back(add(std::move(pr.patch)));
        }
      done += batch.size();
      progress.report(static_cast<double>(done) / (done + queue.size()), std::to_string(aliveCount()) + " patches");
    }
  }

  std::vector<Proposal> proposeAround(const Patch& p) const {
    std::vector<Proposal> out;
    std::vector<int> ref_cells{cellOf(p.centre, p.ref)};
    static const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
    for (int j : p.good) {
      const int cell = cellOf(p.centre, j);
      if (cell < 0) continue;
      const int cx = cell % gw_[j], cy = cell / gw_[j];
      for (int k = 0; k < 4; ++k) {
        const int nx = cx + dx[k], ny = cy + dy[k];
        if (nx < 0 || ny < 0 || nx >= gw_[j] || ny >= gh_[j]) continue;
        const int ncell = ny * gw_[j] + nx;
        if (cellHasNeighbourOf(p, j, ncell)) continue;
        // The new patch: where the ray through the cell's centre meets p's plane.
        const DenseView& v = views_[j];
        const Eigen::Vector3d C = v.center();
        const Eigen::Vector3d ray = (v.unproject((nx + 0.5) * o_.cell_size, (ny + 0.5) * o_.cell_size, 1.0) - C).normalized();
        const double denom = p.normal.dot(ray);
        if (std::abs(denom) < 1e-6) continue;
        const double s = p.normal.dot(p.centre - C) / denom;
        if (s <= 0) continue;
        Proposal pr;
        pr.patch.centre = C + s * ray;
        pr.patch.normal = p.normal;
        pr.patch.ref = p.ref;
        pr.image = j;
        pr.cell = ncell;
        if (cellOf(pr.patch.centre, j) != ncell) continue;
        // The same spot proposed from another of p's images, or already covered in the reference.
        const int ref_cell = cellOf(pr.patch.centre, p.ref);
        if (ref_cell < 0 || std::find(ref_cells.begin(), ref_cells.end(), ref_cell) != ref_cells.end() ||
            cellHasNeighbourOf(pr.patch, p.ref, ref_cell))
          continue;
        ref_cells.push_back(ref_cell);
        if (evaluate(pr.patch) && cellOf(pr.patch.centre, j) == ncell) out.push_back(std::move(pr));
      }
    }
    return out;
  }

  // --- the garden paper's normal correction ---------------------------------------------------
  // A patch whose reference-image neighbourhood holds enough neighbouring patches takes the normal
  // of the plane through their centres when that keeps it matching as well.
  int correctNormals() {
    std::vector<Patch> updated(patches_.size());
    std::vector<char> changed(patches_.size(), 0);
    ThreadPool::global().parallelFor(patches_.size(), [&](size_t i) {
      if (!alive_[i]) return;
      const Patch& p = patches_[i];
      const int j = p.ref, cell = cellOf(p.centre, j);
      if (cell < 0) return;
      const int cx = cell % gw_[j], cy = cell / gw_[j];
      std::vector<Eigen::Vector3d> pts{p.centre};
      for (int y = std::max(0, cy - 2); y <= std::min(gh_[j] - 1, cy + 2); ++y)
        for (int x = std::max(0, cx - 2); x <= std::min(gw_[j] - 1, cx + 2); ++x)
          for (int q : qt_[j][y * gw_[j] + x])
            if (q != static_cast<int>(i) && alive_[q] && neighbours(p, patches_[q])) pts.push_back(patches_[q].centre);
      if (pts.size() < 6) return;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const auto& x : pts) mean += x;
      mean /= pts.size();
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (const auto& x : pts) cov += (x - mean) * (x - mean).transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
      if (es.eigenvalues()(0) > 0.1 * es.eigenvalues()(1)) return;  // not a plane
      Eigen::Vector3d n = es.eigenvectors().col(0);
      if (n.dot(p.normal) < 0) n = -n;
      if (n.dot(p.normal) < std::cos(30.0 * kPi / 180.0)) return;
      Patch c = p;
      c.normal = n;
      if (!settle(c) || c.score < p.score - 0.02f || c.good.size() < p.good.size()) return;
      updated[i] = std::move(c);
      changed[i] = 1;
    });
    int count = 0;
    for (size_t i = 0; i < patches_.size(); ++i)
      if (changed[i]) patches_[i] = std::move(updated[i]), ++count;
    if (count) rebuildCells();
    return count;
  }

  // --- filtering ----------------------------------------------------------------------------
  void filter() {
    ThreadPool& pool = ThreadPool::global();
    std::vector<char> remove(patches_.size(), 0);
    // 1. Visibility consistency: a patch in front of patches it occludes, which together match
    // better than it does, is an outlier floating in front of the surface.
    pool.parallelFor(patches_.size(), [&](size_t i) {
      if (!alive_[i]) return;
      const Patch& p = patches_[i];
      double occluded_score = 0;
      for (int j : p.good) {
        const int cell = cellOf(p.centre, j);
        if (cell < 0) continue;
        const double d = depthIn(p.centre, j);
        for (int q : qt_[j][cell])
          if (q != static_cast<int>(i) && alive_[q] && depthIn(patches_[q].centre, j) > d && !neighbours(p, patches_[q]))
            occluded_score += patches_[q].score;
      }
      if (p.good.size() * p.score < occluded_score) remove[i] = 1;
    });
    applyRemovals(remove);
    // 2. Visibility: with the patches now known, too few of a patch's matching images still see it.
    std::vector<std::vector<int>> still(patches_.size());
    pool.parallelFor(patches_.size(), [&](size_t i) {
      if (!alive_[i]) return;
      const Patch& p = patches_[i];
      const std::vector<int> v = visibleSet(p);
      for (int j : p.good)
        if (std::find(v.begin(), v.end(), j) != v.end()) still[i].push_back(j);
      if (static_cast<int>(still[i].size()) < o_.min_views) remove[i] = 1;
    });
    for (size_t i = 0; i < patches_.size(); ++i)
      if (alive_[i] && !remove[i]) patches_[i].good = std::move(still[i]);
    applyRemovals(remove);
    // 3. Quasi-regularity: among the patches in the 3x3 cells around it in its matching images,
    // fewer than a quarter are its neighbours.
    pool.parallelFor(patches_.size(), [&](size_t i) {
      if (!alive_[i]) return;
      const Patch& p = patches_[i];
      std::vector<int> seen;
      for (int j : p.good) {
        const int cell = cellOf(p.centre, j);
        if (cell < 0) continue;
        const int cx = cell % gw_[j], cy = cell / gw_[j];
        for (int y = std::max(0, cy - 1); y <= std::min(gh_[j] - 1, cy + 1); ++y)
          for (int x = std::max(0, cx - 1); x <= std::min(gw_[j] - 1, cx + 1); ++x)
            for (int q : qt_[j][y * gw_[j] + x])
              if (q != static_cast<int>(i) && alive_[q]) seen.push_back(q);
      }
      std::sort(seen.begin(), seen.end());
      seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
      int nb = 0;
      for (int q : seen) nb += neighbours(p, patches_[q]);
      if (seen.empty() || nb < 0.25 * seen.size()) remove[i] = 1;
    });
    applyRemovals(remove);
  }

  void applyRemovals(std::vector<char>& remove) {
    bool any = false;
    for (size_t i = 0; i < patches_.size(); ++i)
      if (remove[i] && alive_[i]) alive_[i] = 0, any = true;
    std::fill(remove.begin(), remove.end(), 0);
    if (any) rebuildCells();
  }

  const PmvsInput& in_;
  const PmvsOptions& o_;
  const std::vector<DenseView>& views_;
  PatchPhotometry photo_;
  int n_;
  double cos_max_ = 0.5;
  std::vector<std::vector<int>> near_;
  std::vector<int> gw_, gh_;
  std::vector<std::vector<std::vector<int>>> qt_, qf_;  // per image, per cell: matching / only visible patches
  std::vector<Patch> patches_;
  std::vector<char> alive_;
  int features_ = 0, sparse_seeds_ = 0;
};

}  // namespace

PmvsResult runPmvs(const PmvsInput& input, const PmvsOptions& options, const Progress& progress) {
  options.check();
  if (!input.views || !input.greys || input.views->size() < 2) throw Error("pmvs", "at least 2 views are needed");
  PmvsSolver solver(input, options);
  return solver.solve(progress);
}

PointCloud patchesToCloud(const std::vector<Patch>& patches, const std::vector<DenseView>& views,
                          const std::function<cv::Mat(int)>& colour) {
  std::vector<std::vector<int>> seen_by(views.size());
  for (size_t i = 0; i < patches.size(); ++i)
    for (int j : patches[i].good)
      if (j >= 0 && j < static_cast<int>(views.size())) seen_by[j].push_back(static_cast<int>(i));
  std::vector<Eigen::Vector3d> sum(patches.size(), Eigen::Vector3d::Zero());
  std::vector<int> count(patches.size(), 0);
  for (size_t j = 0; j < views.size(); ++j) {
    if (seen_by[j].empty()) continue;
    const cv::Mat img = colour(static_cast<int>(j));
    for (int i : seen_by[j]) {
      Eigen::Vector2d x;
      double d;
      if (!views[j].project(patches[i].centre, &x, &d)) continue;
      const int u = static_cast<int>(std::lround(x.x())), v = static_cast<int>(std::lround(x.y()));
      if (u < 0 || v < 0 || u >= img.cols || v >= img.rows) continue;
      const cv::Vec3b c = img.at<cv::Vec3b>(v, u);
      sum[i] += Eigen::Vector3d(c[2], c[1], c[0]);
      ++count[i];
    }
  }
  PointCloud cloud;
  cloud.reserve(patches.size());
  for (size_t i = 0; i < patches.size(); ++i) {
    const Eigen::Vector3d c = count[i] ? Eigen::Vector3d(sum[i] / count[i]) : Eigen::Vector3d(128, 128, 128);
    cloud.xyz.push_back(patches[i].centre.cast<float>());
    cloud.normal.push_back(patches[i].normal.cast<float>());
    cloud.rgb.push_back({static_cast<uint8_t>(std::lround(c.x())), static_cast<uint8_t>(std::lround(c.y())),
                         static_cast<uint8_t>(std::lround(c.z()))});
  }
  return cloud;
}

std::vector<Patch> mergePatchSets(const std::vector<std::vector<Patch>>& sets, const std::vector<DenseView>& views, int cell_size) {
  std::vector<Patch> out;
  std::vector<int> gw(views.size());
  std::vector<std::unordered_map<int, std::vector<int>>> cells(views.size());
  for (size_t j = 0; j < views.size(); ++j) gw[j] = (views[j].width + cell_size - 1) / cell_size;
  auto cellOf = [&](const Eigen::Vector3d& c, int j) {
    Eigen::Vector2d x;
    double d;
    if (!views[j].project(c, &x, &d) || x.x() < 0 || x.y() < 0 || x.x() >= views[j].width || x.y() >= views[j].height) return -1;
    return static_cast<int>(x.y()) / cell_size * gw[j] + static_cast<int>(x.x()) / cell_size;
  };
  for (const auto& set : sets)
    for (const Patch& q : set) {
      if (q.ref < 0 || q.ref >= static_cast<int>(views.size())) continue;
      // Asked in the matching image that sees the patch finest: a coarser one's cell spans several
      // patches that a single run would keep too.
      int finest = -1;
      double finest_depth = 1e300;
      for (int j : q.good) {
        const double d = (views[j].R * q.centre + views[j].t).z() / views[j].K(0, 0);
        if (d > 0 && d < finest_depth) finest_depth = d, finest = j;
      }
      bool duplicate = false;
      const int cell = finest < 0 ? -1 : cellOf(q.centre, finest);
      auto it = cell < 0 ? cells[0].end() : cells[finest].find(cell);
      if (cell >= 0 && it != cells[finest].end())
        for (int k : it->second)
          if (areNeighbours(q, out[k], views[q.ref], cell_size)) { duplicate = true; break; }
      if (duplicate) continue;
      out.push_back(q);
      for (int j : q.good) {
        const int cell = cellOf(q.centre, j);
        if (cell >= 0) cells[j][cell].push_back(static_cast<int>(out.size()) - 1);
      }
    }
  return out;
}

void PmvsOptions::check() const {
  requireAtLeast("dense.pmvs_cell_size", cell_size, 1);
  requireAtLeast("dense.pmvs_window", window, 3);
  requireThat(window % 2 == 1, "dense.pmvs_window", "odd", window);
  requireBetween("dense.pmvs_min_correlation", min_correlation, -1, 1);
  requireBetween("dense.pmvs_seed_correlation", seed_correlation, -1, 1);
  requireAtLeast("dense.pmvs_min_views", min_views, 2);
  requireAtLeast("dense.pmvs_rounds", rounds, 0);
  requireBetween("dense.pmvs_max_angle_deg", max_angle_deg, 1e-6, 180);
  requirePositive("dense.pmvs_epipolar_px", epipolar_px);
  requireAtLeast("dense.pmvs_max_candidates", max_candidates, 1);
  requireAtLeast("dense.pmvs_batch", batch, 1);
  features.check();
}

}  // namespace parallax
