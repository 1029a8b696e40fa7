#pragma once
// The Holes panel: the mesh's holes (from the holes stage's listing) in a sortable table. Hovering a
// row highlights that rim in the viewport, selecting one flies there; Fill selected and Fill all
// smaller than a size ask the main window for fills, which it records as undoable edits.
#include <QList>
#include <QWidget>

#include "scene/hole_list.h"

class QDoubleSpinBox;
class QLabel;
class QPushButton;
class QTableWidget;
class QToolButton;
class QAction;

namespace parallax::ui {

class HolesPanel : public QWidget {
  Q_OBJECT
 public:
  explicit HolesPanel(QWidget* parent = nullptr);
  void setHoles(const HoleList& list);
  const HoleList& holes() const { return list_; }
  void selectHole(int id);  // selects its row (and says so through holeSelected)
  int selectedHole() const;  // -1 when none
  int rows() const;
  // The undo / redo of the main window's hole edits, shown as buttons here too.
  void setUndoActions(QAction* undo, QAction* redo);
  void setBusy(bool busy);  // no fills asked for while a stage runs
  QPushButton* fillSelectedButton() const { return fill_; }
  QPushButton* fillBelowButton() const { return fill_below_; }
  QDoubleSpinBox* belowSize() const { return below_; }
  QTableWidget* table() const { return table_; }
  QList<int> holesBelow(double share_of_model) const;  // open holes whose rim is shorter

 signals:
  void holeHovered(int id);
  void holeSelected(int id);
  void fillRequested(QList<int> ids);

 private:
  int idOfRow(int row) const;
  QTableWidget* table_;
  QLabel* summary_;
  QDoubleSpinBox* below_;
  QPushButton *fill_, *fill_below_;
  QToolButton *undo_, *redo_;
  HoleList list_;
  bool filling_ = false;
};

}  // namespace parallax::ui
