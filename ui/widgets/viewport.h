#pragma once
// The 3D viewport: a QVTKOpenGLNativeWidget showing the scene that ui/scene builds (the same
// code the offscreen renderer uses). Clicking a camera frustum reports its image.
#include <QImage>
#include <QPoint>
#include <QWidget>
#include <functional>
#include <memory>

#include "scene/hole_list.h"
#include "scene/scene_builder.h"

class QVTKOpenGLNativeWidget;
class vtkRenderer;
class vtkGenericOpenGLRenderWindow;

namespace parallax::ui {

class BoxHandles;

class Viewport : public QWidget {
  Q_OBJECT
 public:
  explicit Viewport(QWidget* parent = nullptr);
  ~Viewport() override;
  // The model, and the mesh over it when given, drawn in a mode of SceneBuilder::showMesh ("auto":
  // textured when it has a texture, else shaded).
  void showModel(const Reconstruction& rec, std::shared_ptr<const DisplayMesh> mesh = nullptr, const QString& mode = "auto",
                 const std::vector<Eigen::Vector3f>& normals = {}, const std::optional<Eigen::Vector3d>& up = std::nullopt);
  void setColourByNormal(bool on);
  void setSparseOverlay(const Reconstruction& sparse);
  void setSparseShown(bool on);
  // Redraws the mesh shown in another mode (the view stays where it is).
  void setMeshMode(const QString& mode);
  QString meshMode() const { return mode_; }
  const DisplayMesh* mesh() const { return mesh_.get(); }
  // The holes a click can pick, and the one drawn highlighted.
  void setHoles(const HoleList& holes);
  void highlightHole(int id);  // -1: none
  // The region of interest drawn as a box, what lies outside it dimmed (null: none).
  void showRegion(const OrientedBox* box);
  // Handles on the region's box (widgets/box_handles.h); each drag's end emits regionDragged.
  void setBoxHandles(bool on);
  bool boxHandles() const;
  const BoxHandles* handles() const { return handles_.get(); }
  void flyToHole(int id);
  // The open hole whose rim passes within `pixels` of a point of this widget, -1 when none.
  int holeAt(const QPoint& pos, double pixels = 12) const;
  // Where a world point appears in this widget (for tests and tools); false behind the eye.
  bool widgetPointOf(const Eigen::Vector3d& p, QPoint& out) const;
  void clear();
  void setView(const QString& view);
  void setPointSize(double size);
  void setBackground(const QColor& c);
  void setCamerasVisible(bool on);
  QImage screenshot();  // what the viewport shows now
  // Turns the view once around the scene in `frames` steps, each rendered to completion; returns
  // the frames per second (what a user turning the model would get).
  // interacting: as while the mouse turns it (big scenes drawn as their stand-in subsample).
  double measureFps(int frames, bool interacting = false);
  bool saveScreenshot(const QString& png_path);
  SceneBuilder& scene() { return *scene_; }
  QVTKOpenGLNativeWidget* vtkWidget() const { return widget_; }

 signals:
  void cameraClicked(int image_id);
  void holeClicked(int hole_id);
  void regionDragged(parallax::OrientedBox box);

 protected:
  bool eventFilter(QObject* obj, QEvent* ev) override;

 private:
  void render();
  void restyle(const std::function<void(SceneStyle&)>& change);
  QVTKOpenGLNativeWidget* widget_;
  QPoint press_;  // where the last mouse press was, per viewport
  vtkRenderer* renderer_;
  std::unique_ptr<SceneBuilder> scene_;
  std::shared_ptr<const DisplayMesh> mesh_;
  QString mode_ = "auto";
  HoleList holes_;
  std::unique_ptr<BoxHandles> handles_;
  bool has_region_ = false;
};

}  // namespace parallax::ui
