#include "io/model_io.h"

#include <charconv>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {
constexpr double kColmapShift = kColmapPixelShift;

// A number as iostream writes it at this precision ("%.*g"), without the locale and printf per
// number: the sparse model's text files (2D points, tracks) took 45 ms of the temple's sfm.
struct G {
  double v;
  int precision;
};
std::ostream& operator<<(std::ostream& os, G g) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, g.v, std::chars_format::general, g.precision);
  return os.write(buf, r.ptr - buf);
}
struct I {
  int64_t v;
};
std::ostream& operator<<(std::ostream& os, I i) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, i.v);
  return os.write(buf, r.ptr - buf);
}

std::vector<double> paramsForColmap(Camera c) {
  c.shiftPrincipalPoint(kColmapShift);
  return c.params;
}
}  // namespace

void writeColmapText(const Reconstruction& rec, const fs::path& dir) {
  ensureWritableDir(dir);
  writeFileAtomic(dir / "cameras.txt", [&](std::ostream& os) {
    os << "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
    os << "# Number of cameras: " << rec.cameras.size() << "\n" << std::setprecision(17);
    for (const auto& [id, c] : rec.cameras) {
      os << id << " " << cameraModelName(c.model) << " " << c.width << " " << c.height;
      for (double v : paramsForColmap(c)) os << " " << v;
      os << "\n";
    }
  });
  writeFileAtomic(dir / "images.txt", [&](std::ostream& os) {
    os << "# Image list with two lines of data per image:\n#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
          "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
    os << "# Number of images: " << rec.numRegistered() << "\n" << std::setprecision(17);
    for (const auto& [id, img] : rec.images) {
      if (!img.registered) continue;
      const auto& q = img.q;
      os << id << " " << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << " " << img.t.x() << " "
         << img.t.y() << " " << img.t.z() << " " << img.camera_id << " " << img.name << "\n";
      for (size_t i = 0; i < img.points2d.size(); ++i) {
        if (i) os << ' ';
        os << G{img.points2d[i].x() + kColmapShift, 10} << ' ' << G{img.points2d[i].y() + kColmapShift, 10} << ' '
           << I{img.point3d_ids[i] >= 0 ? img.point3d_ids[i] : -1};
      }
      os << '\n';
    }
  });
  writeFileAtomic(dir / "points3D.txt", [&](std::ostream& os) {
    os << "# 3D point list with one line of data per point:\n"
          "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
    os << "# Number of points: " << rec.points.size() << "\n" << std::setprecision(12);
    std::vector<int64_t> ids;
    for (const auto& [id, p] : rec.points) ids.push_back(id);
    std::sort(ids.begin(), ids.end());
    for (int64_t id : ids) {
      const Point3D& p = rec.points.at(id);
      os << I{id} << ' ' << G{p.xyz.x(), 12} << ' ' << G{p.xyz.y(), 12} << ' ' << G{p.xyz.z(), 12} << ' ' << I{p.color[0]}
         << ' ' << I{p.color[1]} << ' ' << I{p.color[2]} << ' ' << G{p.error, 12};
      for (const auto& el : p.track) os << ' ' << I{el.image_id} << ' ' << I{el.point2d_idx};
      os << "\n";
    }
  });
}

namespace {
std::vector<std::string> dataLines(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string(), "cannot open for reading");
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') continue;
    lines.push_back(line);
  }
  return lines;
}
}  // namespace

Reconstruction readColmapText(const fs::path& dir) {
  Reconstruction rec;
  const fs::path cam_path = dir / "cameras.txt", img_path = dir / "images.txt", pts_path = dir / "points3D.txt";
  int lineno = 0;
  for (const auto& line : dataLines(cam_path)) {
    ++lineno;
    if (line.empty()) continue;
    std::istringstream ss(line);
    Camera c;
    std::string model;
    if (!(ss >> c.camera_id >> model >> c.width >> c.height)) throw Error(cam_path.string(), "malformed camera line " + std::to_string(lineno));
    c.model = cameraModelFromName(model);
    double v;
    while (ss >> v) c.params.push_back(v);
    if (static_cast<int>(c.params.size()) != cameraModelParamCount(c.model)) throw Error(cam_path.string(), "wrong parameter count for camera " + std::to_string(c.camera_id));
    c.shiftPrincipalPoint(-kColmapShift);
    rec.cameras[c.camera_id] = c;
  }
  const auto lines = dataLines(img_path);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    std::istringstream ss(lines[i]);
    Image img;
    double qw, qx, qy, qz;
    if (!(ss >> img.image_id >> qw >> qx >> qy >> qz >> img.t.x() >> img.t.y() >> img.t.z() >> img.camera_id >> img.name))
      throw Error(img_path.string(), "malformed image line: " + lines[i].substr(0, 60));
    img.q = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
    img.registered = true;
    if (i + 1 < lines.size()) {
      std::istringstream ps(lines[++i]);
      double x, y;
      int64_t pid;
      while (ps >> x >> y >> pid) {
        img.points2d.emplace_back(x - kColmapShift, y - kColmapShift);
        img.point3d_ids.push_back(-1);  // re-linked from points3D.txt tracks
      }
    }
    if (!rec.cameras.count(img.camera_id)) throw Error(img_path.string(), "image " + img.name + " names unknown camera " + std::to_string(img.camera_id));
    rec.images[img.image_id] = std::move(img);
  }
  if (fs::exists(pts_path)) {
    for (const auto& line : dataLines(pts_path)) {
      if (line.empty()) continue;
      std::istringstream ss(line);
      int64_t id;
      Eigen::Vector3d X;
      int r, g, b;
      double err;
      if (!(ss >> id >> X.x() >> X.y() >> X.z() >> r >> g >> b >> err)) throw Error(pts_path.string(), "malformed point line");
      std::vector<TrackElement> track;
      int iid, idx;
      while (ss >> iid >> idx) {
        auto it = rec.images.find(iid);
        if (it == rec.images.end() || idx < 0 || idx >= static_cast<int>(it->second.points2d.size())) continue;
        track.push_back({iid, idx});
      }
      const int64_t nid = rec.addPoint(X, track);
      auto& p = rec.points[nid];
      p.color = {static_cast<uint8_t>(r), static_cast<uint8_t>(g), static_cast<uint8_t>(b)};
      p.error = err;
    }
  }
  return rec;
}

void writePointsPly(const Reconstruction& rec, const fs::path& path) {
  writeFileAtomic(path, [&](std::ostream& os) {
    os << "ply\nformat binary_little_endian 1.0\ncomment Parallax sparse cloud\nelement vertex " << rec.points.size()
       << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
          "property uchar blue\nend_header\n";
    for (const auto& [id, p] : rec.points) {
      const float xyz[3] = {static_cast<float>(p.xyz.x()), static_cast<float>(p.xyz.y()), static_cast<float>(p.xyz.z())};
      os.write(reinterpret_cast<const char*>(xyz), sizeof(xyz));
      os.write(reinterpret_cast<const char*>(p.color.data()), 3);
    }
  });
}

void writeBundler(const Reconstruction& rec, const fs::path& bundle_out, const fs::path& list_txt) {
  // Bundler: camera looks down -z, y up; image origin at the centre, y up. Cameras are listed in
  // image-id order; unregistered ones get zero focal length, as Bundler does.
  std::map<int, int> index;
  int k = 0;
  for (const auto& [id, img] : rec.images) index[id] = k++;
  writeFileAtomic(list_txt, [&](std::ostream& os) {
    for (const auto& [id, img] : rec.images) os << img.name << "\n";
  });
  writeFileAtomic(bundle_out, [&](std::ostream& os) {
    os << "# Bundle file v0.3\n" << rec.images.size() << " " << rec.points.size() << "\n" << std::setprecision(12);
    const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();
    for (const auto& [id, img] : rec.images) {
      if (!img.registered) {
        os << "0 0 0\n1 0 0\n0 1 0\n0 0 1\n0 0 0\n";
        continue;
      }
      const Camera c = rec.cameras.at(img.camera_id).asRadial();
      os << c.params[0] << " " << c.params[3] << " " << c.params[4] << "\n";
      const Eigen::Matrix3d R = flip * img.R();
      const Eigen::Vector3d t = flip * img.t;
      for (int r = 0; r < 3; ++r) os << R(r, 0) << " " << R(r, 1) << " " << R(r, 2) << "\n";
      os << t.x() << " " << t.y() << " " << t.z() << "\n";
    }
    for (const auto& [pid, p] : rec.points) {
      os << G{p.xyz.x(), 12} << ' ' << G{p.xyz.y(), 12} << ' ' << G{p.xyz.z(), 12} << '\n';
      os << I{p.color[0]} << ' ' << I{p.color[1]} << ' ' << I{p.color[2]} << '\n';
      os << I{static_cast<int64_t>(p.track.size())};
      for (const auto& el : p.track) {
        const Image& img = rec.images.at(el.image_id);
        const Camera& c = rec.cameras.at(img.camera_id);
        const Eigen::Vector2d& x = img.points2d[el.point2d_idx];
        os << ' ' << I{index[el.image_id]} << ' ' << I{el.point2d_idx} << ' ' << G{x.x() - c.cx(), 12} << ' ' << G{-(x.y() - c.cy()), 12};
      }
      os << "\n";
    }
  });
}

void writeNvm(const Reconstruction& rec, const fs::path& path) {
  // NVM_V3: per camera "name focal qw qx qy qz cx cy cz radial 0", points "xyz rgb n (img feat x y)".
  // Measurements are relative to the principal point; only registered images are listed.
  std::map<int, int> index;
  int k = 0;
  for (const auto& [id, img] : rec.images)
    if (img.registered) index[id] = k++;
  writeFileAtomic(path, [&](std::ostream& os) {
    os << "NVM_V3\n\n" << index.size() << "\n" << std::setprecision(12);
    for (const auto& [id, img] : rec.images) {
      if (!img.registered) continue;
      const Camera c = rec.cameras.at(img.camera_id).asRadial();
      const Eigen::Vector3d C = img.center();
      // NVM's radial term is applied to measured (distorted) points; -k1 is the first-order inverse.
      os << img.name << " " << c.params[0] << " " << img.q.w() << " " << img.q.x() << " " << img.q.y() << " "
         << img.q.z() << " " << C.x() << " " << C.y() << " " << C.z() << " " << -c.params[3] / (c.params[0] * c.params[0]) << " 0\n";
    }
    os << "\n" << rec.points.size() << "\n";
    for (const auto& [pid, p] : rec.points) {
      os << G{p.xyz.x(), 12} << ' ' << G{p.xyz.y(), 12} << ' ' << G{p.xyz.z(), 12} << ' ' << I{p.color[0]} << ' '
         << I{p.color[1]} << ' ' << I{p.color[2]} << ' ' << I{static_cast<int64_t>(p.track.size())};
      for (const auto& el : p.track) {
        const Image& img = rec.images.at(el.image_id);
        const Camera& c = rec.cameras.at(img.camera_id);
        const Eigen::Vector2d& x = img.points2d[el.point2d_idx];
        os << ' ' << I{index[el.image_id]} << ' ' << I{el.point2d_idx} << ' ' << G{x.x() - c.cx(), 12} << ' ' << G{x.y() - c.cy(), 12};
      }
      os << "\n";
    }
    os << "\n0\n";
  });
}

}  // namespace parallax
