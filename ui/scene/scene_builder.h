#pragma once
// Turns core data (sparse model: points, cameras) into VTK actors. Knows nothing of widgets, so the
// GUI viewport and the offscreen renderer (`parallax-cli render`) draw exactly the same scene.
#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include <vtkActor.h>
#include <vtkSmartPointer.h>

#include "scene/mesh_actor.h"
#include "scene/oriented_box.h"
#include "scene/reconstruction.h"

class vtkRenderer;
class vtkActor;
class vtkCamera;

namespace parallax {

struct SceneStyle {
  double point_size = 3.0;
  bool show_cameras = true;
  std::array<double, 3> background{{0.10, 0.11, 0.13}};
  std::array<double, 3> camera_color{{0.95, 0.75, 0.2}};
  bool colour_by_normal = false;  // points coloured by their normals (x, y, z to red, green, blue)
  bool show_sparse = false;       // the sparse cloud drawn over a dense cloud or a mesh
};

// Loads a sparse model from a project folder (its sparse/), a COLMAP text model folder, or a .ply
// point cloud (x y z [red green blue]). Throws Error naming the path. `normals` (when given) gets the
// normals of the points shown, in the model's point order, when the cloud has them (else empty).
// `up` (when given) gets the sparse model's up (scene/model_upright.h) where there is one: a dense
// cloud replaces the sparse points, and with them the floor the estimate may need.
Reconstruction loadSceneSource(const std::filesystem::path& path, std::vector<Eigen::Vector3f>* normals = nullptr,
                               std::optional<Eigen::Vector3d>* up = nullptr);

class SceneBuilder {
 public:
  explicit SceneBuilder(vtkRenderer* renderer);
  void setStyle(const SceneStyle& style);
  const SceneStyle& style() const { return style_; }
  // Replaces what is shown with this model; normals (one per point, in the model's point order)
  // allow colouring by normal. `up`: the model's up where known (else estimated from rec).
  void show(const Reconstruction& rec, const std::vector<Eigen::Vector3f>& normals = {},
            const std::optional<Eigen::Vector3d>& up = std::nullopt);
  void clear();
  // Adds a mesh to what show() put up: mode "shaded", "textured", "wireframe" or "holes" (shaded
  // with the rims of its holes in red) hides the points; "points" shows the points and no mesh.
  // Call before setView. Throws Error for an unknown mode.
  void showMesh(const DisplayMesh& mesh, const std::string& mode);
  size_t meshActorCount() const { return mesh_actors_.size(); }
  // Views: "front", "iso", "top", or "camera:N" (the N-th registered image, from its own pose).
  // Throws Error for an unknown view name.
  void setView(const std::string& view);
  // Moves the eye along its line of sight until the model (all but its farthest hundredth of
  // points) fits the frame, centred on it.
  void fitView();
  vtkActor* pointsActor() const { return points_; }
  size_t shownPoints() const { return rec_.points.size(); }
  // While the user turns the view, big clouds and meshes are drawn as a subsample of at most
  // kInteractivePoints points (the full scene again once the mouse is released), so turning stays
  // fluid on a laptop without a GPU.
  static constexpr size_t kInteractivePoints = 100000;
  void setInteracting(bool on);
  // The sparse model's points drawn on top (when style.show_sparse) of what show() put up.
  void setSparseOverlay(const Reconstruction& sparse);
  vtkActor* sparseOverlayActor() const { return sparse_; }
  bool interacting() const { return interacting_; }
  bool hasInteractiveStandIn() const;
  vtkActor* camerasActor() const { return cameras_; }
  // Median distance between neighbouring cameras, or the cloud's size: sizes the frustums.
  double sceneScale() const { return scale_; }
  // Image id of the camera frustum that owns a picked cell, -1 when none.
  int imageIdOfCameraCell(long cell) const;
  // One hole's rim drawn thick and bright over everything else (empty: none).
  void highlightRim(const std::vector<Eigen::Vector3f>& rim);
  // The region of interest drawn as a box's edges, the points outside it dimmed (null: none).
  void showRegion(const OrientedBox* box);
  vtkActor* regionActor() const { return region_actor_; }
  // Looks at a point along a direction (a hole's normal) from far enough to see `radius` around it.
  void lookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& direction, double radius);
  // Screen pixel (origin bottom left, as VTK's display coordinates) of a world point; false when
  // the point is behind the eye.
  bool worldToDisplay(const Eigen::Vector3d& p, Eigen::Vector2d& out) const;

 private:
  vtkRenderer* renderer_;
  SceneStyle style_;
  vtkSmartPointer<vtkActor> points_, cameras_;
  std::vector<vtkSmartPointer<vtkActor>> mesh_actors_;
  vtkSmartPointer<vtkActor> highlight_, region_actor_;
  std::optional<OrientedBox> region_;
  vtkSmartPointer<vtkActor> cloud_lod_, mesh_lod_, sparse_;  // the stand-ins while interacting (null: not needed)
  bool interacting_ = false;
  void applyInteracting();
  void removeMeshActors();
  void frame(const std::vector<Eigen::Vector3d>& points);  // sets centre_ and radius_
  Reconstruction rec_;
  std::vector<Eigen::Vector3d> frame_points_;  // a sample of what frame() saw, for fitView
  std::vector<Eigen::Vector3f> normals_;
  void colourPoints();
  std::vector<int> cell_to_image_;
  double scale_ = 1.0;
  double radius_ = 1.0;  // 90th percentile of point distances from the centre
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d up_ = Eigen::Vector3d(0, -1, 0);
};

}  // namespace parallax
