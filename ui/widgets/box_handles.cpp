#include "widgets/box_handles.h"

#include <Eigen/Dense>
#include <vtkBoxRepresentation.h>
#include <vtkBoxWidget2.h>
#include <vtkCallbackCommand.h>
#include <vtkMatrix4x4.h>
#include <vtkProperty.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkTransform.h>

namespace parallax::ui {

namespace {

// The widget is placed on the unit cube [-0.5, 0.5]^3 and carries the box as a transform of it:
// x = centre + axes^T diag(size) q.
vtkSmartPointer<vtkTransform> transformOf(const OrientedBox& b) {
  const Eigen::Matrix3d m = b.axes.transpose() * b.size.asDiagonal();
  auto matrix = vtkSmartPointer<vtkMatrix4x4>::New();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) matrix->SetElement(r, c, m(r, c));
    matrix->SetElement(r, 3, b.centre(r));
  }
  auto t = vtkSmartPointer<vtkTransform>::New();
  t->SetMatrix(matrix);
  return t;
}

OrientedBox boxOf(vtkTransform* t) {
  vtkMatrix4x4* matrix = t->GetMatrix();
  Eigen::Matrix3d m;
  OrientedBox b;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = matrix->GetElement(r, c);
    b.centre(r) = matrix->GetElement(r, 3);
  }
  for (int c = 0; c < 3; ++c) b.size(c) = m.col(c).norm();
  // The columns' directions, made exactly a rotation (the widget's arithmetic is in floats).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m * b.size.cwiseInverse().asDiagonal(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0) r.col(2) = -r.col(2);
  b.axes = r.transpose();
  return b;
}

}  // namespace

BoxHandles::BoxHandles(vtkRenderWindowInteractor* interactor, vtkRenderer* renderer, std::function<void(const OrientedBox&)> dragged)
    : widget_(vtkSmartPointer<vtkBoxWidget2>::New()), rep_(vtkSmartPointer<vtkBoxRepresentation>::New()), dragged_(std::move(dragged)) {
  rep_->SetPlaceFactor(1.0);
  rep_->SetInsideOut(false);
  rep_->GetOutlineProperty()->SetColor(0.35, 0.65, 1.0);
  rep_->GetSelectedOutlineProperty()->SetColor(1.0, 0.8, 0.2);
  rep_->GetHandleProperty()->SetColor(0.35, 0.65, 1.0);
  rep_->GetSelectedHandleProperty()->SetColor(1.0, 0.8, 0.2);
  rep_->GetFaceProperty()->SetOpacity(0.0);
  rep_->SetHandleSize(6);
  rep_->OutlineCursorWiresOff();  // the box alone, not the lines through its middle
  widget_->SetRepresentation(rep_);
  widget_->SetInteractor(interactor);
  widget_->SetCurrentRenderer(renderer);
  widget_->SetDefaultRenderer(renderer);
  widget_->ScalingEnabledOff();  // resizing is by the faces' handles; a right-drag still zooms the view
  auto end = vtkSmartPointer<vtkCallbackCommand>::New();
  end->SetClientData(this);
  end->SetCallback([](vtkObject*, unsigned long, void* self, void*) {
    auto* h = static_cast<BoxHandles*>(self);
    if (h->dragged_) h->dragged_(h->box());
  });
  widget_->AddObserver(vtkCommand::EndInteractionEvent, end);
}

BoxHandles::~BoxHandles() {
  if (widget_) widget_->Off();
}

void BoxHandles::place(const OrientedBox& box) {
  double unit[6] = {-0.5, 0.5, -0.5, 0.5, -0.5, 0.5};
  rep_->PlaceWidget(unit);
  rep_->SetTransform(transformOf(box));
  placed_ = true;
  if (on_) widget_->On();
}

void BoxHandles::setOn(bool on) {
  on_ = on;
  if (on && placed_ && widget_->GetInteractor()) widget_->On();
  else widget_->Off();
}

OrientedBox BoxHandles::box() const {
  auto t = vtkSmartPointer<vtkTransform>::New();
  rep_->GetTransform(t);
  return boxOf(t);
}

Eigen::Vector3d BoxHandles::faceHandle(int axis, int side) const {
  const OrientedBox b = box();
  return b.centre + side * 0.5 * b.size(axis) * b.axes.row(axis).transpose();
}

}  // namespace parallax::ui
