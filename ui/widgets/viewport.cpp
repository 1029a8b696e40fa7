#include "widgets/viewport.h"

#include <QMouseEvent>
#include <QVBoxLayout>
#include <cmath>
#include <QVTKOpenGLNativeWidget.h>
#include <QElapsedTimer>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkInteractorObserver.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkCellPicker.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>

#include "base/atomic_file.h"
#include "widgets/box_handles.h"

namespace parallax::ui {

Viewport::Viewport(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  widget_ = new QVTKOpenGLNativeWidget(this);
  auto window = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
  widget_->setRenderWindow(window);
  auto renderer = vtkSmartPointer<vtkRenderer>::New();
  window->AddRenderer(renderer);
  renderer_ = renderer;
  scene_ = std::make_unique<SceneBuilder>(renderer_);
  layout->addWidget(widget_);
  widget_->installEventFilter(this);
  if (widget_->interactor())
    handles_ = std::make_unique<BoxHandles>(widget_->interactor(), renderer_, [this](const OrientedBox& b) { emit regionDragged(b); });
  setMinimumSize(320, 240);
  // Turning a big scene draws its subsample; releasing the mouse draws it whole again.
  if (vtkInteractorObserver* style = widget_->interactor() ? widget_->interactor()->GetInteractorStyle() : nullptr) {
    auto start = vtkSmartPointer<vtkCallbackCommand>::New();
    start->SetClientData(this);
    start->SetCallback([](vtkObject*, unsigned long, void* self, void*) { static_cast<Viewport*>(self)->scene_->setInteracting(true); });
    style->AddObserver(vtkCommand::StartInteractionEvent, start);
    auto end = vtkSmartPointer<vtkCallbackCommand>::New();
    end->SetClientData(this);
    end->SetCallback([](vtkObject*, unsigned long, void* self, void*) {
      auto* v = static_cast<Viewport*>(self);
      v->scene_->setInteracting(false);
      v->render();
    });
    style->AddObserver(vtkCommand::EndInteractionEvent, end);
  }
}

Viewport::~Viewport() = default;

void Viewport::render() {
  if (widget_->renderWindow()) widget_->renderWindow()->Render();
  widget_->update();
}

void Viewport::showModel(const Reconstruction& rec, std::shared_ptr<const DisplayMesh> mesh, const QString& mode,
                         const std::vector<Eigen::Vector3f>& normals, const std::optional<Eigen::Vector3d>& up) {
  scene_->show(rec, normals, up);
  mesh_ = std::move(mesh);
  mode_ = mode;
  if (mesh_ && mesh_->present() && mode_ != "points") {
    scene_->showMesh(*mesh_, mode_.toStdString());
    scene_->setView("iso");
  }
  render();
}

void Viewport::setMeshMode(const QString& mode) {
  mode_ = mode;
  if (!mesh_ || !mesh_->present()) return;
  scene_->showMesh(*mesh_, mode.toStdString());
  render();
}

void Viewport::setHoles(const HoleList& holes) {
  holes_ = holes;
  scene_->highlightRim({});
  render();
}

void Viewport::highlightHole(int id) {
  const HoleInfo* h = holes_.find(id);
  scene_->highlightRim(h ? h->rim : std::vector<Eigen::Vector3f>{});
  render();
}

void Viewport::showRegion(const OrientedBox* box) {
  scene_->showRegion(box);
  has_region_ = box != nullptr;
  if (handles_) {
    if (box) handles_->place(*box);
    else handles_->setOn(false);
  }
  render();
}

void Viewport::setBoxHandles(bool on) {
  if (!handles_) return;
  handles_->setOn(on && has_region_);
  render();
}

bool Viewport::boxHandles() const { return handles_ && handles_->on(); }

void Viewport::flyToHole(int id) {
  const HoleInfo* h = holes_.find(id);
  if (!h) return;
  // Far enough to see the hole and some surface around it.
  const double radius = std::max(h->perimeter / M_PI, 0.02 * holes_.model_size);
  scene_->lookAt(h->centre, h->normal, radius);
  highlightHole(id);
}

bool Viewport::widgetPointOf(const Eigen::Vector3d& p, QPoint& out) const {
  Eigen::Vector2d d;
  if (!scene_->worldToDisplay(p, d)) return false;
  const double ratio = widget_->devicePixelRatioF();
  out = QPoint(int(std::lround(d.x() / ratio)), int(std::lround(widget_->height() - d.y() / ratio)));
  return true;
}

int Viewport::holeAt(const QPoint& pos, double pixels) const {
  const Eigen::Vector2d click(pos.x(), pos.y());
  return nearestHole(holes_, click, [this](const Eigen::Vector3d& p, Eigen::Vector2d& s) {
    QPoint q;
    if (!widgetPointOf(p, q)) return false;
    s = Eigen::Vector2d(q.x(), q.y());
    return true;
  }, pixels);
}

void Viewport::clear() {
  scene_->clear();
  render();
}

void Viewport::setView(const QString& view) {
  scene_->setView(view.toStdString());
  render();
}

void Viewport::restyle(const std::function<void(SceneStyle&)>& change) {
  SceneStyle s = scene_->style();
  change(s);
  scene_->setStyle(s);
  render();
}

void Viewport::setPointSize(double size) { restyle([&](SceneStyle& s) { s.point_size = size; }); }
void Viewport::setBackground(const QColor& c) { restyle([&](SceneStyle& s) { s.background = {c.redF(), c.greenF(), c.blueF()}; }); }
void Viewport::setSparseOverlay(const Reconstruction& sparse) {
  scene_->setSparseOverlay(sparse);
  render();
}
void Viewport::setSparseShown(bool on) { restyle([&](SceneStyle& s) { s.show_sparse = on; }); }
void Viewport::setColourByNormal(bool on) { restyle([&](SceneStyle& s) { s.colour_by_normal = on; }); }
void Viewport::setCamerasVisible(bool on) { restyle([&](SceneStyle& s) { s.show_cameras = on; }); }

double Viewport::measureFps(int frames, bool interacting) {
  vtkRenderWindow* window = widget_->renderWindow();
  if (!window || frames <= 0) return 0;
  scene_->setInteracting(interacting);
  window->Render();  // the first frame uploads the buffers: not counted
  window->WaitForCompletion();
  QElapsedTimer t;
  t.start();
  for (int i = 0; i < frames; ++i) {
    renderer_->GetActiveCamera()->Azimuth(360.0 / frames);
    renderer_->ResetCameraClippingRange();
    window->Render();
    window->WaitForCompletion();
  }
  const double fps = frames / std::max(1e-9, t.nsecsElapsed() * 1e-9);
  scene_->setInteracting(false);
  render();
  return fps;
}

QImage Viewport::screenshot() {
  render();
  return widget_->grabFramebuffer();
}

bool Viewport::saveScreenshot(const QString& png_path) {
  const QImage img = screenshot();
  if (img.isNull()) return false;
  const std::filesystem::path target = png_path.toStdString();
  const std::filesystem::path tmp = tempPathFor(target).string() + ".png";
  if (!img.save(QString::fromStdString(tmp.string()), "PNG")) return false;
  commitAtomic(tmp, target);
  return true;
}

bool Viewport::eventFilter(QObject* obj, QEvent* ev) {
  // A click without drag on a frustum selects that camera.
  if (obj == widget_ && ev->type() == QEvent::MouseButtonPress) press_ = static_cast<QMouseEvent*>(ev)->pos();
  if (obj == widget_ && ev->type() == QEvent::MouseButtonRelease) {
    auto* me = static_cast<QMouseEvent*>(ev);
    const bool click = (me->pos() - press_).manhattanLength() < 4;
    // A click near an open hole's rim selects that hole (when holes are shown).
    if (click && !holes_.holes.empty() && mode_ == "holes") {
      const int hole = holeAt(me->pos());
      if (hole >= 0) {
        emit holeClicked(hole);
        return QWidget::eventFilter(obj, ev);
      }
    }
    if (click && scene_->camerasActor()) {
      auto picker = vtkSmartPointer<vtkCellPicker>::New();
      picker->SetTolerance(0.01);
      const double ratio = widget_->devicePixelRatioF();
      picker->Pick(me->pos().x() * ratio, (widget_->height() - me->pos().y()) * ratio, 0, renderer_);
      if (picker->GetActor() == scene_->camerasActor()) {
        const int id = scene_->imageIdOfCameraCell(picker->GetCellId());
        if (id >= 0) emit cameraClicked(id);
      }
    }
  }
  return QWidget::eventFilter(obj, ev);
}

}  // namespace parallax::ui
