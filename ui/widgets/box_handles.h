#pragma once
// Handles on the region's box in the 3D view (VTK's box widget): drag a face's handle to move that
// face, the middle handle to move the whole box, a face itself to turn the box. The end of each
// drag reports the box; the main window makes it an undoable edit of the project. The handles are
// off until asked for, so that clicking on the model inside the box turns the view as usual.
#include <Eigen/Core>
#include <functional>

#include <vtkSmartPointer.h>

#include "scene/oriented_box.h"

class vtkBoxRepresentation;
class vtkBoxWidget2;
class vtkRenderWindowInteractor;
class vtkRenderer;

namespace parallax::ui {

class BoxHandles {
 public:
  BoxHandles(vtkRenderWindowInteractor* interactor, vtkRenderer* renderer, std::function<void(const OrientedBox&)> dragged);
  ~BoxHandles();
  void place(const OrientedBox& box);  // the box the handles sit on (shown when on)
  void setOn(bool on);
  bool on() const { return on_; }
  OrientedBox box() const;  // where the handles have the box now
  // The handle in the middle of a face: axis 0-2, side -1 or +1 (for tests and tools).
  Eigen::Vector3d faceHandle(int axis, int side) const;

 private:
  vtkSmartPointer<vtkBoxWidget2> widget_;
  vtkSmartPointer<vtkBoxRepresentation> rep_;
  std::function<void(const OrientedBox&)> dragged_;
  bool placed_ = false, on_ = false;
};

}  // namespace parallax::ui
