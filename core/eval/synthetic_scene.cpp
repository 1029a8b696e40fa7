#include "eval/synthetic_scene.h"

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/option_check.h"
#include "base/thread_pool.h"
#include "io/image_codec.h"
#include "io/model_io.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {

// Lattice value noise: hashed integer lattice, smooth trilinear interpolation.
double hash3(int x, int y, int z, unsigned seed) {
  uint32_t h = static_cast<uint32_t>(x) * 73856093u ^ static_cast<uint32_t>(y) * 19349663u ^
               static_cast<uint32_t>(z) * 83492791u ^ seed * 2654435761u;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return (h & 0xffffff) / static_cast<double>(0xffffff);
}

double valueNoise(const Eigen::Vector3d& p, unsigned seed) {
  const int xi = static_cast<int>(std::floor(p.x())), yi = static_cast<int>(std::floor(p.y())),
            zi = static_cast<int>(std::floor(p.z()));
  const double fx = p.x() - xi, fy = p.y() - yi, fz = p.z() - zi;
  auto s = [](double t) { return t * t * (3 - 2 * t); };
  const double u = s(fx), v = s(fy), w = s(fz);
  double r = 0;
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx)
        r += (dx ? u : 1 - u) * (dy ? v : 1 - v) * (dz ? w : 1 - w) * hash3(xi + dx, yi + dy, zi + dz, seed);
  return r;
}

double fbm(const Eigen::Vector3d& p, unsigned seed) {
  double sum = 0, amp = 0.5, norm = 0;
  Eigen::Vector3d q = p;
  for (int o = 0; o < 5; ++o) {
    sum += amp * valueNoise(q, seed + o * 31);
    norm += amp;
    amp *= 0.55;
    q *= 2.03;
  }
  return sum / norm;
}

struct Material {
  Eigen::Vector3d base;
  double freq;
  unsigned seed;
};

// A colourful texture defined on 3D position, so every view sees the same surface: high contrast
// with dark spots (SIFT's crisp blobs at several scales), or faint (`contrast` 0.25, rarer spots).
Eigen::Vector3d albedo(const Material& m, const Eigen::Vector3d& p, double contrast) {
  const Eigen::Vector3d q = p * m.freq;
  Eigen::Vector3d c;
  for (int k = 0; k < 3; ++k) {
    const double n = fbm(q + Eigen::Vector3d(17.0 * k, 5.0 * k, 11.0 * k), m.seed + 101 * k);
    c[k] = std::clamp((n - 0.5) * 3.0 * contrast + m.base[k], 0.03, 0.97);
  }
  const double spots = fbm(q * 2.7, m.seed + 999);
  if (spots > (contrast < 1.0 ? 0.74 : 0.68)) c *= 1.0 - 0.75 * contrast;
  return c;
}

struct Hit {
  double t = std::numeric_limits<double>::infinity();
  Eigen::Vector3d n;
  int material = -1;
};

struct Sphere { Eigen::Vector3d c; double r; int mat; };
struct Box { Eigen::Vector3d lo, hi; int mat; };
struct Disc { double z, r; int mat; };

struct Scene {
  std::vector<Sphere> spheres;
  std::vector<Box> boxes;
  Disc ground{0.0, 2.6, 0};
  std::vector<Material> materials;

  Hit intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    Hit h;
    for (const auto& s : spheres) {
      const Eigen::Vector3d oc = o - s.c;
      const double b = oc.dot(d), c = oc.squaredNorm() - s.r * s.r, disc = b * b - c;
      if (disc < 0) continue;
      const double t = -b - std::sqrt(disc);
      if (t > 1e-6 && t < h.t) { h.t = t; h.n = (o + t * d - s.c).normalized(); h.material = s.mat; }
    }
    for (const auto& b : boxes) {
      double t0 = -1e18, t1 = 1e18;
      int axis = -1;
      double sign = 1;
      bool miss = false;
      for (int k = 0; k < 3 && !miss; ++k) {
        if (std::abs(d[k]) < 1e-12) {
          if (o[k] < b.lo[k] || o[k] > b.hi[k]) miss = true;
          continue;
        }
        double ta = (b.lo[k] - o[k]) / d[k], tb = (b.hi[k] - o[k]) / d[k];
        double sg = -1;
        if (ta > tb) { std::swap(ta, tb); sg = 1; }
        if (ta > t0) { t0 = ta; axis = k; sign = sg; }
        t1 = std::min(t1, tb);
        if (t0 > t1) miss = true;
      }
      if (miss || axis < 0 || t0 <= 1e-6 || t0 >= h.t) continue;
      h.t = t0;
      h.n = Eigen::Vector3d::Zero();
      h.n[axis] = sign;
      h.material = b.mat;
    }
    if (std::abs(d.z()) > 1e-12) {
      const double t = (ground.z - o.z()) / d.z();
      if (t > 1e-6 && t < h.t) {
        const Eigen::Vector3d p = o + t * d;
        if (p.head<2>().norm() <= ground.r) { h.t = t; h.n = Eigen::Vector3d(0, 0, 1); h.material = ground.mat; }
      }
    }
    return h;
  }
};

Scene makeScene(unsigned seed) {
  Scene s;
  s.materials = {{{0.55, 0.5, 0.4}, 5.0, seed + 1},   // ground
                 {{0.8, 0.35, 0.3}, 7.0, seed + 2},   // red box
                 {{0.3, 0.6, 0.8}, 8.0, seed + 3},    // blue sphere
                 {{0.5, 0.8, 0.35}, 9.0, seed + 4},   // green box
                 {{0.85, 0.75, 0.3}, 10.0, seed + 5}}; // yellow sphere
  s.boxes = {{{-0.9, -0.5, 0.0}, {-0.1, 0.3, 0.7}, 1}, {{0.3, 0.4, 0.0}, {0.9, 1.0, 0.45}, 3}};
  s.spheres = {{{0.45, -0.45, 0.45}, 0.45, 2}, {{-0.4, 0.85, 0.3}, 0.3, 4}};
  return s;
}

// What stands around the objects on a cluttered desk: boxes and a ball beyond the camera ring,
// seen behind the objects from the far side (textured like them, so they are matched too).
void addClutter(Scene& s, double ring_scale) {
  const double r = 4.0 * ring_scale;
  s.boxes.push_back({{r, -0.6, -0.3}, {r + 0.8, 0.6, 1.4}, 1});
  s.boxes.push_back({{-r - 1.0, 0.8, -0.3}, {-r, 2.0, 0.9}, 3});
  s.spheres.push_back({{0.4, -r - 0.5, 0.6}, 0.6, 2});
}

Eigen::Vector3d shade(const Scene& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, SampleScene kind) {
  const bool sparse = kind == SampleScene::SparseTexture;
  const Hit h = s.intersect(o, d);
  if (h.material < 0) {
    if (sparse) return Eigen::Vector3d::Zero();  // a black background
    // Plain sky gradient: no texture, so no features off the objects.
    const double a = std::clamp(0.5 + 0.5 * d.z(), 0.0, 1.0);
    return Eigen::Vector3d(0.75, 0.82, 0.92) * (0.8 + 0.2 * a);
  }
  if (sparse && h.material == s.ground.mat) return Eigen::Vector3d::Zero();  // a black cloth under the objects
  const Eigen::Vector3d p = o + h.t * d;
  const Eigen::Vector3d light = Eigen::Vector3d(0.4, -0.3, 0.85).normalized();
  // Lambertian with a fixed light: the same surface point has the same colour in every view.
  const double diffuse = std::max(0.0, h.n.dot(light));
  const bool shadowed = s.intersect(p + 1e-4 * h.n, light).material >= 0;
  const double lit = 0.35 + 0.65 * diffuse * (shadowed ? 0.35 : 1.0);
  return albedo(s.materials[h.material], p, sparse ? 0.25 : 1.0) * lit;
}

}  // namespace

double sampleFocal(const SampleOptions& o) {
  return o.fov_deg > 0 ? 0.5 * o.width / std::tan(0.5 * o.fov_deg * M_PI / 180.0) : o.focal;
}

double sampleRingScale(const SampleOptions& o) { return sampleFocal(o) / o.focal; }

int writeSyntheticSample(const fs::path& dir, const SampleOptions& options, const Progress& progress) {
  options.check();
  if (options.views < 3) throw Error("sample", "needs at least 3 views");
  if (!(options.fov_deg == 0 || (options.fov_deg >= 1 && options.fov_deg <= 120)))
    throw Error("sample", "the field of view must be 1 to 120 degrees");
  if (!(options.exposure >= 0.05 && options.exposure <= 1.0)) throw Error("sample", "the exposure must be 0.05 to 1");
  // A narrower lens: the ring moves back (radius and height over the target) by the focal length's
  // factor, so the objects keep their size in the frame.
  SampleOptions opt = options;
  const double scale = sampleRingScale(options);
  opt.focal = sampleFocal(options);
  opt.radius = options.radius * scale;
  const fs::path img_dir = dir / "images", gt_dir = dir / "gt";
  ensureWritableDir(img_dir);
  ensureWritableDir(gt_dir);
  Scene scene = makeScene(opt.seed);
  const size_t true_boxes = scene.boxes.size(), true_spheres = scene.spheres.size();
  if (opt.clutter) addClutter(scene, sampleRingScale(opt));
  const Eigen::Vector3d target(0, 0.1, 0.3);
  struct View { Eigen::Matrix3d R; Eigen::Vector3d t, C; std::string name; };
  std::vector<View> views(opt.views);
  // Up to 100 views, one ring; more views go on three rings (low and far, the given ring, high and
  // near), as a user walking round a statue several times would take them, named ring by ring.
  const int rings = opt.views > 100 ? 3 : 1;
  for (int v = 0; v < opt.views; ++v) {
    const int ring = rings == 1 ? 0 : v * rings / opt.views;
    const int first = (ring * opt.views + rings - 1) / rings, count = ((ring + 1) * opt.views + rings - 1) / rings - first;
    const double a = 2 * M_PI * (v - first) / count + 0.7 * ring;
    const double radius = rings == 1 ? opt.radius : opt.radius * (1.12 - 0.12 * ring);
    const double lift = rings == 1 ? 0.0 : 0.8 * (ring - 1);
    // Alternate heights a little so the ring is not planar (better conditioned SfM).
    const double z = target.z() + (opt.height_z - target.z() + lift + 0.25 * std::sin(3 * a)) * scale;
    const Eigen::Vector3d C(radius * std::cos(a), radius * std::sin(a), z);
    const Eigen::Vector3d zc = (target - C).normalized();
    const Eigen::Vector3d xc = zc.cross(Eigen::Vector3d(0, 0, 1)).normalized();
    const Eigen::Vector3d yc = zc.cross(xc);
    Eigen::Matrix3d R;  // world-to-camera: rows are camera axes
    R.row(0) = xc;
    R.row(1) = yc;
    R.row(2) = zc;
    char name[32];
    std::snprintf(name, sizeof(name), opt.views > 1000 ? "view_%04d.png" : "view_%03d.png", v);
    views[v] = {R, -R * C, C, name};
  }
  const double cx = opt.width / 2.0 - 0.5, cy = opt.height / 2.0 - 0.5;
  const int ss = std::max(1, opt.supersample);
  ThreadPool::global().parallelFor(views.size(), [&](size_t v) {
    progress.check();
    const View& view = views[v];
    cv::Mat img(opt.height, opt.width, CV_8UC3);
    for (int y = 0; y < opt.height; ++y)
      for (int x = 0; x < opt.width; ++x) {
        Eigen::Vector3d acc = Eigen::Vector3d::Zero();
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) {
            const double u = x - 0.5 + (sx + 0.5) / ss, w = y - 0.5 + (sy + 0.5) / ss;
            const Eigen::Vector3d dc((u - cx) / opt.focal, (w - cy) / opt.focal, 1.0);
            acc += shade(scene, view.C, (view.R.transpose() * dc).normalized(), opt.scene);
          }
        acc *= opt.exposure / (ss * ss);
        img.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(std::clamp(acc.z() * 255, 0.0, 255.0)),
                                            static_cast<uchar>(std::clamp(acc.y() * 255, 0.0, 255.0)),
                                            static_cast<uchar>(std::clamp(acc.x() * 255, 0.0, 255.0)));
      }
    const fs::path out = img_dir / view.name;
    const fs::path tmp = img_dir / ("." + view.name + ".tmp.png");
    writeImage(tmp, img);
    commitAtomic(tmp, out);
    progress.report(static_cast<double>(v + 1) / views.size(), "rendered " + view.name);
  });
  // Ground truth as a COLMAP text model, written by the same code as every model.
  Reconstruction truth;
  Camera cam;
  cam.camera_id = 1;
  cam.model = CameraModel::Pinhole;
  cam.width = opt.width;
  cam.height = opt.height;
  cam.params = {opt.focal, opt.focal, cx, cy};
  truth.cameras[1] = cam;
  for (int v = 0; v < opt.views; ++v) {
    Image img;
    img.image_id = v + 1;
    img.camera_id = 1;
    img.name = views[v].name;
    img.q = Eigen::Quaterniond(views[v].R);
    img.t = views[v].t;
    img.registered = true;
    truth.images[img.image_id] = img;
  }
  writeColmapText(truth, gt_dir);
  nlohmann::json j;
  j["views"] = opt.views;
  j["width"] = opt.width;
  j["height"] = opt.height;
  j["focal"] = opt.focal;
  j["fov_deg"] = 2.0 * std::atan(0.5 * opt.width / opt.focal) * 180.0 / M_PI;
  j["exposure"] = opt.exposure;
  j["scene"] = opt.scene == SampleScene::SparseTexture ? "sparse-texture" : "objects";
  j["ground_disc_radius"] = scene.ground.r;
  // The objects, then (with clutter) what stands around them.
  for (size_t k = 0; k < scene.boxes.size(); ++k) {
    const auto& b = scene.boxes[k];
    j[k < true_boxes ? "boxes" : "clutter_boxes"].push_back({{"min", {b.lo.x(), b.lo.y(), b.lo.z()}}, {"max", {b.hi.x(), b.hi.y(), b.hi.z()}}});
  }
  for (size_t k = 0; k < scene.spheres.size(); ++k) {
    const auto& s = scene.spheres[k];
    j[k < true_spheres ? "spheres" : "clutter_spheres"].push_back({{"centre", {s.c.x(), s.c.y(), s.c.z()}}, {"radius", s.r}});
  }
  j["bounding_box"] = {{"min", {-2.6, -2.6, 0.0}}, {"max", {2.6, 2.6, 0.9}}};
  writeTextAtomic(gt_dir / "scene.json", j.dump(2));
  return opt.views;
}

double sampleSurfaceDistance(const Eigen::Vector3d& p, unsigned seed) {
  const Scene scene = makeScene(seed);
  double best = std::numeric_limits<double>::infinity();
  for (const auto& s : scene.spheres) best = std::min(best, std::abs((p - s.c).norm() - s.r));
  for (const auto& b : scene.boxes) {
    const Eigen::Vector3d q = (b.lo - p).cwiseMax(p - b.hi).cwiseMax(0.0);
    if (q.squaredNorm() > 0) best = std::min(best, q.norm());
    else best = std::min(best, (p - b.lo).cwiseMin(b.hi - p).minCoeff());
  }
  const double radial = p.head<2>().norm();
  const double dz = p.z() - scene.ground.z;
  best = std::min(best, radial <= scene.ground.r ? std::abs(dz) : std::hypot(radial - scene.ground.r, dz));
  return best;
}

std::vector<Eigen::Vector3d> sampleSurfacePoints(const Reconstruction& views, int step, unsigned seed) {
  const Scene scene = makeScene(seed);
  std::vector<Eigen::Vector3d> out;
  for (const auto& [id, img] : views.images) {
    if (!img.registered) continue;
    const Camera& cam = views.cameras.at(img.camera_id);
    const Eigen::Matrix3d Rt = img.R().transpose();
    const Eigen::Vector3d C = img.center();
    for (int y = step / 2; y < cam.height; y += step)
      for (int x = step / 2; x < cam.width; x += step) {
        const Eigen::Vector2d n = cam.unproject(Eigen::Vector2d(x, y));
        const Eigen::Vector3d d = (Rt * Eigen::Vector3d(n.x(), n.y(), 1.0)).normalized();
        const Hit h = scene.intersect(C, d);
        if (h.material >= 0) out.push_back(C + h.t * d);
      }
  }
  return out;
}

void SampleOptions::check() const {
  requireAtLeast("sample.views", views, 2);
  requireAtLeast("sample.width", width, 16);
  requireAtLeast("sample.height", height, 16);
  requirePositive("sample.focal", focal);
  requirePositive("sample.radius", radius);
  requireAtLeast("sample.supersample", supersample, 1);
  requireBetween("sample.fov", fov_deg, 0, 170);
  requireBetween("sample.exposure", exposure, 0.01, 1);
}

}  // namespace parallax
