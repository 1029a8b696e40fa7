#include "mvs/patch_match.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "base/option_check.h"
#include "base/thread_pool.h"

namespace parallax {

namespace {

constexpr float kInvalidCost = 2.0f;
// Windows flatter than this (standard deviation 1 % of the stretched intensity range) are noise,
// not texture, however clean the photo: they are left empty instead of matched.
constexpr float kMinWindowVariance = 1e-4f;
// A skipped window whose mean lies within this many grey levels of black is reported as too dark.
constexpr float kDarkLevels = 4.0f;
constexpr int kMaxSamples = 11 * 11;
constexpr int kMaxSources = 16;

// Counter-based random numbers: the same pixel, pass and seed always draw the same values.
struct Rng {
  uint64_t s;
  Rng(uint64_t seed, uint64_t pass, uint64_t pixel) : s(seed * 0x9E3779B97F4A7C15ull ^ (pass + 1) * 0xBF58476D1CE4E5B9ull ^ pixel * 0x94D049BB133111EBull) {}
  uint64_t next() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  float uniform() { return static_cast<float>(next() >> 40) * (1.0f / 16777216.0f); }  // [0, 1)
  float symmetric() { return 2.0f * uniform() - 1.0f; }                              // [-1, 1)
};

struct Hypothesis {
  float depth = 0;
  Eigen::Vector3f normal = Eigen::Vector3f(0, 0, -1);
  bool operator==(const Hypothesis& o) const { return depth == o.depth && normal == o.normal; }
};

struct SourceGeometry {
  Eigen::Matrix3f A;     // K_s R_rel K_ref^-1
  Eigen::Vector3f b;     // K_s t_rel
  Eigen::Matrix3f R_rel; // ref camera -> source camera
  Eigen::Vector3f t_rel;
  Eigen::Matrix3f K, K_inv;
  const float* pixels = nullptr;
  size_t stride = 0;
  int width = 0, height = 0;
  const DepthMap* depth = nullptr;
};

// The reference window at one pixel: sampled values folded into the weights of the weighted NCC.
struct RefWindow {
  float weight[kMaxSamples];  // w_k / sum(w)
  float centred[kMaxSamples]; // w_k (r_k - mean_r) / sum(w)
  float var = 0;              // weighted variance of the reference values
  float mean = 0;             // weighted mean of the reference values
};

enum Verdict : uint8_t { kMatched = 0, kFlat, kDark, kNoisy, kUnmatched, kBorder, kOutside };

// With pixel noise s in both photos, a window of texture variance v correlates at about
// v / (v + s^2) with its true match, so a window whose whole variance is below s^2 / max_cost
// cannot reach the cost threshold: it is skipped instead of matched by chance.
float minWindowVariance(float noise, float max_cost) {
  return std::max(kMinWindowVariance, noise * noise / std::max(max_cost, 1e-3f));
}

class PatchMatchSolver {
 public:
  PatchMatchSolver(const PatchMatchProblem& p, const PatchMatchOptions& o) : p_(p), o_(o) {
    const DenseView& ref = *p.ref;
    W_ = ref.width;
    H_ = ref.height;
    if (p.ref_grey->cols != W_ || p.ref_grey->rows != H_ || p.ref_grey->type() != CV_32F)
      throw Error("view " + ref.name, "matching image does not match the view's size");
    if (p.sources.empty()) throw Error("view " + ref.name, "no source views");
    if (static_cast<int>(p.sources.size()) > kMaxSources) throw Error("view " + ref.name, "too many source views");
    if (o.window_radius < 1 || o.window_radius > 5 || o.window_step < 1) throw Error("patch match", "window radius must be 1 to 5");
    K_ = ref.K.cast<float>();
    K_inv_ = ref.K.inverse().cast<float>();
    for (int dy = -o.window_radius; dy <= o.window_radius; dy += o.window_step)
      for (int dx = -o.window_radius; dx <= o.window_radius; dx += o.window_step) {
        offsets_.push_back({dx, dy});
        spatial_.push_back(std::exp(-(dx * dx + dy * dy) / (2.0f * o.sigma_spatial * o.sigma_spatial)));
      }
    steps_per_row_ = 0;
    for (int dx = -o.window_radius; dx <= o.window_radius; dx += o.window_step) ++steps_per_row_;
    for (const auto& s : p.sources) {
      SourceGeometry g;
      const Eigen::Matrix3d R_rel = s.view->R * ref.R.transpose();
      const Eigen::Vector3d t_rel = s.view->t - R_rel * ref.t;
      g.A = (s.view->K * R_rel * ref.K.inverse()).cast<float>();
      g.b = (s.view->K * t_rel).cast<float>();
      g.R_rel = R_rel.cast<float>();
      g.t_rel = t_rel.cast<float>();
      g.K = s.view->K.cast<float>();
      g.K_inv = s.view->K.inverse().cast<float>();
      if (s.grey->type() != CV_32F || !s.grey->isContinuous()) throw Error("view " + s.view->name, "bad matching image");
      g.pixels = s.grey->ptr<float>(0);
      g.stride = s.grey->step1();
      g.width = s.grey->cols;
      g.height = s.grey->rows;
      g.depth = p.geometric ? s.depth : nullptr;
      if (p.geometric && !s.depth) throw Error("view " + s.view->name, "the geometric pass needs its depth map");
      src_.push_back(g);
    }
    inv_min_ = static_cast<float>(1.0 / p.depth_max);
    inv_max_ = static_cast<float>(1.0 / p.depth_min);
    ref_pixels_ = p.ref_grey->ptr<float>(0);
    ref_stride_ = p.ref_grey->step1();
    min_var_ = minWindowVariance(p.ref_noise, o.max_cost);
    if (p.mask) {
      if (p.mask->cols != W_ || p.mask->rows != H_ || p.mask->type() != CV_8U || !p.mask->isContinuous())
        throw Error("view " + ref.name, "its mask does not match the view's size");
      mask_ = p.mask->ptr<uint8_t>(0);
    }
  }

  // Why each pixel has a depth or none, once the unreliable ones have been emptied.
  void judge(PatchMatchResult* r) const {
    const size_t N = static_cast<size_t>(W_) * H_;
    std::vector<uint8_t> verdict(N);
    ThreadPool::global().parallelFor(H_, [&](size_t y) {
      RefWindow rw;
      for (int x = 0; x < W_; ++x) {
        const size_t i = static_cast<size_t>(y) * W_ + x;
        verdict[i] = windowVerdict(x, static_cast<int>(y), r->depth.depth[i] > 0, &rw);
      }
    });
    PixelVerdicts& v = r->verdicts;
    v = PixelVerdicts();
    v.pixels = N;
    size_t* counts[] = {&v.matched, &v.flat, &v.dark, &v.noisy, &v.unmatched, &v.border, &v.outside};
    for (uint8_t k : verdict) ++*counts[k];
    r->verdict_mask = cv::Mat(H_, W_, CV_8U, verdict.data()).clone();
  }

  PatchMatchResult solve(const Progress& progress) {
    const size_t N = static_cast<size_t>(W_) * H_;
    hyp_.assign(N, Hypothesis());
    cost_.assign(N, kInvalidCost);
    initialise();
    ThreadPool& pool = ThreadPool::global();
    const int passes = 1 + 2 * o_.iterations;
    int pass = 0;
    pool.parallelFor(H_, [&](size_t y) {
      RefWindow rw;
      for (int x = 0; x < W_; ++x) {
        const size_t i = static_cast<size_t>(y) * W_ + x;
        if (prepare(x, static_cast<int>(y), &rw)) cost_[i] = evaluate(x, static_cast<int>(y), rw, hyp_[i]);
      }
    });
    progress.report(static_cast<double>(++pass) / passes, "initial costs");
    for (int it = 0; it < o_.iterations; ++it)
      for (int colour = 0; colour < 2; ++colour) {
        progress.check();
        pool.parallelFor(H_, [&](size_t y) {
          RefWindow rw;
          for (int x = (static_cast<int>(y) + colour) & 1; x < W_; x += 2) update(x, static_cast<int>(y), it, &rw);
        });
        progress.report(static_cast<double>(++pass) / passes, "iteration " + std::to_string(it + 1));
      }
    PatchMatchResult r;
    r.depth.width = r.normal.width = W_;
    r.depth.height = r.normal.height = H_;
    r.depth.depth.resize(N);
    r.normal.normal.resize(3 * N);
    for (size_t i = 0; i < N; ++i) {
      r.depth.depth[i] = hyp_[i].depth;
      for (int k = 0; k < 3; ++k) r.normal.normal[3 * i + k] = hyp_[i].normal[k];
    }
    r.cost = std::move(cost_);
    return r;
  }

 private:
  Eigen::Vector3f ray(int x, int y) const { return K_inv_ * Eigen::Vector3f(float(x), float(y), 1.0f); }

  float randomDepth(Rng& rng) const { return 1.0f / (inv_min_ + rng.uniform() * (inv_max_ - inv_min_)); }

  Eigen::Vector3f facing(Eigen::Vector3f n, const Eigen::Vector3f& r) const {
    if (n.dot(r) > 0) n = -n;
    return n;
  }

  Eigen::Vector3f randomNormal(Rng& rng, const Eigen::Vector3f& r) const {
    Eigen::Vector3f v;
    do v = Eigen::Vector3f(rng.symmetric(), rng.symmetric(), rng.symmetric());
    while (v.squaredNorm() > 1.0f || v.squaredNorm() < 1e-4f);
    return facing(v.normalized(), r);
  }

  void initialise() {
    const size_t N = static_cast<size_t>(W_) * H_;
    if (p_.init_depth) {
      for (size_t i = 0; i < N; ++i) {
        const int x = static_cast<int>(i % W_), y = static_cast<int>(i / W_);
        const float d = p_.init_depth->depth[i];
        Rng rng(o_.seed, 1000, i);
        if (d > 0) {
          hyp_[i].depth = d;
          const float* n = &p_.init_normal->normal[3 * i];
          hyp_[i].normal = Eigen::Vector3f(n[0], n[1], n[2]);
        } else {
          hyp_[i].depth = randomDepth(rng);
          hyp_[i].normal = randomNormal(rng, ray(x, y));
        }
      }
      return;
    }
    for (size_t i = 0; i < N; ++i) {
      Rng rng(o_.seed, 1000, i);
      const int x = static_cast<int>(i % W_), y = static_cast<int>(i / W_);
      hyp_[i].depth = randomDepth(rng);
      hyp_[i].normal = randomNormal(rng, ray(x, y));
    }
    // Sparse points seed their pixel and its 8 neighbours with their depth, facing the camera.
    for (const auto& X : p_.seed_points) {
      Eigen::Vector2d px;
      double d;
      if (!p_.ref->project(X, &px, &d) || d < p_.depth_min || d > p_.depth_max) continue;
      const int cx = static_cast<int>(std::lround(px.x())), cy = static_cast<int>(std::lround(px.y()));
      for (int y = cy - 1; y <= cy + 1; ++y)
        for (int x = cx - 1; x <= cx + 1; ++x) {
          if (x < 0 || y < 0 || x >= W_ || y >= H_) continue;
          const size_t i = static_cast<size_t>(y) * W_ + x;
          hyp_[i].depth = static_cast<float>(d);
          hyp_[i].normal = -ray(x, y).normalized();
        }
    }
  }

  bool masked(int x, int y) const { return mask_ && !mask_[static_cast<size_t>(y) * W_ + x]; }

  bool prepare(int x, int y, RefWindow* rw) const {
    const int R = o_.window_radius;
    if (x < R || y < R || x >= W_ - R || y >= H_ - R || masked(x, y)) return false;
    const float* c = ref_pixels_ + static_cast<size_t>(y) * ref_stride_ + x;
    const float centre = *c;
    const float inv2sc = 1.0f / (2.0f * o_.sigma_color * o_.sigma_color);
    const int n = static_cast<int>(offsets_.size());
    float vals[kMaxSamples];
    float sw = 0, swr = 0;
    for (int k = 0; k < n; ++k) {
      const float v = c[offsets_[k].second * static_cast<ptrdiff_t>(ref_stride_) + offsets_[k].first];
      const float dv = v - centre;
      const float w = spatial_[k] * std::exp(-dv * dv * inv2sc);
      vals[k] = v;
      rw->weight[k] = w;
      sw += w;
      swr += w * v;
    }
    const float inv_sw = 1.0f / sw, mean = swr * inv_sw;
    float var = 0;
    for (int k = 0; k < n; ++k) {
      rw->weight[k] *= inv_sw;
      const float dv = vals[k] - mean;
      rw->centred[k] = rw->weight[k] * dv;
      var += rw->weight[k] * dv * dv;
    }
    rw->var = var;
    rw->mean = mean;
    return var > min_var_;  // a flat window cannot be matched
  }

  Verdict windowVerdict(int x, int y, bool has_depth, RefWindow* rw) const {
    const int R = o_.window_radius;
    if (masked(x, y)) return kOutside;
    if (x < R || y < R || x >= W_ - R || y >= H_ - R) return kBorder;
    if (prepare(x, y, rw)) return has_depth ? kMatched : kUnmatched;
    if (rw->mean < kDarkLevels * p_.ref_level) return kDark;
    return rw->var > kMinWindowVariance ? kNoisy : kFlat;
  }

  // 1 - weighted NCC against one source through the homography H = A + b m^T; kInvalidCost when
  // the window leaves the source image or falls behind it.
  float photometric(const SourceGeometry& g, const RefWindow& rw, int x, int y, const Eigen::Vector3f& m) const {
    Eigen::Matrix3f H = g.A + g.b * m.transpose();
    const Eigen::Vector3f h0 = H.col(0), h1 = H.col(1);
    const Eigen::Vector3f hp = H * Eigen::Vector3f(float(x), float(y), 1.0f);
    const float R = static_cast<float>(o_.window_radius);
    for (int cy = -1; cy <= 1; cy += 2)
      for (int cx = -1; cx <= 1; cx += 2) {
        const Eigen::Vector3f v = hp + (cx * R) * h0 + (cy * R) * h1;
        if (v.z() <= 1e-6f) return kInvalidCost;
        const float u = v.x() / v.z(), w = v.y() / v.z();
        if (!(u >= 0.0f && w >= 0.0f && u < g.width - 1.001f && w < g.height - 1.001f)) return kInvalidCost;
      }
    const int n = static_cast<int>(offsets_.size());
    const int per_row = steps_per_row_;
    const float step = static_cast<float>(o_.window_step);
    float s1 = 0, s2 = 0, sc = 0;
    int k = 0;
    for (int row = 0; k < n; ++row) {
      Eigen::Vector3f v = hp - R * h0 + (-R + row * step) * h1;
      const Eigen::Vector3f dv = step * h0;
      for (int col = 0; col < per_row; ++col, ++k, v += dv) {
        const float iz = 1.0f / v.z();
        const float u = v.x() * iz, w = v.y() * iz;
        const int iu = static_cast<int>(u), iw = static_cast<int>(w);
        const float fu = u - iu, fw = w - iw;
        const float* p = g.pixels + static_cast<size_t>(iw) * g.stride + iu;
        const float top = p[0] + fu * (p[1] - p[0]);
        const float bot = p[g.stride] + fu * (p[g.stride + 1] - p[g.stride]);
        const float s = top + fw * (bot - top);
        s1 += rw.weight[k] * s;
        s2 += rw.weight[k] * s * s;
        sc += rw.centred[k] * s;
      }
    }
    const float var_s = s2 - s1 * s1;
    if (var_s < 1e-6f) return 1.0f;
    const float ncc = sc / std::sqrt(rw.var * var_s);
    return 1.0f - std::clamp(ncc, -1.0f, 1.0f);
  }

  // Forward-backward reprojection error (pixels) of the point through the source's depth map.
  float reprojection(const SourceGeometry& g, const Eigen::Vector3f& X, int x, int y) const {
    const Eigen::Vector3f Xs = g.R_rel * X + g.t_rel;
    if (Xs.z() <= 0) return o_.geom_max_error;
    const Eigen::Vector3f q = g.K * Xs;
    const float u = q.x() / q.z(), v = q.y() / q.z();
    const int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
    if (iu < 0 || iv < 0 || iu >= g.depth->width || iv >= g.depth->height) return o_.geom_max_error;
    const float d = g.depth->at(iu, iv);
    if (d <= 0) return o_.geom_max_error;
    const Eigen::Vector3f Xb = g.R_rel.transpose() * (d * (g.K_inv * Eigen::Vector3f(u, v, 1.0f)) - g.t_rel);
    if (Xb.z() <= 0) return o_.geom_max_error;
    const Eigen::Vector3f pb = K_ * Xb;
    const float ex = pb.x() / pb.z() - x, ey = pb.y() / pb.z() - y;
    return std::min(o_.geom_max_error, std::sqrt(ex * ex + ey * ey));
  }

  float evaluate(int x, int y, const RefWindow& rw, const Hypothesis& h) const {
    const Eigen::Vector3f r = ray(x, y);
    const Eigen::Vector3f X = h.depth * r;
    const float dp = h.normal.dot(X);
    if (!(dp < -1e-9f)) return kInvalidCost;  // the plane must face the camera
    const Eigen::Vector3f m = (K_inv_.transpose() * h.normal) / dp;
    float costs[kMaxSources];
    int n = 0;
    for (const auto& g : src_) {
      float c = photometric(g, rw, x, y, m);
      if (c < kInvalidCost && g.depth) c += o_.geom_weight * reprojection(g, X, x, y);
      costs[n++] = c;
    }
    // The mean of the best k costs: a source that is occluded here does not spoil the match.
    const int k = std::min(o_.top_k, n);
    std::partial_sort(costs, costs + k, costs + n);
    float sum = 0;
    for (int i = 0; i < k; ++i) sum += costs[i];
    return sum / k;
  }

  void update(int x, int y, int iteration, RefWindow* rw) {
    if (!prepare(x, y, rw)) return;
    const size_t i = static_cast<size_t>(y) * W_ + x;
    Hypothesis best = hyp_[i];
    float best_cost = cost_[i];
    Hypothesis tried[8];
    int ntried = 0;
    static const int kNeighbours[8][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-5, 0}, {5, 0}, {0, -5}, {0, 5}};
    const Eigen::Vector3f r = ray(x, y);
    const int neighbours = p_.geometric ? o_.geometric_neighbours : 8;
    for (int k = 0; k < neighbours; ++k) {
      const auto& nb = kNeighbours[k];
      const int nx = x + nb[0], ny = y + nb[1];
      if (nx < 0 || ny < 0 || nx >= W_ || ny >= H_) continue;
      const Hypothesis& h = hyp_[static_cast<size_t>(ny) * W_ + nx];
      if (h == hyp_[i] || h.normal.dot(r) >= 0) continue;
      bool dup = false;
      for (int t = 0; t < ntried && !dup; ++t) dup = tried[t] == h;
      if (dup) continue;
      tried[ntried++] = h;
      const float c = evaluate(x, y, *rw, h);
      if (c < best_cost) { best_cost = c; best = h; }
    }
    // Refinement: a random hypothesis and perturbations of the best one, narrower each iteration.
    Rng rng(o_.seed, static_cast<uint64_t>(iteration), i);
    const float scale = std::pow(0.5f, static_cast<float>(iteration));
    const float inv_range = inv_max_ - inv_min_;
    auto perturbDepth = [&](float d) {
      const float inv = std::clamp(1.0f / d + rng.symmetric() * 0.1f * scale * inv_range, inv_min_, inv_max_);
      return 1.0f / inv;
    };
    auto perturbNormal = [&](const Eigen::Vector3f& n) {
      Eigen::Vector3f q = n + 0.35f * scale * Eigen::Vector3f(rng.symmetric(), rng.symmetric(), rng.symmetric());
      return facing(q.normalized(), r);
    };
    Hypothesis cand[4];
    cand[0].depth = randomDepth(rng);
    cand[0].normal = randomNormal(rng, r);
    cand[1].depth = perturbDepth(best.depth);
    cand[1].normal = perturbNormal(best.normal);
    cand[2].depth = best.depth;
    cand[2].normal = perturbNormal(best.normal);
    cand[3].depth = perturbDepth(best.depth);
    cand[3].normal = best.normal;
    for (const auto& h : cand) {
      const float c = evaluate(x, y, *rw, h);
      if (c < best_cost) { best_cost = c; best = h; }
    }
    hyp_[i] = best;
    cost_[i] = best_cost;
  }

  const PatchMatchProblem& p_;
  const PatchMatchOptions& o_;
  int W_ = 0, H_ = 0;
  Eigen::Matrix3f K_, K_inv_;
  std::vector<std::pair<int, int>> offsets_;
  std::vector<float> spatial_;
  int steps_per_row_ = 0;
  std::vector<SourceGeometry> src_;
  float inv_min_ = 0, inv_max_ = 0;
  const float* ref_pixels_ = nullptr;
  size_t ref_stride_ = 0;
  float min_var_ = kMinWindowVariance;
  const uint8_t* mask_ = nullptr;
  std::vector<Hypothesis> hyp_;
  std::vector<float> cost_;
};

}  // namespace

namespace {

// Empties the pixels whose cost stayed above the threshold.
void dropUnreliable(PatchMatchResult& r, float threshold) {
  for (size_t i = 0; i < r.cost.size(); ++i)
    if (!(r.cost[i] <= threshold)) {
      r.depth.depth[i] = 0;
      for (int k = 0; k < 3; ++k) r.normal.normal[3 * i + k] = 0;
    }
}

DenseView halfView(const DenseView& v, int w, int h) {
  DenseView c = v;
  const double sx = static_cast<double>(w) / v.width, sy = static_cast<double>(h) / v.height;
  c.width = w;
  c.height = h;
  c.K(0, 0) *= sx;
  c.K(1, 1) *= sy;
  c.K(0, 2) = (v.K(0, 2) + 0.5) * sx - 0.5;
  c.K(1, 2) = (v.K(1, 2) + 0.5) * sy - 0.5;
  return c;
}

cv::Mat halfImage(const cv::Mat& m) {
  cv::Mat out;
  cv::resize(m, out, cv::Size((m.cols + 1) / 2, (m.rows + 1) / 2), 0, 0, cv::INTER_AREA);
  return out;
}

}  // namespace

float patchMatchSmoothing(const PatchMatchOptions& options) { return 0.35f * static_cast<float>(options.window_step); }

PatchMatchResult runPatchMatch(const PatchMatchProblem& problem, const PatchMatchOptions& options, const Progress& progress) {
  options.check();
  if (!(problem.depth_min > 0 && problem.depth_max > problem.depth_min))
    throw Error("view " + problem.ref->name, "empty depth range");
  const float threshold = options.max_cost + (problem.geometric ? options.geom_weight : 0.0f);
  const bool coarse = options.coarse_to_fine && !problem.init_depth && !problem.geometric &&
                      std::min(problem.ref->width, problem.ref->height) >= 2 * options.coarse_min_size;
  if (!coarse) {
    PatchMatchSolver solver(problem, options);
    PatchMatchResult r = solver.solve(progress);
    dropUnreliable(r, threshold);
    if (problem.want_verdicts) solver.judge(&r);
    return r;
  }
  // Coarse to fine: all rounds at half resolution (a quarter of the work), then one round at full
  // resolution starting from the upsampled coarse maps.
  const cv::Mat ref_half = halfImage(*problem.ref_grey);
  const DenseView ref_view = halfView(*problem.ref, ref_half.cols, ref_half.rows);
  std::vector<cv::Mat> src_half;
  std::vector<DenseView> src_views;
  for (const auto& s : problem.sources) src_half.push_back(halfImage(*s.grey));
  for (size_t k = 0; k < problem.sources.size(); ++k)
    src_views.push_back(halfView(*problem.sources[k].view, src_half[k].cols, src_half[k].rows));
  PatchMatchProblem half = problem;
  cv::Mat mask_half;  // a coarse pixel is looked at where any of its fine pixels is
  if (problem.mask) {
    cv::resize(*problem.mask, mask_half, ref_half.size(), 0, 0, cv::INTER_AREA);
    mask_half = mask_half > 0;
    half.mask = &mask_half;
  }
  half.ref = &ref_view;
  half.ref_grey = &ref_half;
  half.ref_noise = 0.5f * problem.ref_noise;  // the mean of 2 x 2 pixels
  for (size_t k = 0; k < half.sources.size(); ++k) half.sources[k] = {&src_views[k], &src_half[k], nullptr};
  PatchMatchResult low;
  {
    PatchMatchSolver solver(half, options);
    low = solver.solve(progress.sub(0.0, 0.45));
  }
  const int W = problem.ref->width, H = problem.ref->height;
  DepthMap init_d;
  NormalMap init_n;
  init_d.width = init_n.width = W;
  init_d.height = init_n.height = H;
  init_d.depth.assign(static_cast<size_t>(W) * H, 0.0f);
  init_n.normal.assign(3 * static_cast<size_t>(W) * H, 0.0f);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const int cx = std::min(low.depth.width - 1, x / 2), cy = std::min(low.depth.height - 1, y / 2);
      const size_t c = static_cast<size_t>(cy) * low.depth.width + cx, f = static_cast<size_t>(y) * W + x;
      if (!(low.cost[c] <= 1.0f)) continue;  // hopeless at the coarse level: start from random
      init_d.depth[f] = low.depth.depth[c];
      for (int k = 0; k < 3; ++k) init_n.normal[3 * f + k] = low.normal.normal[3 * c + k];
    }
  PatchMatchProblem fine = problem;
  fine.init_depth = &init_d;
  fine.init_normal = &init_n;
  PatchMatchOptions fo = options;
  fo.iterations = options.fine_iterations;
  PatchMatchSolver solver(fine, fo);
  PatchMatchResult r = solver.solve(progress.sub(0.45, 1.0));
  dropUnreliable(r, threshold);
  if (problem.want_verdicts) solver.judge(&r);
  return r;
}

void PatchMatchOptions::check() const {
  requireBetween("dense.window_radius", window_radius, 1, 32);
  requireAtLeast("dense.window_step", window_step, 1);
  requireAtLeast("dense.iterations", iterations, 1);
  requirePositive("dense.sigma_color", sigma_color);
  requirePositive("dense.sigma_spatial", sigma_spatial);
  requireAtLeast("dense.top_k", top_k, 1);
  requireBetween("dense.max_cost", max_cost, 1e-6, 2);
  requireAtLeast("dense.geom_weight", geom_weight, 0);
  requirePositive("dense.geom_max_error", geom_max_error);
  requireAtLeast("dense.fine_iterations", fine_iterations, 0);
  requireAtLeast("dense.coarse_min_size", coarse_min_size, 16);
  requireThat(geometric_neighbours == 4 || geometric_neighbours == 8, "dense.geometric_neighbours", "4 or 8", geometric_neighbours);
}

}  // namespace parallax
