#pragma once
// The Region panel: what the dense stage keeps (mvs/region_of_interest.h), in words and numbers.
// Keep everything, the box found from where the cameras look, or a box set by hand: its centre and
// size in the model's units and a turn about its up axis. Changes are asked of the main window,
// which makes them undoable edits of the project and draws the box in the 3D view.
#include <QWidget>
#include <optional>

#include "scene/oriented_box.h"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QPushButton;

namespace parallax::ui {

class RegionPanel : public QWidget {
  Q_OBJECT
 public:
  explicit RegionPanel(QWidget* parent = nullptr);
  // What the project says: dense.roi's mode ("off", "auto", "box") and the box in use (a file's,
  // or the automatic estimate once dense has run), when there is one.
  void showRegion(const QString& mode, const std::optional<OrientedBox>& box);
  void setBusy(bool busy);
  QComboBox* modeBox() const { return mode_; }
  QDoubleSpinBox* centre(int axis) const { return centre_[axis]; }
  QDoubleSpinBox* size(int axis) const { return size_[axis]; }
  QDoubleSpinBox* turn() const { return turn_; }
  QPushButton* applyButton() const { return apply_; }
  QPushButton* resetButton() const { return reset_; }
  QPushButton* dragButton() const { return drag_; }
  // The box the fields describe (the shown box's axes turned by the turn field).
  OrientedBox fieldsBox() const;

 signals:
  void regionRequested(QString mode, parallax::OrientedBox box);  // mode: off | auto | box
  void handlesToggled(bool on);  // the box's handles in the 3D view

 private:
  void updateEnabled();
  QComboBox* mode_;
  QDoubleSpinBox* centre_[3];
  QDoubleSpinBox* size_[3];
  QDoubleSpinBox* turn_;
  QPushButton *apply_, *reset_, *drag_;
  QLabel* summary_;
  OrientedBox shown_;  // the box the fields started from
  bool busy_ = false;
  bool has_box_ = false;
};

}  // namespace parallax::ui
