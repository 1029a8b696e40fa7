#include "scene/scene_builder.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>

#include "base/error.h"
#include "scene/model_upright.h"
#include "io/model_io.h"
#include "io/ply_cloud.h"
#include "project/project.h"

namespace parallax {

namespace fs = std::filesystem;

namespace {

// Lines in one colour, not lit (frustums, the region's box).
vtkSmartPointer<vtkActor> unlitLines(vtkPoints* points, vtkCellArray* lines, const std::array<double, 3>& colour, double width) {
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetLines(lines);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(colour[0], colour[1], colour[2]);
  actor->GetProperty()->SetLineWidth(static_cast<float>(width));
  actor->GetProperty()->SetLighting(false);
  return actor;
}

// A point cloud as a model without cameras; above max_points every k-th point is kept, so the
// view stays fluid (the file itself is untouched).
Reconstruction cloudAsModel(const PointCloud& cloud, size_t max_points, Reconstruction rec = {},
                            std::vector<Eigen::Vector3f>* normals = nullptr) {
  const size_t step = std::max<size_t>(1, (cloud.size() + max_points - 1) / max_points);
  rec.points.clear();
  rec.points.reserve(cloud.size() / step + 1);
  if (normals) normals->clear();
  for (size_t i = 0; i < cloud.size(); i += step) {
    const int64_t id = rec.addPoint(cloud.xyz[i].cast<double>(), {});
    if (cloud.hasColors()) rec.points[id].color = cloud.rgb[i];
    if (normals && cloud.hasNormals()) normals->push_back(cloud.normal[i]);
  }
  return rec;
}

constexpr size_t kMaxShownPoints = 3000000;

// Every k-th of n points as an unlit point actor, at most `budget` of them (all: budget >= n).
vtkSmartPointer<vtkActor> pointActor(size_t n, size_t budget, const std::function<Eigen::Vector3d(size_t)>& xyz,
                                  const std::function<std::array<uint8_t, 3>(size_t)>& colour, double point_size) {
  const size_t step = std::max<size_t>(1, (n + budget - 1) / budget);
  auto pts = vtkSmartPointer<vtkPoints>::New();
  auto verts = vtkSmartPointer<vtkCellArray>::New();
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors->SetNumberOfComponents(3);
  for (size_t i = 0; i < n; i += step) {
    const Eigen::Vector3d p = xyz(i);
    const vtkIdType id = pts->InsertNextPoint(p.data());
    verts->InsertNextCell(1, &id);
    const std::array<uint8_t, 3> c = colour(i);
    colors->InsertNextTypedTuple(c.data());
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(pts);
  poly->SetVerts(verts);
  poly->GetPointData()->SetScalars(colors);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  mapper->SetColorModeToDirectScalars();
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetPointSize(point_size);
  actor->GetProperty()->SetLighting(false);
  return actor;
}

// A stand-in: hidden until the view is turned.
vtkSmartPointer<vtkActor> standIn(size_t n, size_t budget, const std::function<Eigen::Vector3d(size_t)>& xyz,
                                  const std::function<std::array<uint8_t, 3>(size_t)>& colour, double point_size) {
  auto actor = pointActor(n, budget, xyz, colour, point_size);
  actor->SetVisibility(false);
  return actor;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

Reconstruction loadSceneSource(const fs::path& path, std::vector<Eigen::Vector3f>* normals, std::optional<Eigen::Vector3d>* up) {
  if (normals) normals->clear();
  if (up) up->reset();
  // Where there is no sparse cloud (known cameras) the shown cloud gives up (SceneBuilder::show).
  const auto sparse_up = [up](const Reconstruction& sparse) {
    if (!up || sparse.points.size() < kFewestSparsePoints) return;
    const UprightEstimate e = uprightOfModel(sparse);
    if (e.found) *up = e.up;
  };
  if (fs::is_regular_file(path)) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".ply") return cloudAsModel(readCloudPly(path), kMaxShownPoints, {}, normals);
    throw Error(path.string(), "not a model I can show (give a project folder, a COLMAP text model folder or a .ply)");
  }
  if (Project::exists(path)) {
    const Project project = Project::open(path);
    const fs::path sparse = project.sparseDir();
    if (!fs::exists(sparse / "images.txt")) throw Error(path.string(), "project has no sparse model yet (run it first)");
    // The densest cloud the project has, with the cameras of the sparse model.
    const fs::path fused = project.denseDir() / "fused.ply";
    Reconstruction rec = readColmapText(sparse);
    sparse_up(rec);
    if (fs::exists(fused)) return cloudAsModel(readCloudPly(fused), kMaxShownPoints, std::move(rec), normals);
    return rec;
  }
  if (fs::exists(path / "images.txt")) {
    Reconstruction rec = readColmapText(path);
    sparse_up(rec);
    return rec;
  }
  throw Error(path.string(), "no project, COLMAP text model or .ply here");
}

SceneBuilder::SceneBuilder(vtkRenderer* renderer) : renderer_(renderer) {
  renderer_->SetBackground(style_.background.data());
}

void SceneBuilder::setStyle(const SceneStyle& style) {
  const bool recolour = style.colour_by_normal != style_.colour_by_normal;
  style_ = style;
  if (recolour) colourPoints();
  renderer_->SetBackground(style_.background.data());
  if (points_) points_->GetProperty()->SetPointSize(style_.point_size);
  if (cloud_lod_) cloud_lod_->GetProperty()->SetPointSize(style_.point_size);
  if (sparse_) sparse_->SetVisibility(style_.show_sparse);
  if (cameras_) cameras_->SetVisibility(style_.show_cameras);
}

void SceneBuilder::removeMeshActors() {
  for (auto& a : mesh_actors_) renderer_->RemoveActor(a);
  mesh_actors_.clear();
  if (mesh_lod_) renderer_->RemoveActor(mesh_lod_);
  mesh_lod_ = nullptr;
}

void SceneBuilder::setSparseOverlay(const Reconstruction& sparse) {
  if (sparse_) renderer_->RemoveActor(sparse_);
  std::vector<const Point3D*> list;
  for (const auto& [id, p] : sparse.points) list.push_back(&p);
  // Bright and a little bigger than the dense points, so the sparse ones stand out on top.
  sparse_ = pointActor(list.size(), list.size() + 1, [&](size_t i) { return list[i]->xyz; },
                    [&](size_t) { return std::array<uint8_t, 3>{255, 60, 200}; }, style_.point_size + 2);
  sparse_->GetMapper()->SetResolveCoincidentTopologyToPolygonOffset();
  sparse_->SetVisibility(style_.show_sparse);
  renderer_->AddActor(sparse_);
}

bool SceneBuilder::hasInteractiveStandIn() const { return mesh_actors_.empty() ? bool(cloud_lod_) : bool(mesh_lod_); }

void SceneBuilder::setInteracting(bool on) {
  interacting_ = on;
  applyInteracting();
}

void SceneBuilder::applyInteracting() {
  const bool mesh = !mesh_actors_.empty();
  const bool swap_mesh = interacting_ && mesh && mesh_lod_;
  for (auto& a : mesh_actors_) a->SetVisibility(!swap_mesh);
  if (mesh_lod_) mesh_lod_->SetVisibility(swap_mesh);
  const bool swap_cloud = interacting_ && !mesh && cloud_lod_;
  if (points_) points_->SetVisibility(!mesh && !swap_cloud);
  if (cloud_lod_) cloud_lod_->SetVisibility(swap_cloud);
}

void SceneBuilder::frame(const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return;
  std::vector<double> xs, ys, zs;
  for (const auto& p : points) xs.push_back(p.x()), ys.push_back(p.y()), zs.push_back(p.z());
  centre_ = Eigen::Vector3d(median(xs), median(ys), median(zs));
  std::vector<double> d;
  for (const auto& p : points) d.push_back((p - centre_).norm());
  const double size = std::max(1e-9, median(d));
  std::nth_element(d.begin(), d.begin() + d.size() * 9 / 10, d.end());
  // Stray far points (sky, background) should not shrink the object to a speck.
  radius_ = std::max(1e-9, std::min(d[d.size() * 9 / 10], 2.0 * size));
  frame_points_.clear();
  const size_t step = std::max<size_t>(1, points.size() / 20000);
  for (size_t i = 0; i < points.size(); i += step) frame_points_.push_back(points[i]);
}

void SceneBuilder::showMesh(const DisplayMesh& mesh, const std::string& mode) {
  removeMeshActors();
  if (mode == "points" || !mesh.present()) {
    if (mode != "points" && mode != "auto" && !mesh.present()) throw Error("mode '" + mode + "'", "there is no mesh to show");
    applyInteracting();
    return;
  }
  const bool holes = mode == "holes";
  const MeshMode mm = holes ? MeshMode::Shaded : mode == "auto" ? (mesh.mesh.hasTexture() ? MeshMode::Textured : MeshMode::Shaded)
                                                                : meshModeFromName(mode);
  for (auto& a : makeMeshActors(mesh, mm)) mesh_actors_.push_back(a);
  if (holes)
    if (auto rims = makeHoleRimActor(mesh.mesh, 3.0)) mesh_actors_.push_back(rims);
  for (auto& a : mesh_actors_) renderer_->AddActor(a);
  if (mesh.mesh.faces.size() > kInteractivePoints) {
    const TriangleMesh& m = mesh.mesh;
    mesh_lod_ = standIn(m.vertices.size(), kInteractivePoints, [&](size_t i) { return m.vertices[i].cast<double>().eval(); },
                        [&](size_t i) { return m.hasColors() ? m.colors[i] : std::array<uint8_t, 3>{200, 200, 195}; },
                        std::max(2.0, style_.point_size));
    renderer_->AddActor(mesh_lod_);
  }
  applyInteracting();
  std::vector<Eigen::Vector3d> sample;
  const size_t step = std::max<size_t>(1, mesh.mesh.vertices.size() / 200000);
  for (size_t i = 0; i < mesh.mesh.vertices.size(); i += step) sample.push_back(mesh.mesh.vertices[i].cast<double>());
  frame(sample);
}

void SceneBuilder::clear() {
  removeMeshActors();
  highlightRim({});
  if (points_) renderer_->RemoveActor(points_);
  if (cameras_) renderer_->RemoveActor(cameras_);
  if (cloud_lod_) renderer_->RemoveActor(cloud_lod_);
  if (sparse_) renderer_->RemoveActor(sparse_);
  points_ = cameras_ = cloud_lod_ = sparse_ = nullptr;
  cell_to_image_.clear();
}

void SceneBuilder::colourPoints() {
  if (!points_) return;
  auto* poly = vtkPolyData::SafeDownCast(points_->GetMapper()->GetInput());
  auto* colors = poly ? vtkUnsignedCharArray::SafeDownCast(poly->GetPointData()->GetScalars()) : nullptr;
  if (!colors || colors->GetNumberOfTuples() != vtkIdType(rec_.points.size())) return;
  const bool by_normal = style_.colour_by_normal && normals_.size() == rec_.points.size();
  vtkIdType i = 0;
  for (const auto& [id, p] : rec_.points) {
    std::array<uint8_t, 3> c = p.color;
    if (by_normal)
      for (int k = 0; k < 3; ++k) c[k] = static_cast<uint8_t>(std::clamp(127.5f * (normals_[i][k] + 1.0f), 0.0f, 255.0f));
    if (region_ && !region_->contains(p.xyz))  // what the region leaves out, dimmed
      for (auto& v : c) v = static_cast<uint8_t>(v / 4);
    colors->SetTypedTuple(i++, c.data());
  }
  colors->Modified();
}

void SceneBuilder::show(const Reconstruction& rec, const std::vector<Eigen::Vector3f>& normals, const std::optional<Eigen::Vector3d>& up) {
  clear();
  rec_ = rec;
  normals_ = normals;
  // Points with their colours, drawn as vertices.
  std::vector<const Point3D*> list;
  list.reserve(rec.points.size());
  for (const auto& [id, p] : rec.points) list.push_back(&p);
  points_ = pointActor(list.size(), list.size() + 1, [&](size_t i) { return list[i]->xyz; },
                       [&](size_t i) { return list[i]->color; }, style_.point_size);
  renderer_->AddActor(points_);
  if (style_.colour_by_normal) colourPoints();
  if (rec.points.size() > kInteractivePoints) {
    cloud_lod_ = standIn(list.size(), kInteractivePoints, [&](size_t i) { return list[i]->xyz; },
                         [&](size_t i) { return list[i]->color; }, style_.point_size);
    renderer_->AddActor(cloud_lod_);
  }
  applyInteracting();

  // The robust centre and size of the cloud.
  std::vector<Eigen::Vector3d> xyz;
  xyz.reserve(rec.points.size());
  for (const auto& [id, p] : rec.points) xyz.push_back(p.xyz);
  frame(xyz);
  double cloud_size = 1.0;
  if (!xyz.empty()) {
    std::vector<double> d;
    for (const auto& p : xyz) d.push_back((p - centre_).norm());
    cloud_size = std::max(1e-9, median(d));
  }

  // Camera frustums, sized from the spacing of neighbouring cameras.
  std::vector<const Image*> regs;
  for (const auto& [id, img] : rec.images)
    if (img.registered) regs.push_back(&img);
  std::vector<double> nn;
  for (const Image* a : regs) {
    double best = 1e300;
    for (const Image* b : regs)
      if (a != b) best = std::min(best, (a->center() - b->center()).norm());
    if (best < 1e300) nn.push_back(best);
  }
  scale_ = nn.empty() ? 0.1 * cloud_size : std::min(0.3 * median(nn), 0.15 * cloud_size);
  // Up as the export turns the model (scene/model_upright.h): the photos' level rows, then the floor.
  if (up) {
    up_ = *up;
  } else {
    const UprightEstimate upright = uprightOfModel(rec);
    if (upright.found) up_ = upright.up;
  }
  if (!regs.empty()) {
    auto cpts = vtkSmartPointer<vtkPoints>::New();
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    for (const Image* img : regs) {
      const Camera& cam = rec.cameras.at(img->camera_id);
      const Eigen::Matrix3d Rt = img->R().transpose();
      const Eigen::Vector3d C = img->center();
      const double w = cam.width / (2.0 * cam.focalX()), h = cam.height / (2.0 * cam.focalY());
      const Eigen::Vector3d corners[4] = {Eigen::Vector3d(-w, -h, 1), Eigen::Vector3d(w, -h, 1), Eigen::Vector3d(w, h, 1),
                                          Eigen::Vector3d(-w, h, 1)};
      const vtkIdType c0 = cpts->InsertNextPoint(C.data());
      vtkIdType k[4];
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector3d p = C + scale_ * (Rt * corners[i]);
        k[i] = cpts->InsertNextPoint(p.data());
      }
      for (int i = 0; i < 4; ++i) {
        const vtkIdType side[2] = {c0, k[i]};
        lines->InsertNextCell(2, side);
        const vtkIdType rim[2] = {k[i], k[(i + 1) % 4]};
        lines->InsertNextCell(2, rim);
        cell_to_image_.push_back(img->image_id);
        cell_to_image_.push_back(img->image_id);
      }
    }
    cameras_ = unlitLines(cpts, lines, style_.camera_color, 1.5);
    cameras_->SetVisibility(style_.show_cameras);
    renderer_->AddActor(cameras_);
  }
  setView("iso");
}

int SceneBuilder::imageIdOfCameraCell(long cell) const {
  return cell >= 0 && cell < static_cast<long>(cell_to_image_.size()) ? cell_to_image_[cell] : -1;
}

void SceneBuilder::highlightRim(const std::vector<Eigen::Vector3f>& rim) {
  if (highlight_) renderer_->RemoveActor(highlight_);
  highlight_ = nullptr;
  if (rim.size() < 2) return;
  auto pts = vtkSmartPointer<vtkPoints>::New();
  for (const auto& p : rim) pts->InsertNextPoint(p.x(), p.y(), p.z());
  auto lines = vtkSmartPointer<vtkCellArray>::New();
  std::vector<vtkIdType> loop(rim.size() + 1);
  for (size_t i = 0; i <= rim.size(); ++i) loop[i] = vtkIdType(i % rim.size());
  lines->InsertNextCell(vtkIdType(loop.size()), loop.data());
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(pts);
  poly->SetLines(lines);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  // Drawn in front of the surface it lies on, so the whole rim shows.
  mapper->SetResolveCoincidentTopologyToPolygonOffset();
  mapper->SetRelativeCoincidentTopologyLineOffsetParameters(0, -66000);
  highlight_ = vtkSmartPointer<vtkActor>::New();
  highlight_->SetMapper(mapper);
  highlight_->GetProperty()->SetColor(1.0, 0.85, 0.1);
  highlight_->GetProperty()->SetLineWidth(6.0f);
  highlight_->GetProperty()->SetLighting(false);
  renderer_->AddActor(highlight_);
}

void SceneBuilder::showRegion(const OrientedBox* box) {
  if (region_actor_) renderer_->RemoveActor(region_actor_);
  region_actor_ = nullptr;
  region_ = box ? std::optional<OrientedBox>(*box) : std::nullopt;
  colourPoints();
  if (!box) return;
  auto pts = vtkSmartPointer<vtkPoints>::New();
  for (const Eigen::Vector3d& c : box->corners()) pts->InsertNextPoint(c.x(), c.y(), c.z());
  auto lines = vtkSmartPointer<vtkCellArray>::New();
  for (int a = 0; a < 8; ++a)
    for (int bit = 1; bit < 8; bit <<= 1)
      if (!(a & bit)) {  // the edge from corner a along one axis
        const vtkIdType edge[2] = {a, a | bit};
        lines->InsertNextCell(2, edge);
      }
  region_actor_ = unlitLines(pts, lines, {0.3, 0.8, 1.0}, 2.0);
  renderer_->AddActor(region_actor_);
}

void SceneBuilder::lookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& direction, double radius) {
  vtkCamera* cam = renderer_->GetActiveCamera();
  Eigen::Vector3d dir = direction.norm() > 1e-12 ? direction.normalized() : Eigen::Vector3d(0, 0, 1);
  // Slightly off the normal, so the rim's relief reads; up stays the scene's up where it can.
  Eigen::Vector3d up = up_;
  if (std::abs(dir.dot(up)) > 0.95) up = dir.unitOrthogonal();
  const double half = 0.5 * cam->GetViewAngle() * M_PI / 180.0;
  const double dist = std::max(1e-6, 1.3 * radius / std::sin(half));
  const Eigen::Vector3d eye = centre + dist * dir;
  cam->SetFocalPoint(centre.data());
  cam->SetPosition(eye.data());
  cam->SetViewUp(up.data());
  cam->OrthogonalizeViewUp();
  renderer_->ResetCameraClippingRange();
}

bool SceneBuilder::worldToDisplay(const Eigen::Vector3d& p, Eigen::Vector2d& out) const {
  vtkCamera* cam = renderer_->GetActiveCamera();
  double pos[3], fp[3];
  cam->GetPosition(pos);
  cam->GetFocalPoint(fp);
  const Eigen::Vector3d eye(pos[0], pos[1], pos[2]), look = Eigen::Vector3d(fp[0], fp[1], fp[2]) - eye;
  if ((p - eye).dot(look) <= 0) return false;
  renderer_->SetWorldPoint(p.x(), p.y(), p.z(), 1.0);
  renderer_->WorldToDisplay();
  double d[3];
  renderer_->GetDisplayPoint(d);
  out = Eigen::Vector2d(d[0], d[1]);
  return true;
}

void SceneBuilder::fitView() {
  // The model whole (all but the farthest hundredth of its points, strays): each point needs the
  // eye at least so far back that it falls inside the frame. Not the cameras: around a small
  // object they would shrink it to a speck.
  vtkCamera* cam = renderer_->GetActiveCamera();
  double fp[3], pos[3], vup[3];
  cam->GetFocalPoint(fp);
  cam->GetPosition(pos);
  cam->GetViewUp(vup);
  Eigen::Vector3d dir(pos[0] - fp[0], pos[1] - fp[1], pos[2] - fp[2]);
  if (dir.norm() < 1e-12) dir = Eigen::Vector3d(0, 0, 1);
  dir.normalize();
  Eigen::Vector3d up(vup[0], vup[1], vup[2]);
  up = (up - up.dot(dir) * dir);
  up = up.norm() < 1e-9 ? dir.unitOrthogonal() : up.normalized();
  const Eigen::Vector3d right = up.cross(dir);
  const double tan_v = std::tan(0.5 * cam->GetViewAngle() * M_PI / 180.0);
  const double aspect = renderer_->GetTiledAspectRatio() > 0 ? renderer_->GetTiledAspectRatio() : 4.0 / 3.0;
  const double tan_h = tan_v * aspect;
  // Centred on the middle of the model's extent across the view (its 1st to 99th percentiles).
  std::vector<double> rs, us;
  for (const auto& p : frame_points_) rs.push_back((p - centre_).dot(right)), us.push_back((p - centre_).dot(up));
  Eigen::Vector3d centre = centre_;
  if (!rs.empty()) {
    const auto mid = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return 0.5 * (v[v.size() / 100] + v[v.size() - 1 - v.size() / 100]);
    };
    centre += mid(rs) * right + mid(us) * up;
  }
  const auto needed = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = p - centre;
    return std::max(std::abs(q.dot(right)) / tan_h, std::abs(q.dot(up)) / tan_v) + q.dot(dir);
  };
  std::vector<double> back;
  for (const auto& p : frame_points_) back.push_back(needed(p));
  double dist = 1.15 * radius_ / std::sin(std::atan(tan_v));  // no points: the old sphere
  if (!back.empty()) {
    std::nth_element(back.begin(), back.begin() + back.size() * 99 / 100, back.end());
    dist = back[back.size() * 99 / 100];
  }
  dist = std::max(1.12 * dist, 1e-6);  // a margin around it
  const Eigen::Vector3d eye = centre + dist * dir;
  cam->SetFocalPoint(centre.data());
  cam->SetPosition(eye.data());
  renderer_->ResetCameraClippingRange();
}

void SceneBuilder::setView(const std::string& view) {
  vtkCamera* cam = renderer_->GetActiveCamera();
  // A frame built from the cameras' mean up direction, so "front" faces the way the photos do.
  const Eigen::Vector3d up = up_;
  Eigen::Vector3d forward = Eigen::Vector3d::Zero();
  for (const auto& [id, img] : rec_.images)
    if (img.registered) forward += img.R().row(2).transpose();
  if (forward.norm() < 1e-9 || std::abs(forward.normalized().dot(up)) > 0.95) forward = up.unitOrthogonal();
  forward = (forward - forward.dot(up) * up).normalized();
  const Eigen::Vector3d right = forward.cross(up).normalized();
  Eigen::Vector3d dir;  // from the focal point towards the eye
  if (view == "front") dir = -forward;
  else if (view == "top") dir = up + 0.01 * (-forward);
  else if (view == "iso") dir = (-forward + 0.6 * up + 0.6 * right).normalized();
  else if (view.rfind("camera:", 0) == 0) {
    int n = -1;
    try {
      n = std::stoi(view.substr(7));
    } catch (...) {
    }
    std::vector<const Image*> regs;
    for (const auto& [id, img] : rec_.images)
      if (img.registered) regs.push_back(&img);
    if (n < 0 || n >= static_cast<int>(regs.size()))
      throw Error("view '" + view + "'", "no such camera (the model has " + std::to_string(regs.size()) + ")");
    const Image& img = *regs[n];
    const Camera& c = rec_.cameras.at(img.camera_id);
    const Eigen::Vector3d C = img.center(), z = img.R().row(2).transpose(), y = img.R().row(1).transpose();
    cam->SetPosition(C.data());
    const Eigen::Vector3d fp = C + z * std::max(1e-6, (centre_ - C).norm());
    cam->SetFocalPoint(fp.data());
    cam->SetViewUp((-y).eval().data());
    cam->SetViewAngle(2.0 * std::atan(c.height / (2.0 * c.focalY())) * 180.0 / M_PI);
    renderer_->ResetCameraClippingRange();
    return;
  } else {
    throw Error("view '" + view + "'", "unknown (use front, iso, top or camera:N)");
  }
  const Eigen::Vector3d eye = centre_ + dir;
  cam->SetFocalPoint(centre_.data());
  cam->SetPosition(eye.data());
  cam->SetViewUp(up.data());
  cam->SetViewAngle(30);
  fitView();
}

}  // namespace parallax
