#include "mvs/pmvs_patch.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>

#include "base/error.h"

namespace parallax {

namespace {

constexpr int kMaxWindow = 11;
// As in PatchMatch: reference windows flatter than this are noise, not texture.
constexpr float kMinVariance = 1e-4f;

float ncc(const float* a, const float* b, int n) {
  float sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  for (int i = 0; i < n; ++i) {
    sa += a[i], sb += b[i];
    saa += a[i] * a[i], sbb += b[i] * b[i], sab += a[i] * b[i];
  }
  const float inv = 1.0f / n;
  const float va = saa * inv - sa * sa * inv * inv, vb = sbb * inv - sb * sb * inv * inv;
  if (va < kMinVariance || vb < kMinVariance * 0.25f) return -2.0f;
  return (sab * inv - sa * sb * inv * inv) / std::sqrt(va * vb);
}

}  // namespace

PatchPhotometry::PatchPhotometry(const std::vector<DenseView>& views, const std::vector<cv::Mat>& greys, int window)
    : views_(views), greys_(greys), window_(window) {
  if (window < 3 || window > kMaxWindow || window % 2 == 0) throw Error("pmvs", "the patch window must be odd, 3 to 11 pixels");
  if (greys.size() != views.size()) throw Error("pmvs", "one matching image per view is needed");
  for (size_t i = 0; i < views.size(); ++i) {
    if (greys[i].type() != CV_32F || greys[i].cols != views[i].width || greys[i].rows != views[i].height)
      throw Error("view " + views[i].name, "matching image does not match the view's size");
    Eigen::Matrix<double, 3, 4> Rt;
    Rt << views[i].R, views[i].t;
    P_.push_back(views[i].K * Rt);
  }
}

double PatchPhotometry::footprint(const Eigen::Vector3d& c, int j) const {
  const DenseView& v = views_[j];
  return (v.R * c + v.t).z() / v.K(0, 0);
}

void PatchPhotometry::axes(const Eigen::Vector3d& c, const Eigen::Vector3d& n, int ref, Eigen::Vector3d* px, Eigen::Vector3d* py) const {
  // The reference camera's x axis laid onto the patch plane, so the grid lines up with its pixels.
  const Eigen::Vector3d cam_x = views_[ref].R.row(0).transpose();
  Eigen::Vector3d x = cam_x - n * n.dot(cam_x);
  if (x.norm() < 1e-9) x = n.unitOrthogonal();
  x.normalize();
  const Eigen::Vector3d y = n.cross(x);
  // One reference pixel per step, measured across the ray (a tilted patch still spans the window).
  const double s = footprint(c, ref);
  *px = x * s;
  *py = y * s;
}

bool PatchPhotometry::sample(const Eigen::Vector3d& c, const Eigen::Vector3d& px, const Eigen::Vector3d& py, int j, float* out) const {
  // The grid's projections are h0 + dx hx + dy hy in homogeneous pixels: one division per sample.
  const Eigen::Matrix<double, 3, 4>& P = P_[j];
  const Eigen::Vector3f h0 = (P.leftCols<3>() * c + P.col(3)).cast<float>();
  const Eigen::Vector3f hx = (P.leftCols<3>() * px).cast<float>(), hy = (P.leftCols<3>() * py).cast<float>();
  const cv::Mat& img = greys_[j];
  const float* data = img.ptr<float>(0);
  const size_t stride = img.step1();
  const float xmax = static_cast<float>(img.cols - 1), ymax = static_cast<float>(img.rows - 1);
  const int r = window_ / 2;
  int k = 0;
  for (int dy = -r; dy <= r; ++dy) {
    float hxr = h0.x() + dy * hy.x() - r * hx.x(), hyr = h0.y() + dy * hy.y() - r * hx.y(), hzr = h0.z() + dy * hy.z() - r * hx.z();
    for (int dx = -r; dx <= r; ++dx, hxr += hx.x(), hyr += hx.y(), hzr += hx.z()) {
      if (hzr <= 0) return false;
      const float iz = 1.0f / hzr, x = hxr * iz, y = hyr * iz;
      if (!(x >= 0 && y >= 0 && x < xmax && y < ymax)) return false;
      const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
      const float fx = x - x0, fy = y - y0;
      const float* r0 = data + y0 * stride + x0;
      const float* r1 = r0 + stride;
      out[k++] = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
    }
  }
  return true;
}

float PatchPhotometry::correlation(const Eigen::Vector3d& c, const Eigen::Vector3d& n, int ref, int j) const {
  Eigen::Vector3d px, py;
  axes(c, n, ref, &px, &py);
  std::array<float, kMaxWindow * kMaxWindow> a{}, b{};
  if (!sample(c, px, py, ref, a.data()) || !sample(c, px, py, j, b.data())) return -2.0f;
  return ncc(a.data(), b.data(), window_ * window_);
}

std::vector<float> PatchPhotometry::correlations(const Eigen::Vector3d& c, const Eigen::Vector3d& n, int ref,
                                                 const std::vector<int>& images) const {
  std::vector<float> out(images.size(), -2.0f);
  Eigen::Vector3d px, py;
  axes(c, n, ref, &px, &py);
  std::array<float, kMaxWindow * kMaxWindow> a{}, b{};
  if (!sample(c, px, py, ref, a.data())) return out;
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i] == ref) { out[i] = 1.0f; continue; }
    if (sample(c, px, py, images[i], b.data())) out[i] = ncc(a.data(), b.data(), window_ * window_);
  }
  return out;
}

bool PatchPhotometry::facesAndInside(const Eigen::Vector3d& c, const Eigen::Vector3d& n, int j, double cos_max_angle) const {
  const DenseView& v = views_[j];
  const Eigen::Vector3d to_cam = (v.center() - c).normalized();
  if (n.dot(to_cam) < cos_max_angle) return false;
  Eigen::Vector2d x;
  double d;
  if (!v.project(c, &x, &d)) return false;
  const double m = window_ / 2 + 2;
  return x.x() >= m && x.y() >= m && x.x() < v.width - m && x.y() < v.height - m;
}

float optimisePatch(const PatchPhotometry& photo, Patch& p, const std::vector<int>& images, int max_evaluations) {
  std::vector<int> others;
  for (int j : images)
    if (j != p.ref) others.push_back(j);
  if (others.empty()) return -1.0f;
  const DenseView& ref = photo.views()[p.ref];
  const Eigen::Vector3d C = ref.center();
  const Eigen::Vector3d ray = (p.centre - C).normalized();
  const double d0 = (p.centre - C).norm();
  const Eigen::Vector3d n0 = p.normal;
  const Eigen::Vector3d u = n0.unitOrthogonal(), w = n0.cross(u);
  const double step = 2.0 * photo.footprint(p.centre, p.ref);
  // x = (depth offset in steps, tilt along u, tilt along w)
  auto unpack = [&](const Eigen::Vector3d& x, Eigen::Vector3d* c, Eigen::Vector3d* n) {
    *c = C + (d0 + x[0] * step) * ray;
    *n = (n0 + x[1] * u + x[2] * w).normalized();
  };
  auto cost = [&](const Eigen::Vector3d& x) {
    Eigen::Vector3d c, n;
    unpack(x, &c, &n);
    // The patch must face its reference camera (within 80 degrees) and stay near where it started.
    if (n.dot(-ray) < 0.17 || std::abs(x[0]) > 8.0) return 3.0;
    double sum = 0;
    for (float v : photo.correlations(c, n, p.ref, others)) sum += (v < -1.5f ? -1.0f : v);
    return 1.0 - sum / others.size();
  };
  // Nelder-Mead on 4 vertices.
  std::array<Eigen::Vector3d, 4> x;
  std::array<double, 4> f;
  x[0] = Eigen::Vector3d::Zero();
  x[1] = Eigen::Vector3d(1, 0, 0);
  x[2] = Eigen::Vector3d(0, 0.25, 0);
  x[3] = Eigen::Vector3d(0, 0, 0.25);
  for (int i = 0; i < 4; ++i) f[i] = cost(x[i]);
  int evals = 4;
  while (evals < max_evaluations) {
    std::array<int, 4> o{0, 1, 2, 3};
    std::sort(o.begin(), o.end(), [&](int a, int b) { return f[a] < f[b]; });
    if (f[o[3]] - f[o[0]] < 1e-4) break;
    const Eigen::Vector3d centroid = (x[o[0]] + x[o[1]] + x[o[2]]) / 3.0;
    const Eigen::Vector3d xr = centroid + (centroid - x[o[3]]);
    const double fr = cost(xr);
    ++evals;
    if (fr < f[o[0]]) {
      const Eigen::Vector3d xe = centroid + 2.0 * (centroid - x[o[3]]);
      const double fe = cost(xe);
      ++evals;
      if (fe < fr) x[o[3]] = xe, f[o[3]] = fe;
      else x[o[3]] = xr, f[o[3]] = fr;
    } else if (fr < f[o[2]]) {
      x[o[3]] = xr, f[o[3]] = fr;
    } else {
      const Eigen::Vector3d xc = centroid + 0.5 * (x[o[3]] - centroid);
      const double fc = cost(xc);
      ++evals;
      if (fc < f[o[3]]) {
        x[o[3]] = xc, f[o[3]] = fc;
      } else {
        for (int i = 1; i < 4; ++i) {
          x[o[i]] = x[o[0]] + 0.5 * (x[o[i]] - x[o[0]]);
          f[o[i]] = cost(x[o[i]]);
        }
        evals += 3;
      }
    }
  }
  const int best = static_cast<int>(std::min_element(f.begin(), f.end()) - f.begin());
  unpack(x[best], &p.centre, &p.normal);
  return static_cast<float>(1.0 - f[best]);
}

}  // namespace parallax
